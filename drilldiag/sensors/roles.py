"""What each measured channel feeds, and so what a fault of it costs the diagnosis (eq. 4-7).

* p_a,2..p_a,N enter only the segment frictions θ_a,i of Θ_I: a fault of one costs the position;
* p_d and p_a,1 enter Θ_D, but a layout without them exists (drilldiag.logs.layout): without p_d, θ_d
  and θ_b are one group θ_db; without p_a,1 the annulus pressures above it no longer reach down to the
  bit, so the layout keeps none of them (θ_b and θ_a are one group θ_ba, and there are no positions);
* the surface channels q_p, q_bpp, u_c, p_p, p_c and q_c enter every layout's observer (eq. 5-7):
  a fault of one mutes detection whatever the layout.
"""

from __future__ import annotations

from collections.abc import Collection

from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout
from drilldiag.logs.log import Log
from drilldiag.sensors.faults import REPAIRED_KINDS


def localization_only(log: Log) -> tuple[str, ...]:
    """The transmitters that feed only Θ_I: p_a,2..p_a,N enter the segment friction θ_a,i alone, while
    p_d and p_a,1 enter θ_d, θ_b and θ_a of Θ_D (eq. 4-7)."""
    return columns.annulus_pressures(log.n_annulus)[1:]


def detection_fed(log: Log) -> tuple[str, ...]:
    """Every channel of the log whose fault mutes the layout's detection: all but
    :func:`localization_only`."""
    return tuple(
        c for c in columns.canonical(log.n_annulus)[1:] if c in log.frame and c not in localization_only(log)
    )


def droppable(log: Log) -> tuple[str, ...]:
    """The detection channels a reduced layout can do without: p_d and p_a,1, where the log has them."""
    return tuple(c for c in (columns.BIT_PRESSURE, columns.annulus_pressure(1)) if c in log.frame)


def required(log: Log) -> tuple[str, ...]:
    """The detection channels no layout does without (the surface channels the log has)."""
    return tuple(c for c in detection_fed(log) if c not in droppable(log))


def without(layout: SensorLayout, faulty: Collection[str]) -> SensorLayout:
    """The layout left when the droppable channels ``faulty`` are dropped (see the module docstring)."""
    return SensorLayout(
        bit_pressure=layout.bit_pressure and columns.BIT_PRESSURE not in faulty,
        n_annulus=0 if columns.annulus_pressure(1) in faulty else layout.n_annulus,
    )


def mutes_detection(flagged: Collection[tuple[str, str]], layout: SensorLayout) -> bool:
    """Whether the faults flagged at one sample, (channel, kind) pairs, mute the layout's detection."""
    unlocated = columns.annulus_pressures(layout.n_annulus)[1:]
    return any(kind not in REPAIRED_KINDS and c not in unlocated for c, kind in flagged)


def loses_position(flagged: Collection[tuple[str, str]], layout: SensorLayout) -> bool:
    """Whether the faults flagged at one sample take the position away (a faulty p_a,2..p_a,N)."""
    unlocated = columns.annulus_pressures(layout.n_annulus)[1:]
    return any(kind not in REPAIRED_KINDS and c in unlocated for c, kind in flagged)
