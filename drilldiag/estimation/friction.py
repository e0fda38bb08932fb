"""Friction characteristics fitted to incident-free (H0) data: :func:`fit_friction_model`.

The laws themselves (Darcy–Weisbach, orifice, power; scaled so that f(1000 L/min) = 1) are in
:mod:`drilldiag.friction_laws`; the rule for choosing among them per H0 data is in
:func:`fit_friction_model`'s docstring.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.optimize import minimize_scalar

from drilldiag.errors import CalibrationError
from drilldiag.friction_laws import FrictionCharacteristic, FrictionModel, physics_friction_model
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.vocabulary import REFERENCE_FLOW_LPM
from drilldiag.well import WellConfig

#: Fitted exponents outside this band are not believed (laminar is 1, fully rough turbulent 2).
EXPONENT_BOUNDS = (1.0, 2.2)
#: Two pump rates count as distinct when they differ by more than this fraction.
DISTINCT_RATE_FRACTION = 0.1


def friction_pressure_differences(frame_columns: dict[str, np.ndarray], well: WellConfig) -> np.ndarray:
    """(n, 3 + N) measured friction pressure losses of eq. 2f-2i, hydrostatics removed.

    Columns: p_p − p_d + G_d (drillstring), p_d − p_a1 (bit), p_a1 − p_c − G_a (annulus),
    p_a,i − p_a,i+1 − G_a,i (annulus segment i, p_a,N+1 := p_c). A pressure the log lacks (p_d, or p_a1
    without annulus sensors) is taken as 0: only the sums over a reduced layout's groups are meaningful.
    """
    n = well.n_annulus
    p_p, p_c = (frame_columns[c] for c in (columns.PUMP_PRESSURE, columns.CHOKE_PRESSURE))
    p_d = frame_columns.get(columns.BIT_PRESSURE, np.zeros_like(p_p))
    p_a = [frame_columns[c] for c in columns.annulus_pressures(n)] + [p_c]
    p_a1 = p_a[0] if n else np.zeros_like(p_p)
    diffs = [p_p - p_d + well.G_d_bar, p_d - p_a1, p_a1 - p_c - well.G_a_bar]
    diffs += [p_a[i] - p_a[i + 1] - well.G_ai_bar[i] for i in range(n)]
    return np.column_stack(diffs)


def _distinct_rates(q: np.ndarray) -> list[np.ndarray]:
    """Group sample indices into plateaus of distinct pump rate (sorted flow, split at >10 % jumps)."""
    order = np.argsort(q)
    qs = q[order]
    breaks = np.flatnonzero(np.diff(qs) > DISTINCT_RATE_FRACTION * np.maximum(qs[1:], 1.0)) + 1
    groups = np.split(order, breaks)
    # A plateau must hold enough samples to be a steady rate rather than a ramp passing through.
    return [g for g in groups if len(g) >= max(20, 0.05 * len(q))]


def _fit_power_law(q: np.ndarray, dp: np.ndarray) -> tuple[float, float]:
    """Least-squares (exponent, offset) of dp = c + θ (q/q_ref)^e over plateau medians."""
    r = q / REFERENCE_FLOW_LPM

    def residual(e: float) -> float:
        design = np.column_stack([np.ones_like(r), r**e])
        coef, *_ = np.linalg.lstsq(design, dp, rcond=None)
        return float(np.sum((design @ coef - dp) ** 2))

    e = float(minimize_scalar(residual, bounds=EXPONENT_BOUNDS, method="bounded").x)
    design = np.column_stack([np.ones_like(r), r**e])
    coef, *_ = np.linalg.lstsq(design, dp, rcond=None)
    return e, float(coef[0])


def _fit_offset(shape: FrictionCharacteristic, q: np.ndarray, dp: np.ndarray) -> float:
    """Least-squares offset c of dp = c + θ f(q) with the shape kept."""
    design = np.column_stack([np.ones_like(q), shape(q)])
    coef, *_ = np.linalg.lstsq(design, dp, rcond=None)
    return float(coef[0])


def fit_friction_model(log: Log, well: WellConfig, start_s: float, end_s: float) -> FrictionModel:
    """Friction characteristics from incident-free (H0) data between start_s and end_s.

    The H0 rows are grouped into plateaus of distinct pump rate (differing by > 10 %):
    - 1 rate: the physics shapes of :func:`physics_friction_model`, no offset — one rate cannot
      separate shape from offset, and physics gets the rate dependence right.
    - 2 rates: physics shapes plus a fitted constant offset per pressure difference (two points fix
      two unknowns: θ and the offset).
    - 3 or more rates: a power law sgn(q)|q/q_ref|^e with e and the offset fitted per pressure
      difference (the paper's Fig. 5 flow sweep); an exponent at its bound falls back to the shape
      with offset only.
    Each plateau contributes its median flow and median pressure differences (robust to transients).
    A part the log's sensor layout does not measure on its own (θ_d and θ_b without p_d, ...) keeps its
    physics shape with no offset: its pressure difference is not in the log.
    """
    part = log.slice_time(start_s, end_s)
    if len(part) < 10:
        raise CalibrationError(
            f"{log.source}: calibration interval {start_s}-{end_s} s holds {len(part)} rows; need at least 10"
        )
    frame = {c: part.column(c) for c in log.layout.pressure_columns}
    q = part.column(columns.PUMP_FLOW)
    dp = friction_pressure_differences(frame, well)
    physics = physics_friction_model(well)
    good = np.isfinite(q) & np.all(np.isfinite(dp), axis=1) & (q > 0.2 * REFERENCE_FLOW_LPM)
    if not np.any(good):
        raise CalibrationError(
            f"{log.source}: calibration interval {start_s}-{end_s} s has no rows with pump flow "
            f"'{columns.PUMP_FLOW}' above {0.2 * REFERENCE_FLOW_LPM:.0f} L/min"
        )
    groups = _distinct_rates(q[good])
    if len(groups) < 2:
        return replace(physics, description="physics (one pump rate in H0)")
    q_med = np.array([np.median(q[good][g]) for g in groups])
    dp_med = np.array([np.median(dp[good][g], axis=0) for g in groups])
    measured_alone = {j for g in log.layout.friction_groups if len(g) == 1 for j in g} | set(
        range(3, len(physics.all()))
    )
    fitted = []
    for j, shape in enumerate(physics.all()):
        if j not in measured_alone:
            fitted.append(shape)
            continue
        if len(groups) >= 3:
            e, c = _fit_power_law(q_med, dp_med[:, j])
            if EXPONENT_BOUNDS[0] + 1e-3 < e < EXPONENT_BOUNDS[1] - 1e-3:
                fitted.append(FrictionCharacteristic(shape="power", exponent=e, offset_bar=c))
                continue
        fitted.append(replace(shape, offset_bar=_fit_offset(shape, q_med, dp_med[:, j])))
    how = "power law and offset" if len(groups) >= 3 else "physics shape and offset"
    return FrictionModel(
        drillstring=fitted[0],
        bit=fitted[1],
        annulus=fitted[2],
        annulus_segments=tuple(fitted[3:]),
        description=f"{how} fitted to {len(groups)} pump rates in H0 {start_s}-{end_s} s",
    )
