"""Windowed GLRT statistics for a change in the mean of Θ (eq. 14-15), t and Gaussian, exact.

Window convention (docs/contracts.md §4): x is (n, p) in time order, k = 0..n−1; the candidate change times at
sample k are max(0, k−N+1) ≤ j ≤ k−Ñ (N = ``window``, Ñ = ``min_window``), and g[k] = NaN where that
range is empty. An optional ``valid`` mask (n,) restarts the windows: no window contains a sample where
``valid`` is False (or where x has a NaN), and g is NaN there. This is how pump stops suppress detection
without breaking causality.

- ``glrt_t``: eq. 14 for a multivariate t law (μ₀, S, ν) with μ̂₁ the window mean (eq. 15), i.e.
  g(k) = max_j (p+ν)/2 Σᵢ₌ⱼᵏ [ln(1 + dᵢ(μ₀)/ν) − ln(1 + dᵢ(μ̂₁)/ν)], dᵢ(μ) = (Θᵢ−μ)ᵀS⁻¹(Θᵢ−μ).
  Because μ̂₁ is the sample mean and not the t-MLE, g can be negative; it is not clipped.
- ``glrt_gaussian``: max_j (k−j+1)/2 · (μ̂₁−μ₀)ᵀ cov⁻¹ (μ̂₁−μ₀), the known-covariance Gaussian GLRT.
- ``glrt_univariate``: one Gaussian GLRT per column, (n, p).

Each is a :class:`Statistic` (``t_statistic``, ``gaussian_statistic``, ``univariate_statistic``).
:func:`glrt` also returns start[k] = the maximising j (−1 where g is NaN), so that the caller can form
μ̂₁ = mean(x[start..k]) for isolation; :class:`GlrtStream` gives the same pair one sample at a time.

How it is computed. Samples are transformed once, yᵢ = Lᵀ(Θᵢ−μ₀) with L the Cholesky factor of S⁻¹, so
every quadratic form is a squared norm. Each sample k sees the N most recent rows (zero-padded before
the start); inside that window suffix sums give every window mean ȳⱼ, and the compiled kernel (numba,
IEEE arithmetic, no fastmath) evaluates exactly the N(N+1)/2 terms ln(1 + |yᵢ − ȳⱼ|²/ν), i ≥ j, that
eq. 14 needs — the logarithms are the whole cost, so they are done four at a time (``simd_log``,
the C library's algorithm in SIMD form, within one ulp of it). Consecutive samples are processed in
blocks, shared over a small thread pool (the compiled kernels release the GIL). Nothing is
approximated: the streaming classes run the same kernel on their ring buffer.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from drilldiag.compiled import compiled
from drilldiag.detection import simd_log
from drilldiag.errors import DrilldiagError

Kernel = Callable[[np.ndarray], np.ndarray]
"""Maps windows (B, N, p) of transformed samples to g for every window start, (B, N) or (B, N, p)."""

_BLOCK_ELEMENTS = 1_000_000  # samples per block B = this / N² (t): a few MB of work
# Window positions per block of the Gaussian kernels, B = this / N: their (B, N, p) windows and the
# temporaries made from them stay a few MB each (1e6 / N made 32 MB ones, 0.25 GB in flight at once).
_BLOCK_WINDOWS_GAUSSIAN = 150_000
_PARALLEL_MIN_WORK = 5_000_000  # n·N² below which threads cost more than they save


# ---------------------------------------------------------------------------------------------- kernels


def _compiled(fn: Callable) -> Callable:
    """``fn`` compiled (drilldiag.compiled), GIL released for the thread pool."""
    return compiled(fn, nogil=True)


@_compiled
def _t_window_values(w: np.ndarray, nu: float) -> np.ndarray:  # pragma: no cover - compiled
    """(p+ν)/2 Σᵢ₌ⱼ [ln(1 + |wᵢ|²/ν) − ln(1 + |wᵢ − w̄ⱼ|²/ν)] for every window start j: (B, N).

    Exactly N(N+1)/2 + N logarithms per window. d(μ̂₁) is translation invariant, so the rows are
    centred on the newest one first: a large step inside the window then costs no accuracy.
    Row i is visited once and its term added to every window j ≤ i that holds it: the loops over j
    are elementwise, so they compile to SIMD code (four logarithms at a time, see simd_log), while
    each window's sum still runs over i in increasing order.
    """
    b, n_win, p = w.shape
    out = np.empty((b, n_win))
    z = np.empty((n_win, p))
    zbar = np.empty((p, n_win))  # by component, so that the loops over j read it contiguously
    total = np.empty(p)
    log_h0 = np.empty(n_win)
    log_h1 = np.empty(n_win)
    d = np.empty(n_win)
    for s in range(b):
        total[:] = 0.0
        acc = 0.0
        for m in range(n_win - 1, -1, -1):
            q = 0.0
            for c in range(p):
                v = w[s, m, c]
                q += v * v
                z[m, c] = v - w[s, n_win - 1, c]
                total[c] += z[m, c]
            acc += simd_log.log1p(q / nu)
            log_h0[m] = acc
            for c in range(p):
                zbar[c, m] = total[c] / (n_win - m)
        log_h1[:] = 0.0
        for i in range(n_win):
            d[: i + 1] = 0.0
            for c in range(p):
                zc = z[i, c]
                for j in range(i + 1):
                    e = zc - zbar[c, j]
                    d[j] += e * e
            for j in range(i + 1):
                log_h1[j] += simd_log.log1p(d[j] / nu)
        for j in range(n_win):
            out[s, j] = 0.5 * (p + nu) * (log_h0[j] - log_h1[j])
    return out


def _t_kernel(nu: float) -> Kernel:
    nu = float(nu)
    if not (np.isfinite(nu) and nu > 0):
        raise DrilldiagError(f"t-GLRT: degrees of freedom nu must be positive and finite, got {nu}")
    return lambda w: _t_window_values(w, nu)


@_compiled
def _gaussian_window_values(w: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """|Σᵢ₌ⱼ wᵢ|² / (2(N−j)) for every window start j: (B, N)."""
    b, n_win, p = w.shape
    out = np.empty((b, n_win))
    total = np.empty(p)
    for s in range(b):
        total[:] = 0.0
        for m in range(n_win - 1, -1, -1):
            q = 0.0
            for c in range(p):
                total[c] += w[s, m, c]
                q += total[c] * total[c]
            out[s, m] = q / (2.0 * (n_win - m))
    return out


def _gaussian_kernel(w: np.ndarray) -> np.ndarray:
    return _gaussian_window_values(np.ascontiguousarray(w, dtype=float))


@_compiled
def _univariate_window_values(w: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """(Σᵢ₌ⱼ wᵢ,c)² / (2(N−j)) for every window start j and column c: (B, N, p)."""
    b, n_win, p = w.shape
    out = np.empty((b, n_win, p))
    total = np.empty(p)
    for s in range(b):
        total[:] = 0.0
        for m in range(n_win - 1, -1, -1):
            count = 2.0 * (n_win - m)
            for c in range(p):
                total[c] += w[s, m, c]
                out[s, m, c] = total[c] * total[c] / count
    return out


def _univariate_kernel(w: np.ndarray) -> np.ndarray:
    return _univariate_window_values(np.ascontiguousarray(w, dtype=float))


@_compiled
def _best_windows(values, first, last):  # pragma: no cover - compiled
    """Max and argmax over m of values (B, N, p) with m outside first[b] ≤ m ≤ last read as −∞, as
    numpy's argmax finds them (the first maximum; the first NaN, should one occur); NaN / −1 where the
    range is empty."""
    b, n_win, p = values.shape
    g = np.empty((b, p))
    arg = np.empty((b, p), dtype=np.int64)
    for s in range(b):
        lo = first[s]
        for c in range(p):
            if lo > last:
                g[s, c], arg[s, c] = np.nan, -1
                continue
            best = values[s, 0, c] if lo <= 0 <= last else -np.inf
            at = 0
            if best == best:
                for m in range(1, n_win):
                    v = values[s, m, c] if lo <= m <= last else -np.inf
                    if not v <= best:
                        best, at = v, m
                        if v != v:
                            break
            g[s, c], arg[s, c] = best, at
    return g, arg


def _maximise(values: np.ndarray, first: np.ndarray, last: int) -> tuple[np.ndarray, np.ndarray]:
    """Max and argmax over window positions first[b] ≤ m ≤ last; NaN / −1 where that range is empty."""
    g, arg = _best_windows(values if values.ndim == 3 else values[:, :, None], first, last)
    return (g, arg) if values.ndim == 3 else (g[:, 0], arg[:, 0])


# ---------------------------------------------------------------------------------------------- batch


def _run_batch(
    y: np.ndarray,
    valid: np.ndarray,
    kernel: Kernel,
    window: int,
    min_window: int,
    block: int,
    first_output: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    n, p = y.shape
    if n <= first_output:
        shape = (0, *kernel(np.zeros((1, 1, p))).shape[2:])  # (0,) or (0, p), as the kernel gives
        return np.empty(shape), np.empty(shape, dtype=int)
    y = np.where(valid[:, None], y, 0.0)
    padded = np.concatenate((np.zeros((window - 1, p)), y))
    windows = np.lib.stride_tricks.sliding_window_view(padded, window, axis=0).transpose(0, 2, 1)
    # First sample of the current valid run at each k; windows may not reach further back.
    k = np.arange(n)
    run_start = np.maximum.accumulate(np.where(valid, 0, k + 1))
    first = np.maximum(run_start - (k - window + 1), 0)
    first = np.where(valid, first, window)  # invalid sample: empty range
    last = window - 1 - min_window

    def one_block(a: int) -> tuple[np.ndarray, np.ndarray]:
        b = min(a + block, n)
        return _maximise(kernel(np.ascontiguousarray(windows[a:b])), first[a:b], last)

    starts = range(first_output, n, block)
    work = (n - first_output) * window * window
    workers = min(2, os.cpu_count() or 1)
    if workers > 1 and work >= _PARALLEL_MIN_WORK and n - first_output > block:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            parts = list(pool.map(one_block, starts))
    else:
        parts = [one_block(a) for a in starts]
    g = np.concatenate([gp for gp, _ in parts])
    pos = np.concatenate([sp for _, sp in parts])
    offset = (k[first_output:] - window + 1).reshape((n - first_output,) + (1,) * (pos.ndim - 1))
    start = np.where(pos >= 0, pos + offset, -1)
    return g, start


def _settings(window: int, min_window: int) -> tuple[int, int]:
    if int(window) != window or window < 1:
        raise DrilldiagError(f"GLRT window must be a positive integer, got {window}")
    if int(min_window) != min_window or not 0 <= min_window < window:
        raise DrilldiagError(f"GLRT min_window must be an integer in [0, window), got {min_window}")
    return int(window), int(min_window)


def _rows(x: np.ndarray, p: int, valid: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, dtype=float)
    if x.ndim != 2 or x.shape[1] != p:
        raise DrilldiagError(f"GLRT: expected samples of shape (n, {p}), got {x.shape}")
    ok = np.isfinite(x).all(axis=1)
    if valid is not None:
        valid = np.asarray(valid, dtype=bool)
        if valid.shape != (len(x),):
            raise DrilldiagError(f"GLRT: valid mask has shape {valid.shape}, expected ({len(x)},)")
        ok &= valid
    return x, ok


def _whitener(mu0: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """μ₀ and Lᵀ with L Lᵀ = S⁻¹, so that (x−μ₀)ᵀS⁻¹(x−μ₀) = |Lᵀ(x−μ₀)|²."""
    mu0 = np.asarray(mu0, dtype=float).ravel()
    S = np.asarray(S, dtype=float).reshape(len(mu0), len(mu0))
    try:
        inv = linalg.cho_solve(linalg.cho_factor(S, lower=True), np.eye(len(mu0)))
        return mu0, linalg.cholesky((inv + inv.T) / 2, lower=True).T
    except linalg.LinAlgError as exc:
        raise DrilldiagError("GLRT: the scale / covariance matrix is not positive definite") from exc


@dataclass(frozen=True)
class Statistic:
    """One GLRT's null hypothesis: μ₀, the transform of a sample to unit covariance and the kernel.

    Build it with :func:`t_statistic`, :func:`gaussian_statistic` or :func:`univariate_statistic`
    (validated there); :func:`glrt` runs it over a whole array, :class:`GlrtStream` one sample at a time.
    """

    mu0: np.ndarray
    #: Lᵀ with L Lᵀ = S⁻¹ (multivariate statistics) or None (the univariate one, scaled per column).
    lt: np.ndarray | None
    scale: np.ndarray | None
    kernel: Kernel
    #: The t kernel's work per sample grows with N² (every window start against every row), the
    #: Gaussian ones' with N: blocks of samples are sized to keep a block's work about the same.
    work_per_window_squared: bool = False

    @property
    def p(self) -> int:
        return len(self.mu0)

    def rows(self, x: np.ndarray, ok: np.ndarray) -> np.ndarray:
        """Transformed samples (n, p); rows that are not ``ok`` are 0."""
        if self.lt is not None:
            return np.where(ok[:, None], x - self.mu0, 0.0) @ self.lt.T
        return np.where(ok[:, None], (x - self.mu0) / self.scale, 0.0)

    def row(self, r: np.ndarray) -> np.ndarray:
        """One transformed sample (p,) (the streaming form of :meth:`rows`)."""
        if self.lt is not None:
            return self.lt @ (r - self.mu0)
        return (r - self.mu0) / self.scale

    def block(self, window: int) -> int:
        """Samples per batch block (see ``_BLOCK_ELEMENTS`` and ``_BLOCK_WINDOWS_GAUSSIAN``)."""
        if self.work_per_window_squared:
            return max(1, _BLOCK_ELEMENTS // (window * window))
        return max(1, _BLOCK_WINDOWS_GAUSSIAN // window)


def t_statistic(mu0: np.ndarray, S: np.ndarray, nu: float) -> Statistic:
    """Eq. 14 for a multivariate t law (μ₀, S, ν), μ̂₁ the window mean (eq. 15)."""
    kernel = _t_kernel(nu)
    mu0, lt = _whitener(mu0, S)
    return Statistic(mu0, lt, None, kernel, work_per_window_squared=True)


def gaussian_statistic(mu0: np.ndarray, cov: np.ndarray) -> Statistic:
    """The known-covariance multivariate Gaussian GLRT."""
    mu0, lt = _whitener(mu0, cov)
    return Statistic(mu0, lt, None, _gaussian_kernel)


def univariate_statistic(mu0: np.ndarray, var: np.ndarray) -> Statistic:
    """One Gaussian GLRT per column, variances ``var``."""
    mu0, scale = _univariate_scale(mu0, var)
    return Statistic(mu0, None, scale, _univariate_kernel)


def glrt(
    statistic: Statistic,
    x: np.ndarray,
    window: int,
    min_window: int = 0,
    valid: np.ndarray | None = None,
    first_output: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """g and the maximising window start j (−1 where g is NaN) of every sample: (n,) each, or (n, p)
    each for the univariate statistic. The window convention is the module docstring's.

    ``first_output``: g and j only for samples k ≥ first_output ((n − first_output,) each, j still
    counted from row 0); the rows before are history that their windows read. The values are those
    of the whole run's (g at k reads only the window ending at k), without computing g where it is not
    wanted: a short stretch's history is N − 1 rows.
    """
    window, min_window = _settings(window, min_window)
    if int(first_output) != first_output or first_output < 0:
        raise DrilldiagError(f"GLRT first_output must be a non-negative integer, got {first_output}")
    x, ok = _rows(x, statistic.p, valid)
    y = statistic.rows(x, ok)
    block = statistic.block(window)
    return _run_batch(y, ok, statistic.kernel, window, min_window, block, int(first_output))


def glrt_t(
    x: np.ndarray,
    mu0: np.ndarray,
    S: np.ndarray,
    nu: float,
    window: int,
    min_window: int = 0,
    valid: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. 14 t-GLRT (n,) (docs/contracts.md §4); :func:`glrt` with :func:`t_statistic` also gives j*."""
    return glrt(t_statistic(mu0, S, nu), x, window, min_window, valid)[0]


def glrt_gaussian(
    x: np.ndarray,
    mu0: np.ndarray,
    cov: np.ndarray,
    window: int,
    min_window: int = 0,
    valid: np.ndarray | None = None,
) -> np.ndarray:
    """Gaussian GLRT (n,) with known covariance (docs/contracts.md §4)."""
    return glrt(gaussian_statistic(mu0, cov), x, window, min_window, valid)[0]


def glrt_univariate(
    x: np.ndarray,
    mu0: np.ndarray,
    var: np.ndarray,
    window: int,
    min_window: int = 0,
    valid: np.ndarray | None = None,
) -> np.ndarray:
    """One Gaussian GLRT per column (n, p)."""
    return glrt(univariate_statistic(mu0, var), x, window, min_window, valid)[0]


def _univariate_scale(mu0: np.ndarray, var: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mu0 = np.asarray(mu0, dtype=float).ravel()
    var = np.broadcast_to(np.asarray(var, dtype=float), mu0.shape)
    if not np.all(var > 0):
        raise DrilldiagError(f"GLRT: variances must be positive, got {var}")
    return mu0, np.sqrt(var)


# ---------------------------------------------------------------------------------------------- streaming


class GlrtStream:
    """Ring buffer of the N latest transformed samples; push(row) gives the batch (g, start)."""

    def __init__(self, statistic: Statistic, window: int, min_window: int = 0) -> None:
        self._transform, self._p, self._kernel = statistic.row, statistic.p, statistic.kernel
        self._window, self._min_window = _settings(window, min_window)
        self.reset()

    def reset(self) -> None:
        """Forget all samples; the next push is sample k = 0."""
        self._buffer = np.zeros((self._window, self._p))
        self._run = 0
        self._k = 0

    def push(self, row: np.ndarray, valid: bool = True) -> tuple[float | np.ndarray, int | np.ndarray]:
        """Add sample k (p,) and return (g[k], start[k]) exactly as :func:`glrt` would."""
        row = np.asarray(row, dtype=float).ravel()
        ok = bool(valid) and bool(np.isfinite(row).all())
        self._buffer[:-1] = self._buffer[1:]
        self._buffer[-1] = self._transform(row) if ok else 0.0
        self._run = self._run + 1 if ok else 0
        first = np.array([max(0, self._window - self._run) if ok else self._window])
        g, pos = _maximise(self._kernel(self._buffer[None]), first, self._window - 1 - self._min_window)
        start = np.where(pos >= 0, pos + self._k - self._window + 1, -1)
        self._k += 1
        if g.ndim == 1:
            return float(g[0]), int(start[0])
        return g[0], start[0]
