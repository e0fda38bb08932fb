"""Friction characteristics f_d, f_b, f_a, f_a,i of eq. 2d and 2f-2i, in drilldiag's scaled units.

Every characteristic is normalised so that f(q_ref) = 1 at q_ref = 1000 L/min; the friction parameter
θ multiplying it (eq. 2d) then reads as the friction pressure loss in bar at 1000 L/min.

Shapes
- ``darcy``: Darcy–Weisbach, Δp ∝ f_D(Re)·q|q|, with the Swamee–Jain explicit form of Colebrook's
  friction factor for turbulent flow (Re ≥ 4000), 64/Re for laminar flow (Re ≤ 2300) and a linear blend
  between. The Reynolds number comes from the conduit's hydraulic diameter, flow area, roughness and the
  fluid's density and viscosity, so the shape bends from q^2 (rough, high Re) toward q^1.75 (smooth, low
  Re) exactly as the pipe does. Because the shape already follows the Reynolds dependence, a calibration
  at ONE pump rate gives a θ̂ that does not move when only the pump rate moves.
- ``orifice``: q|q| — the bit nozzles (Bernoulli).
- ``power``: sgn(q)|q/q_ref|^e, the empirical shape fitted from a flow sweep (paper Fig. 5).

``offset_bar`` is a constant added to the pressure difference the characteristic explains (transmitter
zero offsets, unmodelled static heads); the observer subtracts it before solving for θ, so it never shows
up as a friction change when the pump rate moves.

:func:`fit_friction_model` chooses per H0 data (the rule is in its docstring).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np
from scipy.optimize import minimize_scalar

from drilldiag.errors import CalibrationError
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.vocabulary import REFERENCE_FLOW_LPM
from drilldiag.well import M3S_PER_LPM, Conduit, WellConfig

LAMINAR_REYNOLDS = 2300.0
TURBULENT_REYNOLDS = 4000.0
#: Fitted exponents outside this band are not believed (laminar is 1, fully rough turbulent 2).
EXPONENT_BOUNDS = (1.0, 2.2)
#: Two pump rates count as distinct when they differ by more than this fraction.
DISTINCT_RATE_FRACTION = 0.1

Shape = Literal["darcy", "orifice", "power"]


def _darcy_factor(reynolds: float, relative_roughness: float) -> float:
    """Darcy friction factor f_D(Re): laminar 64/Re, Swamee–Jain turbulent, linear blend between."""
    if reynolds <= LAMINAR_REYNOLDS:
        return 64.0 / max(reynolds, 1e-12)
    turbulent = (
        0.25 / math.log10(relative_roughness / 3.7 + 5.74 / max(reynolds, TURBULENT_REYNOLDS) ** 0.9) ** 2
    )
    if reynolds >= TURBULENT_REYNOLDS:
        return turbulent
    w = (reynolds - LAMINAR_REYNOLDS) / (TURBULENT_REYNOLDS - LAMINAR_REYNOLDS)
    return (1.0 - w) * 64.0 / LAMINAR_REYNOLDS + w * turbulent


def _scalar_shape(c: FrictionCharacteristic) -> Callable[[float], float]:
    """f(q) as a closure over the characteristic's constants (a hot path: no attribute lookups)."""
    inv_ref = 1.0 / REFERENCE_FLOW_LPM
    if c.shape == "orifice":
        return lambda q: q * inv_ref * abs(q * inv_ref)
    if c.shape == "power":
        e = c.exponent
        return lambda q: math.copysign(abs(q * inv_ref) ** e, q)
    re_per_lpm, eps = c.reynolds_per_lpm, c.relative_roughness
    inv_factor_ref = 1.0 / _darcy_factor(re_per_lpm * REFERENCE_FLOW_LPM, eps)
    rough, log10 = eps / 3.7, math.log10

    def darcy(q: float) -> float:
        r = q * inv_ref
        re = re_per_lpm * abs(q)
        if re >= TURBULENT_REYNOLDS:
            factor = 0.25 / log10(rough + 5.74 * re**-0.9) ** 2
        else:
            factor = _darcy_factor(re, eps)
        return factor * inv_factor_ref * r * abs(r)

    return darcy


@dataclass(frozen=True)
class FrictionCharacteristic:
    """One f(q) of eq. 2d/2f-2i, scaled so that f(1000 L/min) = 1 (θ in bar at 1000 L/min).

    reynolds_per_lpm: Re per L/min of flow (ρ D_h / (μ A), converted), ``darcy`` only.
    relative_roughness: ε / D_h, ``darcy`` only.
    exponent: e of ``power``.
    offset_bar: constant part of the pressure difference (see module docstring).
    """

    shape: Shape
    reynolds_per_lpm: float = 0.0
    relative_roughness: float = 0.0
    exponent: float = 2.0
    offset_bar: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "_scalar", _scalar_shape(self))

    def value(self, q_lpm: float) -> float:
        """f(q) for one flow in L/min (plain float arithmetic: the observer calls it every sample)."""
        return self._scalar(q_lpm)

    def scalar(self) -> Callable[[float], float]:
        """The float function behind :meth:`value`, for loops that call it many times per sample."""
        return self._scalar

    def __call__(self, q_lpm: np.ndarray | float) -> np.ndarray:
        """f(q) element-wise for an array of flows in L/min."""
        return np.vectorize(self.value, otypes=[float])(q_lpm)

    @property
    def local_exponent_at_reference(self) -> float:
        """d ln f / d ln q at 1000 L/min: 2 for an orifice, about 1.75-2 for turbulent pipe flow."""
        h = 1e-4
        return (
            math.log(self.value(REFERENCE_FLOW_LPM * (1 + h))) - math.log(self.value(REFERENCE_FLOW_LPM))
        ) / (math.log1p(h))


def darcy_characteristic(
    conduit: Conduit, density_kg_m3: float, viscosity_pa_s: float
) -> FrictionCharacteristic:
    """Physics shape of a pipe or annulus from its hydraulic diameter, area and roughness."""
    reynolds_per_lpm = (
        density_kg_m3 * conduit.hydraulic_diameter_m * M3S_PER_LPM / (viscosity_pa_s * conduit.area_m2)
    )
    return FrictionCharacteristic(
        shape="darcy",
        reynolds_per_lpm=reynolds_per_lpm,
        relative_roughness=conduit.roughness_m / conduit.hydraulic_diameter_m,
    )


@dataclass(frozen=True)
class FrictionModel:
    """The characteristics the observer uses: f_d (drillstring), f_b (bit), f_a (annulus), f_a,i."""

    drillstring: FrictionCharacteristic
    bit: FrictionCharacteristic
    annulus: FrictionCharacteristic
    annulus_segments: tuple[FrictionCharacteristic, ...]
    description: str = "physics"

    @property
    def n_annulus(self) -> int:
        return len(self.annulus_segments)

    def all(self) -> tuple[FrictionCharacteristic, ...]:
        """(f_d, f_b, f_a, f_a,1..f_a,N) in the order of θ_d, θ_b, θ_a, θ_a,1..θ_a,N (eq. 2j)."""
        return (self.drillstring, self.bit, self.annulus, *self.annulus_segments)


def physics_friction_model(well: WellConfig) -> FrictionModel:
    """Default shapes from the well file: Darcy–Weisbach for pipe and annulus, orifice for the bit."""
    rho, mu = well.fluid_density_kg_m3, well.fluid_viscosity_pa_s
    annulus = darcy_characteristic(well.annulus, rho, mu)
    return FrictionModel(
        drillstring=darcy_characteristic(well.drillstring, rho, mu),
        bit=FrictionCharacteristic(shape="orifice"),
        annulus=annulus,
        annulus_segments=(annulus,) * well.n_annulus,
        description="physics (Darcy-Weisbach pipe and annulus, orifice bit)",
    )


def friction_pressure_differences(frame_columns: dict[str, np.ndarray], well: WellConfig) -> np.ndarray:
    """(n, 3 + N) measured friction pressure losses of eq. 2f-2i, hydrostatics removed.

    Columns: p_p − p_d + G_d (drillstring), p_d − p_a1 (bit), p_a1 − p_c − G_a (annulus),
    p_a,i − p_a,i+1 − G_a,i (annulus segment i, p_a,N+1 := p_c).
    """
    n = well.n_annulus
    p_p, p_c, p_d = (
        frame_columns[c] for c in (columns.PUMP_PRESSURE, columns.CHOKE_PRESSURE, columns.BIT_PRESSURE)
    )
    p_a = [frame_columns[c] for c in columns.annulus_pressures(n)] + [p_c]
    diffs = [p_p - p_d + well.G_d_bar, p_d - p_a[0], p_a[0] - p_c - well.G_a_bar]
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
    """
    part = log.slice_time(start_s, end_s)
    if len(part) < 10:
        raise CalibrationError(
            f"{log.source}: calibration interval {start_s}-{end_s} s holds {len(part)} rows; need at least 10"
        )
    frame = {c: part.column(c) for c in columns.pressures(well.n_annulus)}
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
    fitted = []
    for j, shape in enumerate(physics.all()):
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
