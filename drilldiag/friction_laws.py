"""Friction characteristics f_d, f_b, f_a, f_a,i of eq. 2d and 2f-2i, in drilldiag's scaled units.

Every characteristic is normalised so that f(q_ref) = 1 at q_ref = REFERENCE_FLOW_LPM (1000 L/min); the
friction parameter θ multiplying it (eq. 2d) then reads as the friction pressure loss in bar at
1000 L/min. The laws sit beside the well description they are computed from: the model of eq. 2
(drilldiag.hydraulics), the observer and the calibration's fit (drilldiag.estimation.friction) all use
them.

Shapes
- ``darcy``: Darcy–Weisbach, Δp ∝ f_D(Re)·q|q|, with the Swamee–Jain explicit form of Colebrook's
  friction factor for turbulent flow (Re ≥ 4000), 64/Re for laminar flow (Re ≤ 2300) and a linear blend
  between. The Reynolds number comes from the conduit's hydraulic diameter, flow area, roughness and the
  fluid's density and viscosity, so the shape bends from q^2 (rough, high Re) toward q^1.75 (smooth, low
  Re) exactly as the pipe does. Because the shape already follows the Reynolds dependence, a calibration
  at ONE pump rate gives a θ̂ that does not move when only the pump rate moves.
- ``orifice``: q|q| — the bit nozzles (Bernoulli).
- ``power``: sgn(q)|q/q_ref|^e, the empirical shape fitted from a flow sweep (paper Fig. 5).

Each shape is computed by one compiled function, :func:`shape_value`, which
:meth:`FrictionCharacteristic.value` and the compiled observer (drilldiag.estimation.observer_step)
both call.

``offset_bar`` is a constant added to the pressure difference the characteristic explains (transmitter
zero offsets, unmodelled static heads); the observer subtracts it before solving for θ, so it never shows
up as a friction change when the pump rate moves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from drilldiag.compiled import compiled
from drilldiag.vocabulary import REFERENCE_FLOW_LPM
from drilldiag.well import M3S_PER_LPM, Conduit, WellConfig

LAMINAR_REYNOLDS = 2300.0
TURBULENT_REYNOLDS = 4000.0

Shape = Literal["darcy", "orifice", "power"]


#: Shape codes of the compiled f(q) (:func:`shape_value`).
ORIFICE, POWER, DARCY = 0, 1, 2
SHAPE_CODES = {"orifice": ORIFICE, "power": POWER, "darcy": DARCY}
#: The exponent 2 is passed to the compiled shapes at run time: LLVM rewrites a constant x ** 2.0 as
#: x * x, which differs from the C library's pow (Python's **) in the last bit for about one value in
#: 1,000.
TWO = 2.0


@compiled
def _darcy_factor(reynolds, relative_roughness, two):  # pragma: no cover - compiled
    if reynolds <= LAMINAR_REYNOLDS:
        return 64.0 / max(reynolds, 1e-12)
    turbulent = (
        0.25 / math.log10(relative_roughness / 3.7 + 5.74 / max(reynolds, TURBULENT_REYNOLDS) ** 0.9) ** two
    )
    if reynolds >= TURBULENT_REYNOLDS:
        return turbulent
    w = (reynolds - LAMINAR_REYNOLDS) / (TURBULENT_REYNOLDS - LAMINAR_REYNOLDS)
    return (1.0 - w) * 64.0 / LAMINAR_REYNOLDS + w * turbulent


def darcy_factor(reynolds: float, relative_roughness: float) -> float:
    """Darcy friction factor f_D(Re): laminar 64/Re, Swamee–Jain turbulent, linear blend between."""
    return _darcy_factor(float(reynolds), float(relative_roughness), TWO)


@compiled
def shape_value(kind, c, q, two):  # pragma: no cover - compiled
    """f(q) of a characteristic of shape code ``kind``, ``c`` its :attr:`FrictionCharacteristic.constants`,
    ``two`` = TWO: the one f(q) of the library, for Python (:meth:`FrictionCharacteristic.value`) and for
    the compiled observer (drilldiag.estimation.observer_step) alike."""
    inv_ref = 1.0 / REFERENCE_FLOW_LPM
    if kind == ORIFICE:
        return q * inv_ref * abs(q * inv_ref)
    if kind == POWER:
        return math.copysign(abs(q * inv_ref) ** c[0], q)
    r = q * inv_ref
    re = c[1] * abs(q)
    if re >= TURBULENT_REYNOLDS:
        factor = 0.25 / math.log10(c[3] + 5.74 * re**-0.9) ** two
    else:
        factor = _darcy_factor(re, c[2], two)
    return factor * c[4] * r * abs(r)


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
        object.__setattr__(self, "_code", SHAPE_CODES[self.shape])
        object.__setattr__(self, "_constants", self._shape_constants())

    def __getstate__(self) -> dict:
        # The compiled shape's inputs are rebuilt from the fields, so a pickled characteristic (the
        # dashboard's disk cache keeps each run's Calibration) carries only them.
        return {k: v for k, v in self.__dict__.items() if k not in ("_code", "_constants")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__post_init__()

    def _shape_constants(self) -> np.ndarray:
        darcy = self.shape == "darcy"
        inv_factor_ref = (
            1.0 / darcy_factor(self.reynolds_per_lpm * REFERENCE_FLOW_LPM, self.relative_roughness)
            if darcy
            else 1.0
        )
        eps = self.relative_roughness
        out = np.array([self.exponent, self.reynolds_per_lpm, eps, eps / 3.7, inv_factor_ref], dtype=float)
        out.setflags(write=False)
        return out

    @property
    def code(self) -> int:
        """The shape's code for :func:`shape_value` (ORIFICE, POWER or DARCY)."""
        return self._code

    @property
    def constants(self) -> np.ndarray:
        """(5,) what :func:`shape_value` reads: exponent, Re per L/min, ε/D_h, ε/(3.7 D_h), 1/f_D(Re_ref)
        (the last 1 for the shapes other than ``darcy``). Read-only."""
        return self._constants

    def value(self, q_lpm: float) -> float:
        """f(q) for one flow in L/min."""
        return shape_value(self._code, self._constants, float(q_lpm), TWO)

    def scalar(self) -> Callable[[float], float]:
        """The float function behind :meth:`value` (that method itself), for loops that call it many
        times per sample."""
        return self.value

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
