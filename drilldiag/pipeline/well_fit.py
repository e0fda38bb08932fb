"""Does the well file describe the log? The friction and choke parameters the observer identified in the
calibration interval against what the well file predicts for them.

Why the parameters and not the output residuals: the observer is adaptive (eq. 5-7), so θ̂ absorbs a
wrong length, bit or choke and its output errors p_p − p̂_p, p_c − p̂_c, q_c − q̂_c stay at the sensor
noise whatever the well file says (measured: within 2 % of each other for the right and five wrong well
files, docs/method.md). What a wrong well file cannot hide is the size of θ̂ itself: θ (bar at
1000 L/min, eq. 2d) is predicted from the file's geometry and fluid by :func:`nominal_theta`
(Darcy–Weisbach pipe and annulus, orifice bit), and θ_c = 1 when the choke table is right (eq. 2e).

Rules (thresholds and their budget in docs/method.md, "Does the well fit the log?"):

1. θ_d, θ_b, θ_a: the median θ̂ over the calibration interval's monitored samples is within
   ``relative_tolerance`` of the prediction, plus the allowance of two transmitters' zero uncertainty
   read as a difference at the interval's flow.
2. θ_a,i: each annulus segment's θ̂ against its share of θ̂_a predicted from the sensor positions (the
   annulus scale is rule 1's): the same tolerance and allowance — this tests the sensor positions.
3. θ_c: within ``choke_tolerance`` of 1.

A θ̂ at the observer's floor (the measured pressure difference does not even reach the hydrostatic head
the file's heights give) is reported with the heights and density as the suspects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from drilldiag.estimation.observer import theta_names
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.well import WellConfig


@dataclass(frozen=True)
class WellFitSettings:
    """Tolerances of the fit check (docs/method.md gives the budget behind each).

    relative_tolerance: friction-factor correlation, roughness and the fluid's effective viscosity
        together (±30 %).
    choke_tolerance: a choke table against the valve it describes, with the flow-out meter (±20 %).
    transmitter_zero_bar: one pressure transmitter's zero uncertainty (1σ), bar.
    coverage: multiples of that uncertainty allowed (2: about 95 %).
    """

    relative_tolerance: float = 0.3
    choke_tolerance: float = 0.2
    transmitter_zero_bar: float = 0.05
    coverage: float = 2.0


@dataclass(frozen=True)
class Misfit:
    """One parameter whose identified value the well file does not predict."""

    parameter: str
    estimated: float
    predicted: float
    allowed: float
    at_floor: bool

    def describe(self) -> str:
        what, unit, suspects = _DESCRIPTIONS.get(self.parameter) or _segment_description(self.parameter)
        if self.at_floor:
            return (
                f"{what}: the measured pressure difference does not reach the hydrostatic head the well "
                f"file gives (θ̂ at its floor, predicted {self.predicted:.3g}{unit}): check the sensor "
                "heights and the fluid density"
            )
        change = 100.0 * (self.estimated / self.predicted - 1.0)
        return (
            f"{what} is {self.estimated:.3g}{unit} in the calibration interval, the well file predicts "
            f"{self.predicted:.3g}{unit} ({change:+.0f} %, allowed ±{self.allowed:.2g}{unit}): "
            f"check {suspects}"
        )


_PER_1000 = " bar at 1000 L/min"
_DESCRIPTIONS: dict[str, tuple[str, str, str]] = {
    "theta_c": ("the choke coefficient θ_c", "", "the choke table and the flow-out meter q_c"),
    "theta_d": (
        "the drillstring friction θ_d",
        _PER_1000,
        "the drillstring length and inner diameter and the fluid's density and viscosity",
    ),
    "theta_b": ("the bit pressure loss θ_b", _PER_1000, "the bit's nozzle area and discharge coefficient"),
    "theta_a": ("the annulus friction θ_a", _PER_1000, "the annulus length and diameters"),
}


def _segment_description(parameter: str) -> tuple[str, str, str]:
    i = parameter.removeprefix("theta_a")
    return (
        f"the friction of annulus segment {i} θ_a{i}",
        _PER_1000,
        "the annulus sensor positions (annulus_sensors.positions_m)",
    )


@dataclass(frozen=True)
class WellFit:
    """The check's verdict: no misfits means the well file fits."""

    well_name: str
    well_source: str
    misfits: tuple[Misfit, ...]

    @property
    def fits(self) -> bool:
        return not self.misfits

    def warnings(self) -> tuple[str, ...]:
        """One line per misfit, naming the well file (the CLI prefixes ``warning:``)."""
        return tuple(
            f"well file {self.well_source} ({self.well_name}) does not fit this log: {m.describe()}"
            for m in self.misfits
        )


def check_well_fit(
    well: WellConfig,
    estimates: pd.DataFrame,
    flows_lpm: tuple[np.ndarray, np.ndarray],
    h0: np.ndarray,
    floor_bar: float,
    settings: WellFitSettings | None = None,
) -> WellFit:
    """The rules of the module docstring on the samples ``h0`` (calibration interval, monitoring on).

    estimates: the observer's columns (theta_c, theta_d, theta_b, theta_a, theta_a1..N); a layout that
    identifies fewer parameters simply has fewer columns. flows_lpm: (q_p, q_bpp) per sample.
    floor_bar: the observer's θ floor (ObserverSettings.theta_floor_bar).
    """
    s = settings or WellFitSettings()
    if not np.any(h0):
        return WellFit(well.name, well.source, ())
    nominal = nominal_theta(well)
    predicted = dict(zip(theta_names(well.n_annulus), nominal.vector(), strict=True))
    identified = {
        name: float(np.nanmedian(estimates[name].to_numpy()[h0]))
        for name in predicted
        if name in estimates.columns
    }
    q_p = float(np.nanmedian(flows_lpm[0][h0]))
    q_annulus = q_p + float(np.nanmedian(flows_lpm[1][h0]))
    laws = physics_friction_model(well)
    law_of = {"theta_d": (laws.drillstring, q_p), "theta_b": (laws.bit, q_p), "theta_a": (laws.annulus, q_p)}
    zero = s.coverage * math.sqrt(2.0) * s.transmitter_zero_bar
    misfits = []
    for name, estimate in identified.items():
        if not math.isfinite(estimate):
            continue
        expected = predicted[name]
        if name == "theta_c":
            allowed = s.choke_tolerance
        else:
            if name not in law_of and "theta_a" in identified and predicted["theta_a"] > 0:
                expected *= identified["theta_a"] / predicted["theta_a"]  # rule 2: the share, not the scale
            law, q = law_of.get(name, (laws.annulus, q_annulus))
            shape = abs(law.value(q)) if q > 0 else 0.0
            allowed = s.relative_tolerance * expected + (zero / shape if shape > 0 else math.inf)
        if abs(estimate - expected) > allowed:
            at_floor = name != "theta_c" and estimate <= 10.0 * floor_bar
            misfits.append(Misfit(name, estimate, expected, allowed, at_floor))
    return WellFit(well.name, well.source, tuple(misfits))
