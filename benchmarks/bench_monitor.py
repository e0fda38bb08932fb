"""Live latency: from writing the row that confirms an event to the event's "start" line of
``drilldiag monitor --follow`` (budget 0.5 s).

The bundled lost-circulation log is written to a file the monitor follows (a saved calibration, so that
it starts at once): the rows up to 50 s before the loss at once, and once the monitor has read them (its
"waiting for new ones" note), one row every 0.1 s as a 10 Hz logger writes them. The confirming row is
found in-process, the first row after which the streaming diagnosis holds the event; the latency is the
wall time from its write to the arrival of the monitor's start line.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from drilldiag import Diagnoser, load_well, read_log
from drilldiag.pipeline.serialize import save_calibration

SAMPLE = Path(__file__).resolve().parent.parent / "sample_data" / "lost_circulation.csv"
CALIBRATION_S = (0.0, 600.0)
REAL_TIME_FROM_S, STOP_S = 650.0, 720.0
BUDGET_S = 0.5


def _confirming_row(diagnoser: Diagnoser, calibration, rows: list[dict]) -> tuple[int, float]:
    """(index of the first row after which the stream holds an event, that event's start)."""
    stream = diagnoser.stream(calibration)
    for k, row in enumerate(rows):
        stream.push(row)
        if row["time_s"] >= REAL_TIME_FROM_S and stream.events:
            return k, stream.events[0].start_s
    raise RuntimeError("no event before the end of the benchmark's stretch")


def main() -> None:
    well = load_well()
    log = read_log(SAMPLE, well=well)
    diagnoser = Diagnoser(well)
    calibration = diagnoser.calibrate(log, CALIBRATION_S)
    lines = SAMPLE.read_text(encoding="utf-8").splitlines()
    rows = log.frame.to_dict("records")
    confirming, start_s = _confirming_row(diagnoser, calibration, rows)
    with tempfile.TemporaryDirectory() as folder:
        saved, path = Path(folder) / "calibration.json", Path(folder) / "growing.csv"
        save_calibration(calibration, saved)
        first = next(k for k, row in enumerate(rows) if row["time_s"] >= REAL_TIME_FROM_S)
        path.write_text("\n".join(lines[: first + 1]) + "\n", encoding="utf-8")
        command = [sys.executable, "-m", "drilldiag.cli", "monitor", str(path), "--follow"]
        command += ["--calibration-file", str(saved), "--jsonl", "-"]
        proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        arrivals: list[tuple[float, dict]] = []

        def listen() -> None:
            for line in proc.stdout:
                arrivals.append((time.perf_counter(), json.loads(line)))

        threading.Thread(target=listen, daemon=True).start()
        for line in proc.stderr:  # the rows before the real-time stretch are caught up first
            if "waiting for new ones" in line:
                break
        threading.Thread(target=proc.stderr.read, daemon=True).start()
        written: dict[int, float] = {}
        with open(path, "a", encoding="utf-8") as handle:
            clock = time.perf_counter() - rows[first]["time_s"]
            for k in range(first, len(rows)):
                t = rows[k]["time_s"]
                if t > STOP_S:
                    break
                time.sleep(max(0.0, clock + t - time.perf_counter()))
                handle.write(lines[k + 1] + "\n")
                handle.flush()
                written[k] = time.perf_counter()
        time.sleep(2.0)
        proc.send_signal(signal.SIGTERM)
        proc.wait(60)
    starts = [(at, c) for at, c in arrivals if c["kind"] == "start" and c["start_s"] == start_s]
    if not starts:
        print("monitor: no start line for the event (is the monitor behind?)")
        return
    latency = starts[0][0] - written[confirming]
    verdict = "within" if latency <= BUDGET_S else "OVER"
    print(
        f"monitor --follow: event at {start_s:g} s confirmed by row {confirming + 1} "
        f"(t = {rows[confirming]['time_s']:g} s); its start line {latency:.3f} s after that row was written "
        f"({verdict} the {BUDGET_S:g} s budget)"
    )


if __name__ == "__main__":
    main()
