"""False alarms on long incident-free operation (issue: "robust to operation").

Each seed simulates one hour: random pump-rate steps across 270-1500 L/min every 4-8 minutes (ramps of
10-40 L/min/s), two pump stops and restarts, choke set-point ramps of 0.2 bar/s between 5 and 30 bar,
the simulator's default sensor noise and temperature drift. The Diagnoser is calibrated on the first
600 s (at 1300 L/min, 15 bar) and run over the hour with the t and the Gaussian detector.

    .venv/bin/python tools/h0_robustness.py 10 [FIRST]   # 10 seeds from FIRST (default 1): one JSON line
                                                         # per seed, then totals
"""

from __future__ import annotations

import io
import json
import sys

import numpy as np

from drilldiag import Diagnoser, DiagnoserSettings, load_well, read_log
from drilldiag.simulate.run import simulate
from drilldiag.simulate.scenario import Scenario

HOUR_S = 3600.0


def schedule(seed: int) -> Scenario:
    rng = np.random.default_rng(1000 + seed)
    pump, t, q = [(0.0, 1300.0), (600.0, 1300.0)], 600.0, 1300.0
    stops = sorted(rng.uniform(700, 3400, 2))
    while t < HOUR_S - 60:
        hold = rng.uniform(240, 480)
        if stops and t + hold > stops[0]:
            ts = max(t + 30, stops.pop(0))
            q_new = float(rng.uniform(270, 1500))
            pump += [(ts, q), (ts + 20, 0.0), (ts + 140, 0.0), (ts + 180, q_new)]
            t, q = ts + 180, q_new
            continue
        t += hold
        q_new = float(rng.uniform(270, 1500))
        ramp = abs(q_new - q) / rng.uniform(10, 40)
        pump += [(t, q), (t + ramp, q_new)]
        t, q = t + ramp, q_new
    choke, t, p = [(0.0, 15.0), (600.0, 15.0)], 600.0, 15.0
    while t < HOUR_S - 200:
        t += rng.uniform(300, 700)
        p_new = float(rng.uniform(5, 30))
        choke += [(t, p), (t + abs(p_new - p) / 0.2, p_new)]
        t, p = t + abs(p_new - p) / 0.2, p_new
    pump = [(a, b) for a, b in pump if a <= HOUR_S] + [(HOUR_S, q)]
    choke = [(a, b) for a, b in choke if a <= HOUR_S] + [(HOUR_S + 1, p)]
    return Scenario(
        duration_s=HOUR_S,
        pump_lpm=tuple(pump),
        choke_setpoint_bar=tuple(choke),
        seed=seed,
        name=f"h0_robustness_{seed}",
    )


def run(seed: int) -> dict:
    well = load_well()
    frame = simulate(schedule(seed), well).frame
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    log = read_log(buf.getvalue(), well=well, name=f"h0_robustness_{seed}.parquet")
    calibration = Diagnoser(well).calibrate(log, (0.0, 600.0))
    out: dict = {"seed": seed}
    for detector in ("t", "gaussian"):
        diagnosis = Diagnoser(well, DiagnoserSettings(detector=detector)).run(log, calibration)
        out[detector] = {
            "events": [e.to_dict() for e in diagnosis.events],
            "monitored_h": float(diagnosis.monitoring.sum() * log.sample_period_s / 3600.0),
        }
    return out


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    first = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    seeds = range(first, first + count)
    totals = {"t": [0, 0.0], "gaussian": [0, 0.0]}
    for seed in seeds:
        result = run(seed)
        print(json.dumps(result), flush=True)
        for k in totals:
            totals[k][0] += len(result[k]["events"])
            totals[k][1] += result[k]["monitored_h"]
    for k, (n, hours) in totals.items():
        print(f"{k}: {n} events in {len(seeds)} h ({hours:.2f} h monitored): {n / len(seeds):.3f} per hour")


if __name__ == "__main__":
    main()
