"""Adaptive observer speed: one hour of 10 Hz data (36,000 samples, N = 4), batch and streaming.

`.venv/bin/python -m benchmarks bench_observer` prints the best of three batch runs (target < 1 s) and
the streaming rate. The log is an eq.-2 simulation with pump steps and noise, so every branch (transient
holds, adaptation, initial solve) is exercised.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.well import load_well

# The integrator of the observer's own model is test code (tests/model2.py).
sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
from model2 import Noise, Operation, simulate_model2

DURATION_S = 3600.0


def main() -> None:
    well = load_well()
    friction = physics_friction_model(well)
    op = Operation(
        pump_lpm=lambda t: (800.0, 1200.0, 500.0, 1500.0)[int(t // 900) % 4],
        choke_setpoint_bar=lambda t: 10.0 + 5.0 * ((t // 450) % 2),
    )
    t0 = time.perf_counter()
    log = simulate_model2(
        well,
        friction,
        nominal_theta(well),
        op,
        DURATION_S,
        noise=Noise(0.01, 2.0),
        distributed=True,
        substeps=2,
    )
    print(f"log: {len(log)} samples, N = {log.n_annulus} (simulated in {time.perf_counter() - t0:.1f} s)")

    observer = AdaptiveObserver(well, None, friction)
    wall, cpu = [], []
    for _ in range(3):
        t0, c0 = time.perf_counter(), time.process_time()
        observer.run(log)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    # On a shared machine wall time includes waiting for a core; CPU time is what one idle core needs.
    print(
        f"batch run: best of 3 {min(wall):.3f} s wall, {min(cpu):.3f} s CPU "
        f"({min(cpu) / len(log) * 1e6:.1f} us/sample CPU; target < 1 s)"
    )

    rows = log.frame.to_dict("records")[:6000]
    observer.reset()
    c0 = time.process_time()
    for row in rows:
        observer.step(row)
    elapsed = time.process_time() - c0
    print(
        f"streaming step: {elapsed / len(rows) * 1e6:.1f} us/sample CPU ({len(rows) / elapsed:.0f} samples/s)"
    )


if __name__ == "__main__":
    main()
