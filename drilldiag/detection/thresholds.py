"""Detection thresholds for the GLRT statistic g (eq. 23-25, corrected) and false alarms per hour.

Two calibrations are offered:

1. The paper's: fit a two-parameter Weibull law F(x) = 1 − exp(−(x/α)^β) (eq. 23) to g under H0 and
   take h = α(−ln P_FA)^(1/β) (eq. 24 as corrected: the print swaps scale and shape). P_D follows from a
   Weibull fit under H1 as exp(−(h/α₁)^β₁) (eq. 25 as meant). Caveat: a whole-sample fit is fixed by the
   bulk of g, and extrapolated to P_FA = 1e-6 it underestimates the tail: show it on a probability plot
   and report the empirical exceedance beside it.

2. A rate-targeted one, :func:`fit_rate_threshold`: peaks over threshold. Exceedances of g above a high
   base threshold u (default the empirical 0.99 quantile) are grouped into clusters (alarm episodes);
   the cluster maxima minus u follow a generalised Pareto law (GPD, shape ξ, scale σ) and clusters above
   u arrive at a rate λ_u per hour, so the rate of alarm episodes above h > u is
   λ_u·(1 + ξ(h−u)/σ)^(−1/ξ). Solving for the target rate gives h directly in alarms per hour — the
   unit an operator cares about — and on the statistic actually produced by the pipeline, with its
   residual autocorrelation and model mismatch. Monte Carlo was not chosen: it calibrates an idealised
   statistic (whitened, i.i.d. t), and real H0 data violate exactly those assumptions. The cost is
   data: POT needs enough clusters (``min_clusters``, default 30); with fewer, or with a target above
   the cluster rate at u, a CalibrationError says what to change.

Alarm counting. An alarm episode is a run of exceedances g > h; an episode ends after ``min_gap``
consecutive samples without exceedance (NaN samples count as non-exceedance). The same rule is used for
the extremal index (runs estimator), the measured rate and the POT clusters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats

from drilldiag.errors import CalibrationError

# ---------------------------------------------------------------------------------------------- Weibull


@dataclass(frozen=True)
class WeibullFit:
    """Weibull law F(x) = 1 − exp(−(x/α)^β) fitted to the positive values of g (eq. 23).

    ``n_total`` counts every sample given, ``n_used`` the positive finite ones, ``n_dropped`` the finite
    values ≤ 0 left out (NaN are neither used nor dropped).
    """

    scale: float
    shape: float
    n_used: int
    n_dropped: int
    n_total: int

    def threshold(self, p_fa: float) -> float:
        """h = α(−ln P_FA)^(1/β) (eq. 24, corrected), the level exceeded with probability P_FA."""
        if not 0 < p_fa < 1:
            raise CalibrationError(f"P_FA must be in (0, 1), got {p_fa}")
        return float(self.scale * (-np.log(p_fa)) ** (1.0 / self.shape))

    def sf(self, h: float | np.ndarray) -> float | np.ndarray:
        """P(g > h) = exp(−(h/α)^β); with a fit under H1 this is P_D of eq. 25."""
        return np.exp(-((np.maximum(h, 0.0) / self.scale) ** self.shape))

    def cdf(self, h: float | np.ndarray) -> float | np.ndarray:
        """F(h) = 1 − exp(−(h/α)^β) (eq. 23)."""
        return -np.expm1(-((np.maximum(h, 0.0) / self.scale) ** self.shape))


def fit_weibull(g: np.ndarray) -> WeibullFit:
    """Two-parameter (location 0) maximum-likelihood Weibull fit on g > 0; NaN ignored.

    The shape β solves Σxᵢ^β ln xᵢ / Σxᵢ^β − 1/β − mean(ln xᵢ) = 0 (increasing in β, one root), then
    α = (mean xᵢ^β)^(1/β). ``scipy.stats.weibull_min.fit(floc=0)`` is not used because it silently
    accepts zeros and negative values, which g of the t-GLRT has.
    """
    g = np.asarray(g, dtype=float).ravel()
    finite = g[np.isfinite(g)]
    x = finite[finite > 0]
    if len(x) < 3 or np.ptp(x) == 0:
        raise CalibrationError(
            f"Weibull fit: {len(x)} positive values of g (of {len(g)}); need at least 3 distinct ones"
        )
    top = x.max()
    log_x = np.log(x / top)  # scaled so that x^β never overflows

    def score(log_beta: float) -> float:
        beta = np.exp(log_beta)
        w = np.exp(beta * log_x)
        return float(w @ log_x / w.sum() - 1.0 / beta - log_x.mean())

    lo, hi = np.log(1e-3), np.log(1e3)
    if score(lo) > 0 or score(hi) < 0:
        raise CalibrationError("Weibull fit: the shape is outside [1e-3, 1e3]; g does not look Weibull")
    beta = float(np.exp(optimize.brentq(score, lo, hi, xtol=1e-14)))
    alpha = float(top * np.mean(np.exp(beta * log_x)) ** (1.0 / beta))
    return WeibullFit(alpha, beta, n_used=len(x), n_dropped=int(np.sum(finite <= 0)), n_total=len(g))


def detection_probability(h: float, fit_h1: WeibullFit) -> float:
    """P_D = exp(−(h/α₁)^β₁) (eq. 25 as meant), with (α₁, β₁) a Weibull fit of g under H1."""
    return float(fit_h1.sf(h))


@dataclass(frozen=True)
class ProbabilityPlot:
    """Weibull probability plot: points (ln g₍ᵢ₎, ln(−ln(1−Fᵢ))), Fᵢ = (i−0.5)/n, and the fitted line.

    On Weibull data the points lie on y = β·x − β·ln α (``slope``, ``intercept`` from the ML fit).
    """

    x: np.ndarray
    y: np.ndarray
    slope: float
    intercept: float


def probability_plot(g: np.ndarray) -> ProbabilityPlot:
    """Data for a Weibull probability plot of the positive values of g."""
    fit = fit_weibull(g)
    g = np.asarray(g, dtype=float).ravel()
    x = np.sort(g[np.isfinite(g) & (g > 0)])
    f = (np.arange(1, len(x) + 1) - 0.5) / len(x)
    return ProbabilityPlot(
        x=np.log(x),
        y=np.log(-np.log1p(-f)),
        slope=fit.shape,
        intercept=-fit.shape * np.log(fit.scale),
    )


# ---------------------------------------------------------------------------------------------- alarms


def empirical_exceedance(g: np.ndarray, h: float) -> float:
    """Fraction of the finite samples of g above h."""
    g = np.asarray(g, dtype=float).ravel()
    finite = g[np.isfinite(g)]
    if len(finite) == 0:
        raise CalibrationError("empirical exceedance: g has no finite samples")
    return float(np.mean(finite > h))


def alarm_episodes(exceed: np.ndarray, min_gap: int) -> np.ndarray:
    """[start, stop) sample ranges (m, 2) of alarm episodes in a boolean exceedance series.

    Exceedances separated by fewer than ``min_gap`` non-exceeding samples belong to one episode
    (``min_gap`` = 1 keeps every run of consecutive exceedances separate).
    """
    if int(min_gap) != min_gap or min_gap < 1:
        raise CalibrationError(f"alarm episodes: min_gap must be a positive integer, got {min_gap}")
    idx = np.flatnonzero(np.asarray(exceed, dtype=bool))
    if len(idx) == 0:
        return np.empty((0, 2), dtype=int)
    breaks = np.flatnonzero(np.diff(idx) - 1 >= min_gap)
    starts = np.concatenate(([idx[0]], idx[breaks + 1]))
    stops = np.concatenate((idx[breaks] + 1, [idx[-1] + 1]))
    return np.column_stack((starts, stops))


def extremal_index(g: np.ndarray, h: float, run_length: int) -> float:
    """Runs estimator θ = clusters / exceedances of h (clusters end after ``run_length`` quiet samples).

    θ = 1 for isolated exceedances; 1/θ is the mean number of exceedances per cluster. NaN when g
    never exceeds h.
    """
    exceed = np.nan_to_num(np.asarray(g, dtype=float).ravel(), nan=-np.inf) > h
    n_exceed = int(exceed.sum())
    if n_exceed == 0:
        return float("nan")
    return len(alarm_episodes(exceed, run_length)) / n_exceed


@dataclass(frozen=True)
class FalseAlarmRate:
    """Expected false alarms per hour for a per-sample false-alarm probability P_FA.

    ``per_window``: the paper's P_FA·f_s·3600/N, which assumes one independent trial per window of N
    samples. ``clustered``: θ·P_FA·f_s·3600, which assumes exceedances come in clusters of mean size
    1/θ (θ the extremal index) with clusters rare and independent; None when θ was not given.
    """

    per_window: float
    clustered: float | None


def false_alarms_per_hour(
    p_fa: float, sample_rate_hz: float, window: int, extremal_index: float | None = None
) -> FalseAlarmRate:
    """Convert P_FA into false alarms per hour, both the paper's way and cluster-corrected."""
    per_sample_hour = p_fa * sample_rate_hz * 3600.0
    return FalseAlarmRate(
        per_window=per_sample_hour / window,
        clustered=None if extremal_index is None else extremal_index * per_sample_hour,
    )


def measured_false_alarms_per_hour(g: np.ndarray, h: float, sample_rate_hz: float, min_gap_s: float) -> float:
    """Alarm episodes above h per hour of finite g, on incident-free data."""
    g = np.asarray(g, dtype=float).ravel()
    hours = np.isfinite(g).sum() / sample_rate_hz / 3600.0
    if hours == 0:
        raise CalibrationError("measured false alarms: g has no finite samples")
    episodes = alarm_episodes(np.nan_to_num(g, nan=-np.inf) > h, _gap_samples(min_gap_s, sample_rate_hz))
    return len(episodes) / hours


def _gap_samples(min_gap_s: float, sample_rate_hz: float) -> int:
    return max(1, round(min_gap_s * sample_rate_hz))


# ---------------------------------------------------------------------------------------------- POT


@dataclass(frozen=True)
class RateThreshold:
    """Peaks-over-threshold calibration of h for a target rate of alarm episodes per hour.

    ``base`` is u, ``cluster_rate`` λ_u the rate (per hour) of clusters above u, (``gpd_shape`` ξ,
    ``gpd_scale`` σ) the generalised Pareto law of cluster maxima − u, ``n_clusters`` the number of
    clusters it was fitted on, ``hours`` the finite H0 data used.
    """

    h: float
    target_per_hour: float
    base: float
    cluster_rate: float
    gpd_shape: float
    gpd_scale: float
    n_clusters: int
    hours: float
    min_gap_s: float

    def rate(self, h: float) -> float:
        """Predicted alarm episodes per hour above h ≥ u."""
        excess = max(h - self.base, 0.0)
        return float(self.cluster_rate * stats.genpareto.sf(excess, self.gpd_shape, scale=self.gpd_scale))


def fit_rate_threshold(
    g: np.ndarray,
    sample_rate_hz: float,
    target_per_hour: float,
    *,
    base_quantile: float = 0.99,
    min_gap_s: float = 5.0,
    min_clusters: int = 30,
) -> RateThreshold:
    """The h whose predicted rate of alarm episodes on H0 data ``g`` is ``target_per_hour``.

    Count alarms with the same ``min_gap_s`` when checking the result
    (:func:`measured_false_alarms_per_hour`).
    """
    g = np.asarray(g, dtype=float).ravel()
    finite = np.isfinite(g)
    hours = finite.sum() / sample_rate_hz / 3600.0
    if hours == 0:
        raise CalibrationError("rate threshold: g has no finite samples")
    if target_per_hour <= 0:
        raise CalibrationError(f"rate threshold: target must be positive, got {target_per_hour} per hour")
    base = float(np.quantile(g[finite], base_quantile))
    clean = np.where(finite, g, -np.inf)
    episodes = alarm_episodes(clean > base, _gap_samples(min_gap_s, sample_rate_hz))
    if len(episodes) < min_clusters:
        raise CalibrationError(
            f"rate threshold: only {len(episodes)} exceedance clusters above the {base_quantile} quantile "
            f"in {hours:.2f} h of H0 data; need {min_clusters}: use a longer H0 interval or a lower "
            "base_quantile"
        )
    # Each reduceat segment runs from one cluster start to the next; the samples between clusters are
    # ≤ base, so the segment maxima are the cluster maxima.
    peaks = np.maximum.reduceat(clean, episodes[:, 0])
    shape, _, scale = stats.genpareto.fit(peaks - base, floc=0)
    cluster_rate = len(episodes) / hours
    if target_per_hour >= cluster_rate:
        raise CalibrationError(
            f"rate threshold: the target {target_per_hour} per hour is not below the cluster rate "
            f"{cluster_rate:.3g} per hour at the {base_quantile} quantile; lower base_quantile"
        )
    excess = stats.genpareto.isf(target_per_hour / cluster_rate, shape, scale=scale)
    return RateThreshold(
        h=float(base + excess),
        target_per_hour=float(target_per_hour),
        base=base,
        cluster_rate=float(cluster_rate),
        gpd_shape=float(shape),
        gpd_scale=float(scale),
        n_clusters=len(episodes),
        hours=float(hours),
        min_gap_s=float(min_gap_s),
    )
