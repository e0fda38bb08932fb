"""Eq. 2 in drilldiag's scaled units (bar, L/min, s): the constants the observer reads.

Conversion from the SI well file (``WellConfig``) to scaled units (the tests' integrator of the
observer's own model, tests/model2.py, uses the same):

- Compliance C = V/β of eq. 2a-2b: a pressure rate of 1 bar/s stores C·1 bar/s of flow.
  C [(L/min)/(bar/s)] = V [m³] · 1000 L/m³ · 60 s/min / β [bar].
  Flow loop: C_d = 16.9·6e4/19000 ≈ 53 (L/min)/(bar/s), C_a = 26.4·6e4/18500 ≈ 86 (L/min)/(bar/s).
- Inertia M of eq. 2c: M dq/dt = Δp. With Δp in bar (1e5 Pa) and q in L/min (1/60000 m³/s),
  M [bar·s/(L/min)] = M [kg/m⁴] / (1e5 · 6e4). Flow loop: M ≈ 1.9e8 kg/m⁴ → 0.032 bar per L/min/s.
  M is split into the drillstring part M_d = ρ L_d/A_d and annulus segments ρ L_i/A_a, scaled so their
  sum is the file's M.
- Friction: θ·f(q) in bar with f(1000 L/min) = 1 (drilldiag.friction_laws).
- Hydrostatics: WellConfig.G_d_bar, G_a_bar, G_ai_bar (eq. 2f-2i).
- Choke: WellConfig.choke.flow_lpm (eq. 2e, L/min).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from drilldiag.friction_laws import darcy_factor
from drilldiag.vocabulary import REFERENCE_FLOW_LPM
from drilldiag.well import PA_PER_BAR, Choke, WellConfig

LPM_PER_M3S = 60000.0
LITRES_PER_M3 = 1000.0
SECONDS_PER_MINUTE = 60.0


@dataclass(frozen=True)
class ScaledWell:
    """The constants of eq. 2 in bar, L/min and s (see the module docstring for each conversion)."""

    compliance_d: float  # C_d = V_d/β_d, (L/min)/(bar/s)
    compliance_a: float  # C_a = V_a/β_a, (L/min)/(bar/s)
    inertia_d: float  # M_d, bar·s/(L/min)
    inertia_a_segments: tuple[float, ...]  # M_a,i, bar·s/(L/min); M_a = sum (bit to choke)
    G_d: float
    G_a: float
    G_ai: tuple[float, ...]
    #: Fraction of the annulus length (from the bit) at the middle of the whole annulus and of segment i:
    #: the annulus flow there is q_bit − C_a ṗ_c·fraction (compression stored upstream of that point).
    segment_mid_fractions: tuple[float, ...]
    #: M_a of a well without annulus sensors (no segments to hold it), else 0.
    inertia_a_unsegmented: float = 0.0

    @property
    def inertia_a(self) -> float:
        return sum(self.inertia_a_segments) + self.inertia_a_unsegmented

    @property
    def inertia(self) -> float:
        """M of eq. 2c."""
        return self.inertia_d + self.inertia_a


def scaled_well(well: WellConfig) -> ScaledWell:
    """Convert a WellConfig to the scaled constants of eq. 2."""
    rho = well.fluid_density_kg_m3
    m_d = rho * well.drillstring.length_m / well.drillstring.area_m2
    bounds = ((0.0, well.first_annulus_position_m), *well.segment_bounds_m)
    m_a = [rho * (b - a) / well.annulus.area_m2 for a, b in bounds]
    # The part before the first sensor belongs to no segment; keep it in the annulus total via segment 1
    # (without annulus sensors the whole annulus is one inertia with no segment).
    m_a = [m_a[0] + m_a[1], *m_a[2:]] if well.n_annulus else []
    unsegmented = 0.0 if well.n_annulus else rho * well.annulus.length_m / well.annulus.area_m2
    scale = well.inertia_kg_m4 / (m_d + sum(m_a) + unsegmented) / (PA_PER_BAR * LPM_PER_M3S)
    length = well.annulus.length_m
    return ScaledWell(
        compliance_d=well.drillstring.volume_m3
        * LITRES_PER_M3
        * SECONDS_PER_MINUTE
        / well.drillstring.bulk_modulus_bar,
        compliance_a=well.annulus.volume_m3
        * LITRES_PER_M3
        * SECONDS_PER_MINUTE
        / well.annulus.bulk_modulus_bar,
        inertia_d=m_d * scale,
        inertia_a_segments=tuple(m * scale for m in m_a),
        inertia_a_unsegmented=unsegmented * scale,
        G_d=well.G_d_bar,
        G_a=well.G_a_bar,
        G_ai=well.G_ai_bar,
        segment_mid_fractions=tuple(0.5 * (a + b) / length for a, b in well.segment_bounds_m),
    )


class ScalarChoke:
    """Choke.flow_lpm (eq. 2e, θ_c = 1) for one float pair: the observer calls it twice per sample, and
    numpy's per-call overhead would dominate its budget. Same table, same linear interpolation."""

    def __init__(self, choke: Choke) -> None:
        self._u = list(choke.opening_pct)
        self._g = list(choke.coefficient_lpm_per_sqrt_bar)
        self._p0 = choke.downstream_pressure_bar

    def coefficient(self, u: float) -> float:
        us, gs = self._u, self._g
        if u <= us[0]:
            return gs[0]
        if u >= us[-1]:
            return gs[-1]
        i = bisect.bisect_right(us, u) - 1
        return gs[i] + (gs[i + 1] - gs[i]) * (u - us[i]) / (us[i + 1] - us[i])

    def flow_lpm(self, p_c: float, u: float) -> float:
        dp = p_c - self._p0
        return math.copysign(self.coefficient(u) * math.sqrt(abs(dp)), dp) if dp else 0.0


@dataclass(frozen=True)
class Theta:
    """Known parameters θ of eq. 2j for the integrator: θ_c and θ_d, θ_b, θ_a,1..θ_a,N (bar at 1000 L/min).

    θ_a = Σ θ_a,i (eq. 2i) is implied.
    """

    c: float
    d: float
    b: float
    a_segments: tuple[float, ...]
    #: θ_a of a well without annulus sensors (no segments to sum), else None.
    a_unsegmented: float | None = None

    @property
    def a(self) -> float:
        return sum(self.a_segments) if self.a_unsegmented is None else self.a_unsegmented

    def vector(self) -> np.ndarray:
        """[θ_c, θ_d, θ_b, θ_a, θ_a,1..θ_a,N] in the order of eq. 2j."""
        return np.array([self.c, self.d, self.b, self.a, *self.a_segments])


def nominal_theta(well: WellConfig) -> Theta:
    """θ from the well file's physics (bar at 1000 L/min): Darcy–Weisbach pipe and annulus, orifice bit.

    The observer's fallback before any flow has been seen; θ_c = 1 (the choke table taken as right).
    """
    rho, mu = well.fluid_density_kg_m3, well.fluid_viscosity_pa_s
    q = REFERENCE_FLOW_LPM / LPM_PER_M3S

    def pipe_bar(conduit, length_m: float) -> float:
        v = q / conduit.area_m2
        reynolds = rho * v * conduit.hydraulic_diameter_m / mu
        factor = darcy_factor(reynolds, conduit.roughness_m / conduit.hydraulic_diameter_m)
        return factor * length_m / conduit.hydraulic_diameter_m * rho * v * v / 2 / PA_PER_BAR

    bit = rho * q * q / (2 * (well.bit.discharge_coefficient * well.bit.nozzle_area_m2) ** 2) / PA_PER_BAR
    return Theta(
        c=1.0,
        d=pipe_bar(well.drillstring, well.drillstring.length_m),
        b=bit,
        a_segments=tuple(pipe_bar(well.annulus, b - a) for a, b in well.segment_bounds_m),
        a_unsegmented=None if well.n_annulus else pipe_bar(well.annulus, well.annulus.length_m),
    )
