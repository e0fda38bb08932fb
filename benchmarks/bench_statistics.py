"""Speed of the statistics core: exact t-GLRT, its streaming form, the ECME t-fit and whitening.

Run: ``.venv/bin/python -m benchmarks bench_statistics``. The "vectorised-log bound" is the time of the
N(N+1)/2 logarithms per sample that the exact eq. 14 needs, done by np.log1p on a preallocated array
in the same run (the issue's definition). The compiled kernel (numba) runs on the machine's cores
(two threads), the bound on one. numpy's log1p is the C library's, one value at a time, and the kernel
now evaluates its logarithms four at a time (drilldiag/detection/simd_log.py), so it can beat that
bound; the second bound, the same logarithms by simd_log on one core, is the one it cannot beat by
much.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from drilldiag.detection import simd_log
from drilldiag.detection.glrt import GlrtStream, glrt_t, t_statistic
from drilldiag.estimation.tdist import fit_multivariate_t
from drilldiag.estimation.whitening import WhiteningFilter


def _seconds(fn, repeat: int = 1, clock=time.perf_counter) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = clock()
        fn()
        best = min(best, clock() - t0)
    return best


@numba.njit(error_model="numpy")
def _simd_log1p(terms: np.ndarray, reps: int) -> None:
    for _ in range(reps):
        for i in range(terms.size):
            terms[i] = simd_log.log1p(terms[i])


def _log_bound_seconds(window: int, n_samples: int, simd: bool = False, clock=time.perf_counter) -> float:
    terms = np.full(window * (window + 1) // 2, 0.5)
    reps = 300
    _simd_log1p(terms, 1)  # compile outside the timing

    def run() -> None:
        if simd:
            _simd_log1p(terms, reps)
        else:
            for _ in range(reps):
                np.log1p(terms, out=terms)

    return _seconds(run, repeat=3, clock=clock) / reps * n_samples


def main() -> None:
    rng = np.random.default_rng(0)
    p, n = 4, 36_000  # one hour at 10 Hz
    x = rng.standard_t(4, size=(n, p))
    mu0, S = np.zeros(p), np.eye(p) + 0.2
    glrt_t(x[:50], mu0, S, 4.0, 20, 2)  # numba: load (or compile) the cached kernel outside the timing
    # Best of 3 on a 6-minute slice, scaled to the hour, for the kernel and the bound alike: on a shared
    # machine one long run mostly measures the neighbours.
    piece = x[: n // 10]
    for window in (150, 400):
        t = 10 * _seconds(lambda w=window: glrt_t(piece, mu0, S, 4.0, w, 10), repeat=3)
        bound = _log_bound_seconds(window, n)
        simd_bound = _log_bound_seconds(window, n, simd=True)
        print(
            f"t-GLRT exact, p={p}, n={n}, N={window}: {t:.2f} s ({t / n * 1e3:.3f} ms/sample); "
            f"vectorised-log bound (np.log1p, 1 core): {bound:.2f} s; bound / time = {bound / t:.2f} "
            f"(goal >= 0.5); simd_log bound (1 core): {simd_bound:.2f} s, / time = {simd_bound / t:.2f}"
        )
        # CPU seconds (the kernel's two threads summed): what the neighbours of a shared machine leave
        # alone. bound / CPU is the work per core; with two idle cores the wall ratio is up to twice it.
        cpu = 10 * _seconds(lambda w=window: glrt_t(piece, mu0, S, 4.0, w, 10), 3, time.process_time)
        cpu_bound = _log_bound_seconds(window, n, clock=time.process_time)
        cpu_simd = _log_bound_seconds(window, n, simd=True, clock=time.process_time)
        print(
            f"  CPU-s: kernel {cpu:.2f}, np.log1p bound {cpu_bound:.2f} (/ kernel {cpu_bound / cpu:.2f}), "
            f"simd_log bound {cpu_simd:.2f} (/ kernel {cpu_simd / cpu:.2f})"
        )
    stream = GlrtStream(t_statistic(mu0, S, 4.0), 400, 10)
    for row in x[:400]:
        stream.push(row)
    m = 2000
    t = _seconds(lambda: [stream.push(row) for row in x[400 : 400 + m]])
    print(f"t-GLRT streaming push, p={p}, N=400: {t / m * 1e3:.3f} ms/sample")

    xt = rng.standard_t(5, size=(6000, 8)) @ rng.normal(size=(8, 8)) + rng.normal(size=8)
    fit = None

    def run_fit() -> None:
        nonlocal fit
        fit = fit_multivariate_t(xt)

    t = _seconds(run_fit, repeat=3)
    print(f"ECME t-fit 6000 x 8: {t:.3f} s ({fit.n_iter} iterations, nu = {fit.nu:.2f}; target < 1 s)")

    xw = np.cumsum(rng.normal(size=(36_000, 8)), axis=0) * 0.1 + rng.normal(size=(36_000, 8))
    whitening = WhiteningFilter.fit(xw[:6000])
    t = _seconds(lambda: whitening.apply(xw), repeat=3)
    print(f"whitening apply 36000 x 8: {t * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
