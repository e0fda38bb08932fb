"""Tuning read-outs: threshold h, P_D, P_M and false-alarm rates for a chosen P_FA or P_D (eq. 23-25).

Under H0 (the calibration interval) and H1 (an interval the engineer selects, usually an event) the
statistic g is fitted by Weibull laws F = 1 − exp(−(g/α)^β). A per-sample false-alarm probability P_FA
gives h = α₀(−ln P_FA)^(1/β₀) (eq. 24, scale and shape in the corrected order); the detection
probability is P_D = exp(−(h/α₁)^β₁) (eq. 25). Choosing P_D instead inverts eq. 25 for h and reads
P_FA off the H0 law.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ... import style
from ...figures.tuning import FittedLine, ProbabilityPoints

HOURS_PER_YEAR = 8766.0  # 365.25 days of continuous monitoring
#: Statistics the tuning view can tune: column -> (label, which window sets it).
STATISTICS: dict[str, tuple[str, str]] = {
    style.statistic_column(stage, detector): (f"{stage_name}, {style.GLRT_NAMES[detector]}", window)
    for stage, stage_name, window in (
        ("det", "Detection", "window_detection"),
        ("loc", "Localization", "window_localization"),
    )
    for detector in style.DASHBOARD_DETECTORS
}
YEAR_ASSUMPTION = "continuous monitoring, 8,766 h a year"
PER_WINDOW_ASSUMPTION = "paper's assumption: one independent trial per window of N samples"
CLUSTERED_ASSUMPTION = "exceedances come in clusters; extremal index from g under H0"


@dataclass(frozen=True)
class Readouts:
    h: float
    p_fa: float
    p_d: float | None
    false_alarms_per_hour: float
    false_alarms_per_hour_clustered: float | None
    empirical_exceedance: float
    n_h0: int
    n_h1: int

    @property
    def p_m(self) -> float | None:
        return None if self.p_d is None else 1.0 - self.p_d

    @property
    def false_alarms_per_year(self) -> float:
        return self.false_alarms_per_hour * HOURS_PER_YEAR

    @property
    def false_alarms_per_year_clustered(self) -> float | None:
        c = self.false_alarms_per_hour_clustered
        return None if c is None else c * HOURS_PER_YEAR


def samples_in(time_s: np.ndarray, g: np.ndarray, interval_s: tuple[float, float] | None) -> np.ndarray:
    """Finite g(k) with k inside [start, end)."""
    if interval_s is None:
        return np.empty(0)
    inside = (time_s >= interval_s[0]) & (time_s < interval_s[1]) & np.isfinite(g)
    return g[inside]


def fitted_line(fit: Any) -> FittedLine | None:
    return None if fit is None else FittedLine(float(fit.scale), float(fit.shape))


def probability_points(core: Any, g: np.ndarray, label: str) -> ProbabilityPoints:
    """``core``: the Engine (or anything with the Core's probability_plot)."""
    x, y = core.probability_plot(g) if g.size else (np.empty(0), np.empty(0))
    return ProbabilityPoints(np.asarray(x, float), np.asarray(y, float), label)


def readouts(
    core: Any,
    fit_h0: Any,
    fit_h1: Any | None,
    g_h0: np.ndarray,
    n_h1: int,
    sample_rate_hz: float,
    window: int,
    *,
    p_fa: float | None = None,
    p_d: float | None = None,
) -> Readouts:
    """Read-outs for a chosen P_FA (or, with an H1 fit, a chosen P_D); exactly one of them is given.

    ``core``: the Engine (or anything with the Core's false_alarm_rates and empirical_exceedance).
    """
    if (p_fa is None) == (p_d is None):
        raise ValueError("give exactly one of p_fa and p_d")
    if p_d is not None:
        h = float(fit_h1.threshold(p_d))
        p_fa = float(fit_h0.sf(h))
    else:
        h = float(fit_h0.threshold(p_fa))
        p_d = float(fit_h1.sf(h)) if fit_h1 is not None else None
    per_window, clustered = core.false_alarm_rates(float(p_fa), sample_rate_hz, window, g_h0, h)
    return Readouts(
        h=h,
        p_fa=float(p_fa),
        p_d=p_d,
        false_alarms_per_hour=per_window,
        false_alarms_per_hour_clustered=clustered,
        empirical_exceedance=core.empirical_exceedance(g_h0, h),
        n_h0=int(g_h0.size),
        n_h1=n_h1,
    )
