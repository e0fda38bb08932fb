"""Where a long run's memory goes: a `drilldiag` command in this process, with its resident memory and
the stage it is in printed every few seconds.

Run: ``.venv/bin/python -m benchmarks.memory_timeline diagnose LOG --calibration 0:600`` (any drilldiag
command line; ``DRILLDIAG_TIMELINE_S``: seconds between lines, default 2). Each line on stderr is the
elapsed wall time, the resident set size and the innermost drilldiag frames of the main thread; the last
line is the peak RSS and the CPU and wall time. Not part of ``make bench`` (it times nothing): it is for
finding which stage holds memory, cheaply, on a log of a few hours.
"""

from __future__ import annotations

import os
import resource
import sys
import threading
import time
import traceback

from drilldiag.cli import main as drilldiag_main


def _rss_mb() -> float:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _stages(thread_id: int) -> str:
    frame = sys._current_frames().get(thread_id)
    stack = traceback.extract_stack(frame) if frame is not None else []
    inner = [
        f"{os.path.basename(f.filename)}:{f.name}:{f.lineno}" for f in stack if "drilldiag" in f.filename
    ]
    return " > ".join(inner[-4:])


def main() -> None:
    every = float(os.environ.get("DRILLDIAG_TIMELINE_S", "2"))
    main_id = threading.main_thread().ident
    wall0, cpu0 = time.time(), time.process_time()

    def sample() -> None:
        while True:
            time.sleep(every)
            line = f"{time.time() - wall0:7.1f} s  RSS {_rss_mb():6.0f} MB  {_stages(main_id)}"
            print(line, file=sys.stderr, flush=True)

    threading.Thread(target=sample, daemon=True).start()
    try:
        drilldiag_main(sys.argv[1:])
    finally:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        cpu, wall = time.process_time() - cpu0, time.time() - wall0
        print(f"peak RSS {peak:.0f} MB, CPU {cpu:.1f} s, wall {wall:.1f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
