"""ln(1 + t) for compiled loops, written so that the compiler turns a loop of them into SIMD code.

The t-GLRT (eq. 14) is N(N+1)/2 logarithms per sample and nothing else of weight. numba calls the C
library's ``log1p`` one value at a time, because the pip-installed llvmlite is not built with Intel's
SVML, the only vector maths library numba knows. This is the C library's own algorithm instead
(fdlibm / musl ``log``: range reduction to [√2/2, √2) on the exponent bits, then the degree-14 odd
polynomial in s = f/(2+f), error < 1 ulp), without branches, so that LLVM's loop vectoriser can run
four at a time on AVX2. ln(1 + t) is ln(u) with u = 1 + t, plus the first-order correction
(t − (u − 1))/u for the rounding of u, as fdlibm's ``log1p`` does it.

Against glibc's ``log1p`` it differs by at most one unit in the last place, on about one value in 200
(measured on 2·10⁶ values from 1e-300 to 1e300; tests/detection/test_simd_log.py).

Only for t ≥ 0 (u ≥ 1 is then a normal number): the t-GLRT's d/ν. ``+inf`` gives ``+inf``.
Compile callers with ``error_model="numpy"``: Python's check for a zero divisor on every division is
a branch that stops the vectoriser (no divisor here can be zero). numba inlines this function into
its callers and their cache does not see an edit here: touch the callers' modules after one.
"""

from __future__ import annotations

import math

import numba
from numba import types
from numba.extending import intrinsic

# fdlibm e_log.c: ln 2 split in a high part with trailing zeros and the rest; the Remez coefficients.
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_LG1 = 6.666666666666735130e-01
_LG2 = 3.999999999940941908e-01
_LG3 = 2.857142874366239149e-01
_LG4 = 2.222219843214978396e-01
_LG5 = 1.818357216161805012e-01
_LG6 = 1.531383769920937332e-01
_LG7 = 1.479819860511658591e-01

_SQRT_HALF_HIGH = 0x3FE6A09E  # high word of √2/2: mantissas from there up map to [√2/2, √2)
_MANTISSA = 0x000FFFFFFFFFFFFF
_TWO_52 = 0x4330000000000000  # bits of 2⁵²: OR-ing a small integer in gives 2⁵² + that integer


@intrinsic
def _bits(typingctx, x):  # pragma: no cover - compiled
    """The IEEE bits of a float64 as an int64 (a bit cast, no conversion)."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.int64))

    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, i):  # pragma: no cover - compiled
    """The float64 whose IEEE bits are the int64 ``i``."""

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], context.get_value_type(types.float64))

    return types.float64(types.int64), codegen


@numba.njit(inline="always", error_model="numpy")
def log1p(t: float) -> float:  # pragma: no cover - compiled
    """ln(1 + t) for t ≥ 0, within one ulp of the C library's ``log1p``; see the module docstring."""
    u = 1.0 + t
    ix = _bits(u) + ((0x3FF00000 - _SQRT_HALF_HIGH) << 32)
    # u = 2^k · x with x in [√2/2, √2); k converted to float exactly through the 2⁵² trick, since
    # AVX2 has no vector int64 → float64 conversion.
    k = _from_bits((ix >> 52) | _TWO_52) - (4503599627370496.0 + 1023.0)
    x = _from_bits((ix & _MANTISSA) + (_SQRT_HALF_HIGH << 32))
    correction = (1.0 - (u - t) if u >= 2.0 else t - (u - 1.0)) / u
    f = x - 1.0
    hfsq = 0.5 * f * f
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    r = z * (_LG1 + w * (_LG3 + w * (_LG5 + w * _LG7))) + w * (_LG2 + w * (_LG4 + w * _LG6))
    value = s * (hfsq + r) + (k * _LN2_LO + correction) - hfsq + f + k * _LN2_HI
    return value if u != math.inf else math.inf
