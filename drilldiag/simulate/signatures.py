"""Incident signatures from physics: the steady-state change each incident causes in the quantities the
observer estimates (eq. 4: Θ_D = [θ_d, θ_b, θ_a, Δq], Θ_I = [θ_a,1..θ_a,N]).

The estimates are taken as the observer's steady state would give them from clean measurements, with the
paper's quadratic characteristics (eq. 2k) evaluated at the *pump* flow, because the observer assumes
q_bit = q_p and annulus flow = bit flow (Sec. 5.1):

    θ_d = (p_p − p_d + G_d) / f(q_p)          (2f)
    θ_b = (p_d − p_a,1) / f(q_p)              (2g)
    θ_a = (p_a,1 − p_c − G_a) / f(q_p)        (2h)
    θ_a,i = (p_a,i − p_a,i+1 − G_a,i) / f(q_p) (2i)
    Δq = q_c − q_p                            (3)

with f(q) = (q / 1000 L/min)² so each θ reads as bar at 1000 L/min. Changes are reported relative to the
incident-free value (Δq relative to q_p), the normalisation eq. 18 argues for.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from drilldiag.logs import columns
from drilldiag.simulate.run import simulate
from drilldiag.simulate.scenario import Incident, NoiseSettings, PlantSettings, Scenario
from drilldiag.vocabulary import REFERENCE_FLOW_LPM
from drilldiag.well import WellConfig, load_well

CLEAN_NOISE = NoiseSettings(
    scale=0.0, pressure_resolution_bar=0.0, flow_resolution_lpm=0.0, choke_opening_resolution_pct=0.0
)
CLEAN_PLANT = PlantSettings(pump_pulsation_fraction=0.0, temperature_swing_c=0.0)
#: Magnitudes used for the table: mid-sized incidents of each kind at the paper's operating point.
DEFAULT_MAGNITUDES = {
    "lost_circulation": 300.0,
    "washout": 200.0,
    "gas_influx": 100.0,
    "bit_plugging": 0.3,
    "pack_off": 2.0,
}


def estimated_quantities(frame: pd.DataFrame, well: WellConfig) -> pd.DataFrame:
    """Θ_D and Θ_I per row from measurements by eq. 2f-2i and 3 (steady state, q_bit = q_p)."""
    n = well.n_annulus
    q_p = frame[columns.PUMP_FLOW].to_numpy()
    f = (q_p / REFERENCE_FLOW_LPM) ** 2
    p = {name: frame[name].to_numpy() for name in columns.pressures(n)}
    a = [p[columns.annulus_pressure(i)] for i in range(1, n + 1)] + [p[columns.CHOKE_PRESSURE]]
    out = {
        "theta_d": (p[columns.PUMP_PRESSURE] - p[columns.BIT_PRESSURE] + well.G_d_bar) / f,
        "theta_b": (p[columns.BIT_PRESSURE] - a[0]) / f,
        "theta_a": (a[0] - p[columns.CHOKE_PRESSURE] - well.G_a_bar) / f,
        "dq": frame[columns.CHOKE_FLOW].to_numpy() - q_p,
    }
    for i in range(n):
        out[f"theta_a{i + 1}"] = (a[i] - a[i + 1] - well.G_ai_bar[i]) / f
    return pd.DataFrame(out)


@dataclass(frozen=True)
class Signature:
    """Relative steady-state change of Θ_D and Θ_I for one incident type, position and magnitude."""

    type: str
    position: int | None
    magnitude: float
    relative_change: dict[str, float]  # theta_d, theta_b, theta_a, dq (Δq / q_p), theta_a1..theta_aN


def incident_signature(
    incident_type: str,
    position: int | None,
    magnitude: float | None = None,
    well: WellConfig | None = None,
    flow_lpm: float = 1300.0,
    setpoint_bar: float = 15.0,
    settle_s: float = 150.0,
) -> Signature:
    """Simulate the clean plant before and ``settle_s`` after the incident and compare the estimates.

    Gas never reaches a true steady state while it travels to the choke; ``settle_s`` is then how long
    after the influx started the "after" window ends (pass 1200 s for gas that has reached the choke).
    """
    well = well or load_well()
    magnitude = DEFAULT_MAGNITUDES[incident_type] if magnitude is None else magnitude
    start, window = 60.0, 30.0
    incident = Incident(
        incident_type,
        start_s=start,
        end_s=start + settle_s + 100.0,
        magnitude=magnitude,
        position=position,
        ramp_s=5.0,
    )
    scenario = Scenario(
        duration_s=start + settle_s,
        pump_lpm=((0.0, flow_lpm),),
        choke_setpoint_bar=((0.0, setpoint_bar),),
        incidents=(incident,),
        noise=CLEAN_NOISE,
        plant=CLEAN_PLANT,
        calibration_s=start,
        name=f"signature {incident_type}",
    )
    estimates = estimated_quantities(simulate(scenario, well=well).frame, well)
    t = np.arange(len(estimates)) * scenario.plant.sample_period_s
    before = estimates[(t >= start - window) & (t < start)].mean()
    after = estimates[t >= start + settle_s - window].mean()
    change = {}
    for name in estimates.columns:
        reference = flow_lpm if name == "dq" else before[name]
        change[name] = float((after[name] - before[name]) / reference)
    return Signature(incident_type, position, magnitude, change)


def signature_table(
    well: WellConfig | None = None, flow_lpm: float = 1300.0, gas_settle_s: float = 150.0
) -> pd.DataFrame:
    """One row per incident type and position (bit plugging: one row) of relative changes."""
    well = well or load_well()
    rows = []
    for kind in ("lost_circulation", "washout", "gas_influx", "pack_off", "bit_plugging"):
        positions = [None] if kind == "bit_plugging" else range(1, well.n_annulus + 1)
        for j in positions:
            settle = gas_settle_s if kind == "gas_influx" else 150.0
            sig = incident_signature(kind, j, well=well, flow_lpm=flow_lpm, settle_s=settle)
            rows.append({"type": kind, "position": j, "magnitude": sig.magnitude, **sig.relative_change})
    return pd.DataFrame(rows)


def signs(table: pd.DataFrame, tolerance: float = 0.01) -> pd.DataFrame:
    """+, − or 0 for each relative change (0 when smaller than ``tolerance``)."""
    values = table.drop(columns=["type", "position", "magnitude"])
    marks = np.where(values > tolerance, "+", np.where(values < -tolerance, "−", "0"))
    return pd.concat(
        [table[["type", "position"]], pd.DataFrame(marks, columns=values.columns, index=table.index)], axis=1
    )
