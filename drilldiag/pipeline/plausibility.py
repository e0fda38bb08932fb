"""Declared units against the physics, on the calibration interval (incident-free steady circulation by
the user's word): the mass balance and the pressures that the well's hydrostatics and friction law give.

A unit can be declared and still be wrong (a q_p in US gal/min declared as L/min, psi values below the
1035 psi that no bar reading can exceed): the reader's range checks cannot see those, the physics can.
"""

from __future__ import annotations

import numpy as np

from drilldiag.errors import CalibrationError
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.well import WellConfig

LPM_PER_GPM = 3.785411784
BAR_PER_PSI = 0.0689475729
#: A ratio within this factor of a unit conversion is read as that conversion (the Coriolis meter, the
#: stroke counter's pump efficiency and the friction law's uncertainty are far inside it).
CONVERSION_TOLERANCE = 2.0**0.25  # ±19 %, for the flow balance
PSI_TOLERANCE = 2.0  # the friction law is known to a factor of two at worst
#: Pressure differences smaller than this are not compared (noise and sensor offsets dominate them).
MIN_COMPARED_BAR = 1.0


def check_units_against_physics(
    well: WellConfig, log: Log, interval: tuple[float, float], min_flow_lpm: float
) -> None:
    """CalibrationError naming the column when the interval's steady flows or pressures are a unit
    conversion away from what the physics says: q_c / (q_p + q_bpp) at 3.785 or 1/3.785 (gpm), or a
    pressure's difference to p_c at 14.5 times the well's hydrostatics plus friction (psi)."""
    t = log.time_s
    q_p = log.column(columns.PUMP_FLOW)
    rows = (t >= interval[0]) & (t <= interval[1]) & (q_p >= min_flow_lpm)
    if rows.sum() < 2:
        return
    pumped = float(np.nanmedian(q_p[rows] + log.column(columns.BACKPRESSURE_PUMP_FLOW)[rows]))
    returned = float(np.nanmedian(log.column(columns.CHOKE_FLOW)[rows]))
    ratio = returned / pumped
    for factor, wrong, right in (
        (LPM_PER_GPM, columns.CHOKE_FLOW, columns.PUMP_FLOW),
        (1.0 / LPM_PER_GPM, columns.PUMP_FLOW, columns.CHOKE_FLOW),
    ):
        if _near(ratio, factor, CONVERSION_TOLERANCE):
            raise CalibrationError(
                f"{log.source}: during the calibration interval {interval[0]:g}:{interval[1]:g} s the return "
                f"flow {columns.CHOKE_FLOW} is {ratio:.3g} times the pumped flow (q_p + q_bpp), where the "
                f"mass balance says 1: column {right} looks like US gal/min (1 gpm = 3.785 L/min), or "
                f"{wrong} is in another unit than declared; state the units in a mapping file"
            )
    expected = expected_over_choke_bar(well, float(np.nanmedian(q_p[rows])))
    p_c = log.column(columns.CHOKE_PRESSURE)[rows]
    for column, bar in expected.items():
        if column not in log.frame or abs(bar) < MIN_COMPARED_BAR:
            continue
        measured = float(np.nanmedian(log.column(column)[rows] - p_c))
        if _near(measured / bar, 1.0 / BAR_PER_PSI, PSI_TOLERANCE):
            raise CalibrationError(
                f"{log.source}: during the calibration interval column {column} reads {measured:.4g} above "
                f"{columns.CHOKE_PRESSURE}, where the well's hydrostatics and friction give {bar:.3g} bar: "
                "the pressures look like psi taken for bar (1 psi = 0.0689 bar); state the unit in a "
                "mapping file"
            )


def expected_over_choke_bar(well: WellConfig, q_lpm: float) -> dict[str, float]:
    """Each pressure sensor's steady excess over p_c at pump flow q (bar): hydrostatics from the choke's
    height plus the friction between the sensor and the choke, at the well file's nominal θ (eq. 2)."""
    theta, shapes = nominal_theta(well), physics_friction_model(well)
    segments = [th * f.value(q_lpm) for th, f in zip(theta.a_segments, shapes.annulus_segments, strict=True)]
    out = {}
    for i, height in enumerate(well.annulus_sensor_heights_m):
        out[columns.annulus_pressure(i + 1)] = well.hydrostatic_bar(well.height_choke_m, height) + sum(
            segments[i:]
        )
    bit = well.hydrostatic_bar(well.height_choke_m, well.height_bit_m) + sum(segments)
    bit += theta.b * shapes.bit.value(q_lpm)
    out[columns.BIT_PRESSURE] = bit
    out[columns.PUMP_PRESSURE] = (
        bit
        - well.hydrostatic_bar(well.height_pump_m, well.height_bit_m)
        + theta.d * shapes.drillstring.value(q_lpm)
    )
    return out


def _near(ratio: float, factor: float, tolerance: float) -> bool:
    return bool(np.isfinite(ratio) and ratio > 0 and factor / tolerance <= ratio <= factor * tolerance)
