"""drilldiag/memory.py: with the mmap threshold pinned, freed full-length arrays leave the process.

Without it glibc raises the threshold to the size of each mmapped block freed, so the next arrays of
that size come from the heap and stay resident once freed while a live allocation sits above them. The
child process allocates 24 arrays of 7 MB (a channel of a day at 10 Hz), each followed by a small array
that stays alive, then frees the large ones: pinned, their 158 MiB are returned (resident size falls by
at least 90 % of it); left to glibc, most of it stays. Run in a child: the setting is process-wide.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from drilldiag import memory

CHILD = """
import sys
import numpy as np
from drilldiag.memory import keep_large_arrays_mapped

def rss_mb():
    with open("/proc/self/status") as status:
        return next(int(l.split()[1]) for l in status if l.startswith("VmRSS")) / 1024

if sys.argv[1] == "pinned":
    keep_large_arrays_mapped()
np.ones(864_000).sum()  # one mmapped block freed: glibc's threshold moves up to its size
large, small = [], []
for _ in range(24):
    large.append(np.ones(864_000))
    small.append(np.ones(2_000))  # stays alive above the large one in the heap
before = rss_mb()
large.clear()
print(before - rss_mb())
"""


def _returned_mb(mode: str) -> float:
    done = subprocess.run([sys.executable, "-c", CHILD, mode], capture_output=True, text=True, check=True)
    return float(done.stdout)


@pytest.mark.skipif(memory._MALLOPT is None, reason="not glibc: the threshold is not set this way")
def test_freed_day_length_arrays_leave_the_process_once_the_threshold_is_pinned():
    size_mb = 24 * 864_000 * 8 / 2**20
    assert _returned_mb("pinned") >= 0.9 * size_mb
    assert _returned_mb("default") < 0.5 * size_mb  # what the pinning is for


def test_releasing_freed_memory_runs_wherever_drilldiag_does():
    memory.release_freed_memory()  # glibc or not, pyarrow present (a dependency)
