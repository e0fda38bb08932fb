"""Freed memory handed back to the operating system, so that a long run's peak does not sit on top of it.

Two allocators keep what was freed for their own reuse instead of returning it:

* pyarrow's memory pool (mimalloc or jemalloc) holds the columns a Parquet read brought in. When the
  diagnosis drops the log's ``ref_`` columns (ground truth, never read), the pool keeps their pages: on a
  day at 10 Hz, 82 MB that no numpy array can reuse, resident through the whole run.
* glibc's malloc keeps freed blocks below its mmap threshold in its heap; ``malloc_trim`` returns the
  free pages (about 20 MB more after the same read). Worse, the threshold moves: each freed mmapped
  block raises it to that block's size (up to 32 MB), so after the first full-length array is freed the
  next ones (7 MB a channel for a day at 10 Hz) are carved from the heap, whose holes later arrays of
  other sizes only partly reuse. :func:`keep_large_arrays_mapped` pins the threshold at glibc's default
  of 128 KiB: every full-length array is then its own mapping, returned whole when freed.

Neither changes a number: the memory is free either way, this only makes the resident size say so.
Measured in benchmarks/memory_timeline.py runs (docs/method.md, "Memory of a long run").
"""

from __future__ import annotations

import ctypes

#: mallopt's parameter number for the mmap threshold (glibc's malloc.h) and the threshold pinned.
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_BYTES = 128 * 1024

try:
    _LIBC = ctypes.CDLL(None)
except OSError:
    _LIBC = None
# glibc only; elsewhere (musl, macOS) these are absent and the allocator is left as it is.
_TRIM = getattr(_LIBC, "malloc_trim", None)
_MALLOPT = getattr(_LIBC, "mallopt", None)


def keep_large_arrays_mapped() -> None:
    """Pin malloc's mmap threshold at 128 KiB for this process (see the module docstring); call it before
    a long run allocates its arrays."""
    if _MALLOPT is not None:
        _MALLOPT(M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)


def release_freed_memory() -> None:
    """Return what pyarrow's pool and malloc hold free to the operating system (a few ms)."""
    import pyarrow  # already imported by any Parquet read; the import costs nothing then

    pyarrow.default_memory_pool().release_unused()
    if _TRIM is not None:
        _TRIM(0)
