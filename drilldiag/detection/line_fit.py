"""The likelihood rule's fit along each direction (:func:`~drilldiag.detection.isolation.isolate_likelihood`),
compiled: one pass over the window per candidate and iteration instead of a dozen numpy arrays.

For every candidate direction d (row c of ``directions``) and the S-whitened window yᵢ = (wᵢ − μ₀)L, sᵢ =
(profileᵢ ∘ d)L, the magnitude v ≥ 0 that maximises the multivariate-t log-likelihood of yᵢ − v·sᵢ, by
iteratively reweighted least squares (the EM update for a t location along a line), and the gain

    (ν + p)/2 · Σᵢ [ln(1 + |yᵢ|²/ν) − ln(1 + |yᵢ − v sᵢ|²/ν)]

over v = 0. All candidates iterate together and stop when every one has converged, as the numpy
expression did, so each gets the same number of updates. The sum over i is numpy's pairwise summation
(:func:`_pairwise_sum`), the per-row dot products run in index order: against the former numpy
expression (BLAS products, einsum's SIMD sums) the gains and magnitudes agree to rounding
(tests/detection/test_line_fit.py asks 1e-12 of the sum's scale (ν+p)/2·Σ|terms| and of v; on 48
decisions recorded from a tiled log the scores differed by at most 8e-16 relative, and every choice,
ranking and runner-up was the same).
"""

from __future__ import annotations

import numpy as np

from drilldiag.compiled import compiled

#: Relative change of v below which an IRLS update counts as converged.
CONVERGED = 1e-10


@compiled
def _block_sum(a: np.ndarray, lo: int, n: int) -> float:  # pragma: no cover - compiled
    """numpy's pairwise sum of a[lo:lo+n] for n <= 128: eight running sums, then the rest in order."""
    if n < 8:
        res = -0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - n % 8:
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@compiled
def _pairwise_sum(a: np.ndarray, lo: int, n: int) -> float:  # pragma: no cover - compiled
    """Σ a[lo:lo+n] in numpy's order (``np.add.reduce`` on a contiguous row: blocks of up to 128 by
    :func:`_block_sum`, longer runs halved at a multiple of 8 and the halves added), so that the gain is
    the sum numpy would form of the same terms. The halving is walked with an explicit stack: numba's
    cache does not load a recursive function safely."""
    todo = np.empty((128, 2), dtype=np.int64)  # (start, length); length -1: add the two values on top
    values = np.empty(64)
    top, count = 0, 0
    todo[0, 0], todo[0, 1] = lo, n
    while top >= 0:
        start, length = todo[top, 0], todo[top, 1]
        top -= 1
        if length < 0:
            count -= 1
            values[count - 1] = values[count - 1] + values[count]
        elif length <= 128:
            values[count] = _block_sum(a, start, length)
            count += 1
        else:
            half = length // 2
            half -= half % 8
            todo[top + 1, 0], todo[top + 1, 1] = 0, -1
            todo[top + 2, 0], todo[top + 2, 1] = start + half, length - half
            todo[top + 3, 0], todo[top + 3, 1] = start, half
            top += 3
    return values[0]


@compiled
def t_line_fits(
    whitened: np.ndarray,
    mu0: np.ndarray,
    scale_inv_chol: np.ndarray,
    nu: float,
    profile: np.ndarray,
    directions: np.ndarray,
    iterations: int,
) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """(gain, v), each (C,): see the module docstring. whitened, profile: (m, p); directions: (C, p);
    scale_inv_chol: L with S⁻¹ = L Lᵀ; at most ``iterations`` IRLS updates."""
    m, p = whitened.shape
    n_c = directions.shape[0]
    y = np.zeros((m, p))
    for i in range(m):
        for j in range(p):
            e = whitened[i, j] - mu0[j]
            for k in range(p):
                y[i, k] += e * scale_inv_chol[j, k]
    yy = np.zeros(m)
    sy = np.zeros((n_c, m))
    ss = np.zeros((n_c, m))
    s = np.empty(p)
    for c in range(n_c):
        for i in range(m):
            s[:] = 0.0
            for j in range(p):
                e = profile[i, j] * directions[c, j]
                for k in range(p):
                    s[k] += e * scale_inv_chol[j, k]
            for k in range(p):
                sy[c, i] += s[k] * y[i, k]
                ss[c, i] += s[k] * s[k]
    for i in range(m):
        for k in range(p):
            yy[i] += y[i, k] * y[i, k]
    weight = nu + p
    v = np.zeros(n_c)
    v_new = np.zeros(n_c)
    for _ in range(iterations):
        done = True
        for c in range(n_c):
            vc = v[c]
            num = 0.0
            den = 0.0
            for i in range(m):
                r2 = yy[i] - 2 * vc * sy[c, i] + vc * vc * ss[c, i]
                if r2 < 0.0:
                    r2 = 0.0
                w = weight / (nu + r2)
                den += w * ss[c, i]
                num += w * sy[c, i]
            if den > 0:
                x = num / den
                v_new[c] = x if not x < 0.0 else 0.0
            else:
                v_new[c] = 0.0
            if not abs(v_new[c] - vc) <= CONVERGED * max(1.0, abs(vc)):
                done = False
        v[:] = v_new
        if done:
            break
    log_h0 = np.empty(m)
    for i in range(m):
        log_h0[i] = np.log1p(yy[i] / nu)
    terms = np.empty(m)
    gain = np.empty(n_c)
    for c in range(n_c):
        vc = v[c]
        for i in range(m):
            r2 = yy[i] - 2 * vc * sy[c, i] + vc * vc * ss[c, i]
            if r2 < 0.0:
                r2 = 0.0
            terms[i] = log_h0[i] - np.log1p(r2 / nu)
        gain[c] = weight / 2 * _pairwise_sum(terms, 0, m)
    return gain, v
