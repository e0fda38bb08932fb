"""Diagnoser speed: calibrate and run on the bundled incident-free hour and on the lost-circulation
case (45 min, three large losses: the t-GLRT's localization runs while alarmed); streaming cost per
sample. CPU seconds (process time, both threads of the GLRT pool counted)."""

from __future__ import annotations

import time
from pathlib import Path

from drilldiag import Diagnoser, load_well, read_log

SAMPLES = Path(__file__).resolve().parent.parent / "sample_data"
SAMPLE = SAMPLES / "incident_free_1h.parquet"
INCIDENTS = SAMPLES / "lost_circulation.csv"


def main() -> None:
    well = load_well()
    log = read_log(SAMPLE, well=well)
    diagnoser = Diagnoser(well)
    t0 = time.process_time()
    calibration = diagnoser.calibrate(log, (0.0, 600.0))
    t1 = time.process_time()
    diagnosis = diagnoser.run(log, calibration)
    t2 = time.process_time()
    print(f"calibrate on 600 s of H0: {t1 - t0:.2f} s CPU")
    print(
        f"run on {len(log)} samples ({len(log) * log.sample_period_s / 3600:.2f} h): {t2 - t1:.2f} s CPU, "
        f"{len(diagnosis.events)} events"
    )
    incidents = read_log(INCIDENTS, well=well)
    t0 = time.process_time()
    diagnosis = diagnoser.run(incidents, diagnoser.calibrate(incidents, (0.0, 600.0)))
    print(
        f"calibrate (0:600) and run on {INCIDENTS.name}, {len(incidents)} samples: "
        f"{time.process_time() - t0:.2f} s CPU, {len(diagnosis.events)} events"
    )
    stream = diagnoser.stream(calibration)
    rows = log.frame.iloc[:3000].to_dict("records")
    t3 = time.perf_counter()
    for row in rows:
        stream.push(row)
    t4 = time.perf_counter()
    print(f"streaming push: {(t4 - t3) / len(rows) * 1e3:.2f} ms per sample (wall), 100 ms budget at 10 Hz")


if __name__ == "__main__":
    main()
