"""Single incidents on the simulator, diagnosed with the default settings: delay, type, position, size.

Each case: steady pump flow and choke set-point, calibration on 0-600 s, the incident from 700 s
(``ramp_s`` ramp) to 1000 s. Cases are `type q_lpm p_c_bar position magnitude seed [ramp_s]`.

    .venv/bin/python tools/incident_cases.py                  # the cases quoted in the issue notes
    .venv/bin/python tools/incident_cases.py washout 800 35 1 100 21
"""

from __future__ import annotations

import io
import sys

from drilldiag import Diagnoser, load_well, read_log
from drilldiag.simulate.run import simulate
from drilldiag.simulate.scenario import Incident, Scenario

START_S = 700.0
CASES = [
    ("lost_circulation", 1500, 15, 1, 50, 1, 10),
    ("lost_circulation", 600, 15, 2, 50, 2, 10),
    ("lost_circulation", 1000, 15, 4, 50, 3, 10),
    ("lost_circulation", 400, 15, 3, 50, 4, 10),
    ("lost_circulation", 270, 5, 2, 50, 25, 30),
    ("washout", 800, 35, 1, 100, 21, 30),
    ("washout", 1400, 10, 4, 60, 26, 30),
    ("gas_influx", 1000, 15, 3, 30, 22, 30),
    ("pack_off", 600, 10, 4, 0.5, 23, 30),
    ("bit_plugging", 500, 20, 0, 0.15, 24, 30),
]


def run(kind: str, q: float, p_c: float, position: int, magnitude: float, seed: int, ramp_s: float) -> list:
    well = load_well()
    where = None if kind in ("bit_plugging",) else int(position)
    incident = Incident(
        type=kind, start_s=START_S, end_s=1000.0, magnitude=magnitude, position=where, ramp_s=ramp_s
    )
    scenario = Scenario(
        duration_s=1100.0,
        pump_lpm=((0, q),),
        choke_setpoint_bar=((0, p_c),),
        incidents=(incident,),
        seed=seed,
    )
    buf = io.BytesIO()
    simulate(scenario, well).frame.to_parquet(buf, index=False)
    log = read_log(buf.getvalue(), well=well, name=f"{kind}_{seed}.parquet")
    diagnoser = Diagnoser(well)
    diagnosis = diagnoser.run(log, diagnoser.calibrate(log, (0.0, 600.0)))
    return [
        (e.type, e.position, round(e.start_s - START_S, 1), round(e.magnitude or 0.0, 3))
        for e in diagnosis.events
    ]


def main() -> None:
    args = sys.argv[1:]
    cases = [(args[0], *map(float, args[1:6]), float(args[6]) if len(args) > 6 else 30.0)] if args else CASES
    for kind, q, p_c, position, magnitude, seed, ramp in cases:
        events = run(kind, q, p_c, int(position), magnitude, int(seed), ramp)
        print(
            f"{kind} {magnitude:g} at position {int(position)}, {q:g} L/min, {p_c:g} bar, seed {int(seed)}: "
            f"(type, position, delay s, size) = {events}",
            flush=True,
        )


if __name__ == "__main__":
    main()
