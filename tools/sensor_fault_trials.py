"""False alarms and detections with sensor faults present (issue 16), on simulated logs.

Per seed, three simulated logs at 1500 L/min and 15 bar with the simulator's default noise, calibrated
on 0-600 s (the designs of tests/sensors/test_injected_faults.py, and a third for the smallest losses):

* ``faults``: incident-free, seven faults (q_c frozen 10 min, q_c at 0 for 60 s, p_p and p_c frozen,
  two p_p spikes, a p_a2 drift, a p_a3 dropout): every event is a false alarm;
* ``losses``: five losses of 300-1000 L/min before, inside, across and after frozen-meter stretches and
  during a p_a2 drift;
* ``small``: losses of 25, 50 and 100 L/min during a p_a2 drift (detection goes on), and losses of 50
  and 100 L/min that begin under a frozen q_c and go on after it;
* ``reduced``: losses of 25, 50 and 100 L/min while p_d is frozen (10 min: the no_bit_pressure layout
  runs) and while p_a1 is frozen (10 min: the bit_pressure_only layout runs), and a 300 L/min loss going
  on when q_c freezes for 100 s (every layout needs q_c: muted; the magnitudes before and after it).

    .venv/bin/python tools/sensor_fault_trials.py 2 3          # seeds; one JSON line per log, then totals
    .venv/bin/python tools/sensor_fault_trials.py 2 3 reduced  # only the logs named
"""

from __future__ import annotations

import json
import sys

from drilldiag import Diagnoser, DiagnoserSettings, load_well
from drilldiag.simulate import simulate
from drilldiag.simulate.sensor_faults import as_log, drifting, frozen, seven_faults, steady_scenario


def faults_log(seed: int):
    return as_log(seven_faults(simulate(steady_scenario(2400.0, seed)).frame)), ()


LOSSES = ((700.0, 850.0, 300.0), (1050.0, 1200.0, 1000.0), (1400.0, 1550.0, 300.0))
LOSSES += ((1850.0, 2150.0, 600.0), (2500.0, 2650.0, 300.0))


def losses_log(seed: int):
    frame = simulate(steady_scenario(2800.0, seed, LOSSES)).frame
    for a, b in ((950.0, 1250.0), (1700.0, 1900.0)):
        frame = frozen(frame, "q_c_lpm", a, b)
    return as_log(drifting(frame, "p_a2_bar", 2300.0, 2700.0, 0.3)), LOSSES


SMALL = ((900.0, 1000.0, 25.0), (1150.0, 1250.0, 50.0), (1400.0, 1500.0, 100.0))
SMALL += ((1850.0, 2050.0, 100.0), (2350.0, 2550.0, 50.0))


def small_log(seed: int):
    frame = simulate(steady_scenario(2700.0, seed, SMALL)).frame
    frame = drifting(frame, "p_a2_bar", 700.0, 1600.0, 0.1)
    for a, b in ((1700.0, 1900.0), (2200.0, 2400.0)):
        frame = frozen(frame, "q_c_lpm", a, b)
    return as_log(frame), SMALL


REDUCED = ((800.0, 900.0, 25.0), (950.0, 1050.0, 50.0), (1100.0, 1200.0, 100.0))
REDUCED += ((1600.0, 1700.0, 25.0), (1750.0, 1850.0, 50.0), (1900.0, 2000.0, 100.0))
REDUCED += ((2250.0, 2500.0, 300.0),)


def reduced_log(seed: int):
    frame = simulate(steady_scenario(2600.0, seed, REDUCED)).frame
    frame = frozen(frame, "p_d_bar", 700.0, 1300.0)
    frame = frozen(frame, "p_a1_bar", 1500.0, 2100.0)
    return as_log(frozen(frame, "q_c_lpm", 2300.0, 2400.0)), REDUCED


def trial(name: str, seed: int, make) -> dict:
    log, losses = make(seed)
    diagnoser = Diagnoser(load_well(), DiagnoserSettings())
    d = diagnoser.run(log, diagnoser.calibrate(log, (0.0, 600.0)))
    found, false = [], []
    for e in d.events:
        hit = next((x for x in losses if x[0] <= e.start_s <= x[1] and e.type == "lost_circulation"), None)
        (found if hit else false).append(e)
    return {
        "log": name,
        "seed": seed,
        "losses": [
            {
                "start_s": a,
                "lpm": m,
                "detected_s": next((round(e.start_s - a, 1) for e in found if a <= e.start_s <= b), None),
                "magnitude": [round(e.magnitude) for e in found if a <= e.start_s <= b],
                "position": next((e.position for e in found if a <= e.start_s <= b), None),
            }
            for a, b, m in losses
        ],
        "false_alarms": [(e.type, round(e.start_s), round(e.magnitude)) for e in false],
        "sensor_faults": sorted({(f.channel, f.kind) for f in d.sensor_faults}),
        "fault_notes": [n for n in d.notes if n.startswith("sensor fault")],
        "monitored_fraction": round(float(d.monitoring.mean()), 3),
        "hours": round(float(d.time_s[-1] - d.time_s[0]) / 3600.0, 3),
    }


LOGS = {"faults": faults_log, "losses": losses_log, "small": small_log, "reduced": reduced_log}


def main(seeds: list[int], names: list[str]) -> None:
    rows = []
    for seed in seeds:
        for name in names:
            rows.append(trial(name, seed, LOGS[name]))
            print(json.dumps(rows[-1]), flush=True)
    n_false = sum(len(r["false_alarms"]) for r in rows)
    hours = sum(r["hours"] for r in rows)
    print(json.dumps({"false_alarms": n_false, "hours": round(hours, 2), "logs": len(rows)}))


if __name__ == "__main__":
    args = sys.argv[1:]
    seeds = [int(a) for a in args if a.isdigit()] or [2, 3]
    main(seeds, [a for a in args if not a.isdigit()] or list(LOGS))
