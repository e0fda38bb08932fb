"""Stage 5 of the diagnosis: the GLRT traces over the residual channels.

Detection reads Θ_D over the window N_D, localization Θ_I over N_I (eq. 14-15 and 20):

* ``det_t`` / ``loc_t``: the multivariate-t GLRT on the whitened residuals (the paper's detector);
* ``det_gauss`` / ``loc_gauss``: the multivariate Gaussian GLRT on the non-whitened residuals (the
  paper's comparison), with :class:`GaussianFit`;
* ``det_uni``: one Gaussian GLRT per Θ_D channel.

:func:`traces` computes them over a log (localization only where asked: it is subject to prior
detection), :class:`StatisticsStream` one sample at a time, with the same numbers
(:mod:`drilldiag.detection.glrt`: one kernel for both).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from drilldiag.detection import glrt
from drilldiag.estimation.tdist import MultivariateT
from drilldiag.masks import true_runs
from drilldiag.pipeline.progress import ROWS_PER_REPORT

#: The statistics that read the whitened residuals; the others read the non-whitened ones.
WHITENED = ("det_t", "loc_t")


@dataclass(frozen=True)
class GaussianFit:
    """Mean and covariance of the non-whitened residuals under H0 (the Gaussian baselines)."""

    mean: np.ndarray
    cov: np.ndarray


def detection_glrts(t: MultivariateT, gauss: GaussianFit) -> dict[str, glrt.Statistic]:
    """det_t, det_gauss and det_uni from the H0 fits of the Θ_D residuals."""
    return {
        "det_t": glrt.t_statistic(t.mu, t.S, t.nu),
        "det_gauss": glrt.gaussian_statistic(gauss.mean, gauss.cov),
        "det_uni": glrt.univariate_statistic(gauss.mean, np.diag(gauss.cov)),
    }


def localization_glrts(t: MultivariateT, gauss: GaussianFit) -> dict[str, glrt.Statistic]:
    """loc_t and loc_gauss from the H0 fits of the Θ_I residuals."""
    return {
        "loc_t": glrt.t_statistic(t.mu, t.S, t.nu),
        "loc_gauss": glrt.gaussian_statistic(gauss.mean, gauss.cov),
    }


def traces(
    statistics: Mapping[str, glrt.Statistic],
    whitened: np.ndarray,
    residual: np.ndarray,
    valid: np.ndarray,
    window: int,
    min_window: int,
    mask: np.ndarray | None = None,
    progress: Callable[[float], None] | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Each statistic's trace g and its best window start over the rows (NaN and −1 where none).

    ``whitened``, ``residual``: the channels the statistics read (Θ_D or Θ_I columns). With ``mask``
    they are computed only there, exactly (each stretch with ``window`` − 1 samples of history), and are
    NaN elsewhere: the N_I = 400 t-GLRT is the costliest stage and is needed only while alarmed.
    ``progress(fraction done)``: told every ROWS_PER_REPORT rows, the t-GLRTs (N(N+1)/2 logarithms a
    sample against the Gaussian ones' N) counting for the whole fraction.
    """
    g, start = {}, {}
    for name, statistic in statistics.items():
        told = progress if name in WHITENED else None
        x = whitened if name in WHITENED else residual

        def kernel(a: int, b: int, ok: np.ndarray, skip: int = 0, statistic=statistic, x=x):
            return glrt.glrt(statistic, x[a:b], window, min_window, ok, skip)

        g[name], starts = _where(kernel, valid, window, mask, told)
        # int32 holds any row of a log (2³¹ rows is 7 years at 10 Hz) in half the memory of int64.
        start[name] = starts.astype(np.int32)
    return g, start


def _where(
    kernel: Callable[[int, int, np.ndarray, int], tuple[np.ndarray, np.ndarray]],
    valid: np.ndarray,
    window: int,
    mask: np.ndarray | None,
    progress: Callable[[float], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Run ``kernel(a, b, valid[a:b], skip)`` over the stretches of ``mask`` (all samples when None):
    g of rows a + skip .. b − 1, the ``skip`` rows before being the stretch's history; with
    ``progress``, in pieces of at most ROWS_PER_REPORT rows, each told when done (the same numbers: g at
    k reads only the window ending at k)."""
    n = len(valid)
    if mask is None and progress is None:
        return kernel(0, n, valid)
    stretches = true_runs(np.ones(n, dtype=bool) if mask is None else mask)
    if progress is not None:
        stretches = [
            (c, min(c + ROWS_PER_REPORT, b)) for a, b in stretches for c in range(a, b, ROWS_PER_REPORT)
        ]
    total, done = sum(b - a for a, b in stretches), 0
    # (n,), or (n, p) for the univariate statistic: the shape of the kernel's output on no rows.
    shape = (n, *kernel(0, 0, valid[:0], 0)[0].shape[1:])
    g, start = np.full(shape, np.nan), np.full(shape, -1, dtype=int)
    for a, b in stretches:
        lo = max(0, a - window + 1)
        gs, ss = kernel(lo, b, valid[lo:b], a - lo)
        g[a:b] = gs
        start[a:b] = np.where(ss >= 0, ss + lo, -1)
        done += b - a
        if progress is not None:
            progress(done / total)
    return g, start


def window_lengths(starts: Mapping[str, np.ndarray | int], k: int | np.ndarray) -> dict[str, np.ndarray]:
    """Samples in each statistic's best window at sample k (0 where it has none); ``k`` may be an array
    of samples (m,), ``starts`` then each statistic's starts at them ((m,) or (m, p))."""
    out = {}
    for name, st in starts.items():
        st = np.asarray(st)
        at = k if np.ndim(k) == 0 else np.reshape(k, np.shape(k) + (1,) * (st.ndim - np.ndim(k)))
        out[name] = np.where(st >= 0, at - st + 1, 0)
    return out


class StatisticsStream:
    """Every statistic one sample at a time: ``push(residual, whitened, valid) -> (g, start)`` per name;
    the first ``n_detection`` channels are Θ_D, the rest Θ_I."""

    def __init__(
        self,
        detection: Mapping[str, glrt.Statistic],
        localization: Mapping[str, glrt.Statistic],
        window_detection: int,
        window_localization: int,
        min_window: int,
        n_detection: int,
    ) -> None:
        self._n_d = n_detection
        self._streams = {
            **{name: glrt.GlrtStream(s, window_detection, min_window) for name, s in detection.items()},
            **{name: glrt.GlrtStream(s, window_localization, min_window) for name, s in localization.items()},
        }

    def push(self, residual: np.ndarray, whitened: np.ndarray, valid: bool) -> tuple[dict, dict]:
        n_d = self._n_d
        g, start = {}, {}
        for name, stream in self._streams.items():
            x = whitened if name in WHITENED else residual
            g[name], start[name] = stream.push(x[:n_d] if name.startswith("det") else x[n_d:], valid)
        return g, start
