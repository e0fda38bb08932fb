"""Simulator speed: one hour at 10 Hz (the bundled incident-free hour, and the same hour with a long gas
influx, the slower path because gas transport is then computed every step)."""

from __future__ import annotations

import time
from dataclasses import replace

from drilldiag.simulate import Incident, simulate
from drilldiag.simulate.samples import sample_cases


def main() -> None:
    hour = next(c.scenario for c in sample_cases() if c.name == "incident_free_1h")
    gas = replace(hour, incidents=(Incident("gas_influx", 700.0, 3000.0, 100.0, ramp_s=5.0),))
    for label, scenario in (("incident-free 1 h", hour), ("1 h with 38 min gas influx", gas)):
        start, cpu = time.perf_counter(), time.process_time()
        result = simulate(scenario)
        elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
        steps = len(result.frame) * round(scenario.plant.sample_period_s / scenario.plant.step_s)
        print(
            f"simulate {label}: {elapsed:.1f} s wall, {cpu:.1f} s CPU for {len(result.frame)} samples "
            f"({steps} internal steps of {scenario.plant.step_s} s, {scenario.plant.cells} cells per conduit)"
        )


if __name__ == "__main__":
    main()
