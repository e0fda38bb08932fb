"""drilldiag/memory.py: with the mmap threshold pinned, freed full-length arrays leave the process.

Without it glibc raises the threshold to the size of each mmapped block freed, so the next arrays of
that size come from the heap and stay resident once freed while a live allocation sits above them. The
child process allocates 24 arrays of 7 MB (a channel of a day at 10 Hz), each followed by a small array
that stays alive, then frees the large ones: pinned, their 158 MiB are returned (resident size falls by
at least 90 % of it). Run in a child: the setting is process-wide. What glibc does when left to itself
is not asserted: alone it kept all 158 MiB, but in one whole-suite run it returned them, so that half
depends on the machine's state and is measured in benchmarks/memory_timeline.py instead.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from drilldiag import memory

CHILD = """
import numpy as np
from drilldiag.memory import keep_large_arrays_mapped

def rss_mb():
    with open("/proc/self/status") as status:
        return next(int(l.split()[1]) for l in status if l.startswith("VmRSS")) / 1024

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


def _returned_mb() -> float:
    done = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, check=True)
    return float(done.stdout)


@pytest.mark.skipif(memory._MALLOPT is None, reason="not glibc: the threshold is not set this way")
def test_freed_day_length_arrays_leave_the_process_once_the_threshold_is_pinned():
    size_mb = 24 * 864_000 * 8 / 2**20
    assert _returned_mb() >= 0.9 * size_mb


def test_releasing_freed_memory_runs_wherever_drilldiag_does():
    memory.release_freed_memory()  # glibc or not, pyarrow present (a dependency)
