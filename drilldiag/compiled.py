"""numba compilation for the per-sample loops and kernels: cached, IEEE arithmetic, SIMD-friendly.

No fastmath, so every sum keeps its order and the compiled loops give the interpreted code's numbers.
``error_model="numpy"``: Python's zero-divisor check on every division is a branch that keeps LLVM
from vectorising a loop; the compiled functions divide only by quantities that cannot be zero.
The machine code is cached beside the module, or in the user's cache folder when the install is
read-only (numba's own fallback); with no writable place at all it is compiled once per process.
"""

from __future__ import annotations

from collections.abc import Callable

import numba


def compiled(fn: Callable, **options) -> Callable:
    """``fn`` compiled by numba with the options above (``options`` adds to them, e.g. nogil=True)."""
    options = {"error_model": "numpy", **options}
    try:
        return numba.njit(cache=True, **options)(fn)
    except RuntimeError:  # numba: "cannot cache function ...: no locator available"
        return numba.njit(**options)(fn)
