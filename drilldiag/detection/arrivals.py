"""PWD by mud pulse, read on its arrivals: does the annulus pressure at the bit say pack-off or plugging?

With p_a1 sent every 5-20 s the GLRTs (eq. 14) read only the channels at the log's rate
(:meth:`drilldiag.logs.log.Log.at_log_rate`): the surface layout, whose one friction group θ_dba rises
alike for a bit plugging and a pack-off. The physics tells them apart at p_a1: a pack-off restricts the
annulus above the bit, so the pressure at the bit rises by the extra annulus pressure loss; a plugging
adds its loss at the nozzles, upstream of p_a1, and leaves it as it was (at the same choke pressure and
flow). This module tests that on the arrivals themselves, each one a fresh sample, never a held value.

**H0 relation** (:func:`fit_arrival_model`, on the calibration's arrivals in steady circulation):

    p_a1 = p_c + G_a + θ_a1 · f_a(q̂_bit)                                          (eq. 2h at steady state)

with G_a the well's hydrostatic difference p_a1 − p_c (eq. 2h), f_a the observer's annulus friction
characteristic, q̂_bit the surface observer's bit flow at the arrival (its state), and θ_a1 the one
parameter fitted (least squares). ``sd_bar`` is the standard deviation of the residuals
r = p_a1 − prediction over the n_cal calibration arrivals.

**Test at an alarm** (:func:`excluded_types`): the mean r̄ of the n arrivals since the detector's onset is
compared with what each type predicts there: 0 for a bit plugging; for a pack-off its size Δp (bar at the
current flow), the surface layout's own pack-off magnitude over the same rows. That is the GLRT of a
Gaussian mean at a known change time (eq. 14 over N = n arrivals, one direction), g = (r̄ − μ)²/(2s²)
against h = c²/2: a type is excluded when r̄ lies beyond its prediction by more than c·s on the side the
other type predicts, with s² = σ²(1/n + 1/n_cal) — the arrivals' own noise and the error of θ_a1 fitted on
n_cal arrivals, exact at the calibration's flow — plus (PREDICTED_SIZE_SD · Δp)² for the pack-off, whose
size is itself an estimate. c is the Student-t quantile at α = P_FA,I with n_cal − 1 degrees of freedom
(σ is estimated from n_cal arrivals, one parameter fitted): under H0 (r̄ − 0)/s then follows that law
exactly (for Gaussian residuals independent from one arrival to the next, 5-20 s apart), and the
plugging is wrongly excluded with probability α per test. The Weibull fit of eq. 23-25 does not apply:
a calibration holds tens of arrivals (17 in the layouts spec's 240 s at 10 s, after the settling), far
too few to fit a tail at 10⁻⁴, while r̄'s law is known in closed form.

A test runs at each re-decision of the type while the surface layout leaves both types open
(:meth:`drilldiag.pipeline.decision.Judge.decide`); the event keeps the alternatives its last sample
still leaves (drilldiag.detection.events).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Relative standard deviation of the pack-off size the surface layout reads from θ_dba: the bundled
#: cases hold every magnitude to 10 % of its truth (docs/evaluation.md), so a prediction is trusted to that.
PREDICTED_SIZE_SD = 0.1
#: Fewest calibration arrivals to estimate σ from (below it the t quantile at 10⁻⁴ exceeds 20).
MIN_ARRIVALS = 5
#: The two types a downhole pressure at the bit tells apart and the surface layout cannot.
TOLD_APART = ("bit_plugging", "pack_off")


@dataclass(frozen=True)
class ArrivalModel:
    """The H0 relation of a pulsed p_a1 to the surface readings (module docstring) and its test's limit."""

    channel: str
    hydrostatic_bar: float  # G_a, p_a1 − p_c at rest
    theta_bar: float  # θ_a1, bar at 1000 L/min
    sd_bar: float  # σ of the calibration arrivals' residuals
    n_arrivals: int  # n_cal
    critical: float  # c: the t quantile at P_FA,I, n_cal − 1 degrees of freedom

    def residual(self, p_a1: float, p_c: float, f_q_bit: float) -> float:
        """r = p_a1 − (p_c + G_a + θ_a1 f_a(q̂_bit)) at one arrival (NaN when no value arrived)."""
        return p_a1 - (p_c + self.hydrostatic_bar + self.theta_bar * f_q_bit)


def fit_arrival_model(
    channel: str,
    p_a1: np.ndarray,
    p_c: np.ndarray,
    f_q_bit: np.ndarray,
    h0: np.ndarray,
    hydrostatic_bar: float,
    p_fa: float,
) -> ArrivalModel | None:
    """θ_a1 and σ from the arrivals (finite p_a1) on the H0 rows ``h0``; ``f_q_bit``: f_a(q̂_bit) per
    row. None with fewer than MIN_ARRIVALS arrivals (the test then does not run)."""
    at = h0 & np.isfinite(p_a1) & np.isfinite(p_c) & np.isfinite(f_q_bit) & (f_q_bit > 0)
    n = int(np.count_nonzero(at))
    if n < MIN_ARRIVALS:
        return None
    y = p_a1[at] - p_c[at] - hydrostatic_bar
    f = f_q_bit[at]
    theta = float(np.dot(f, y) / np.dot(f, f))
    sd = float(np.std(y - theta * f, ddof=1))
    return ArrivalModel(channel, hydrostatic_bar, theta, sd, n, _critical(p_fa, n - 1))


@functools.cache
def _critical(p_fa: float, dof: int) -> float:
    """The one-sided Student-t quantile c at ``p_fa`` (module docstring)."""
    return float(stats.t.isf(p_fa, dof))


def annulus_friction_at_arrivals(
    p_a1: np.ndarray, q_bit: np.ndarray, f: Callable[[float], float]
) -> np.ndarray:
    """f_a(q̂_bit) at the rows where a value of p_a1 arrived, NaN elsewhere (``f``: the characteristic's
    scalar form, as the stream calls it per sample)."""
    out = np.full(len(p_a1), np.nan)
    for k in np.flatnonzero(np.isfinite(p_a1)):
        out[k] = f(float(q_bit[k]))
    return out


def arrival_residuals(
    model: ArrivalModel, p_a1: np.ndarray, p_c: np.ndarray, f_q_bit: np.ndarray
) -> np.ndarray:
    """:meth:`ArrivalModel.residual` at every row (NaN where no value arrived)."""
    return p_a1 - (p_c + model.hydrostatic_bar + model.theta_bar * f_q_bit)


def excluded_types(model: ArrivalModel, total: float, count: int, pack_off_bar: float) -> frozenset[str]:
    """The types of TOLD_APART that the ``count`` arrivals since the onset (their residuals summing to
    ``total``) reject (module docstring); ``pack_off_bar``: the pack-off size Δp the surface layout
    reads over the same rows."""
    if count == 0 or not math.isfinite(pack_off_bar):
        return frozenset()
    mean = total / count
    s0 = model.sd_bar * math.sqrt(1.0 / count + 1.0 / model.n_arrivals)
    s1 = math.hypot(s0, PREDICTED_SIZE_SD * pack_off_bar)
    out = set()
    if mean > model.critical * s0:  # p_a1 rose: not a plugging
        out.add("bit_plugging")
    if mean < pack_off_bar - model.critical * s1:  # p_a1 rose less than the pack-off predicts
        out.add("pack_off")
    return frozenset(out)
