"""The sensor layout: which pressures a log measures, and what the observer can identify from them.

A rig seldom has the flow loop's layout (bit pressure p_d and four annulus pressures at 10 Hz): p_d is
often missing, and there is at most one annulus pressure at the bit (PWD). The layout is read from the
channels a log has (:func:`layout_of`), never configured separately, so that a later stage can run a
reduced layout when a channel is known to be faulty (drop it from ``channels``).

Friction parts along the flow path, in eq. 2j's order: the drillstring (θ_d, p_p → p_d), the bit (θ_b,
p_d → p_a1) and the annulus (θ_a, p_a1 → p_c). A part whose two ends are both measured is identified on
its own; parts between two consecutive measured pressures form one *group* whose friction the observer
estimates as one scale factor (its relative change). The annulus segments θ_a,1..θ_a,N need every annulus
sensor; they localize only when there are two or more (one segment is the whole annulus).
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, replace

from drilldiag.errors import LogError
from drilldiag.logs import columns
from drilldiag.well import WellConfig

#: Friction parts of Θ_D in eq. 2j's order (θ_d, θ_b, θ_a), by their letter in a channel name.
FRICTION_PARTS = ("d", "b", "a")
#: The flow-change channel Δq̂ of Θ_D, measured by every layout (surface flows only).
FLOW_CHANNEL_NAME = "dq_hat"


@dataclass(frozen=True)
class SensorLayout:
    """Which downhole pressures exist: p_d (``bit_pressure``) and p_a1..p_aN (``n_annulus``)."""

    bit_pressure: bool
    n_annulus: int

    @property
    def name(self) -> str:
        """full, no_bit_pressure, pwd (one annulus pressure, no p_d), surface, or a description."""
        n = self.n_annulus
        if n >= 2:
            return "full" if self.bit_pressure else "no_bit_pressure"
        if self.bit_pressure:
            return "bit_pressure_and_pwd" if n == 1 else "bit_pressure_only"
        return "pwd" if n == 1 else "surface"

    @property
    def friction_groups(self) -> tuple[tuple[int, ...], ...]:
        """Indices into (θ_d, θ_b, θ_a) of each identifiable group, in flow order."""
        groups, current = [], [0]
        for part, split in ((1, self.bit_pressure), (2, self.n_annulus >= 1)):
            if split:
                groups.append(tuple(current))
                current = []
            current.append(part)
        groups.append(tuple(current))
        return tuple(groups)

    @property
    def is_full(self) -> bool:
        """Every friction part identified on its own (θ_d, θ_b, θ_a as in the paper)."""
        return len(self.friction_groups) == len(FRICTION_PARTS)

    @property
    def detection_channels(self) -> tuple[str, ...]:
        """Θ_D for this layout: one friction channel per group (theta_d, theta_db, ...), then Δq̂."""
        names = ("theta_" + "".join(FRICTION_PARTS[i] for i in g) for g in self.friction_groups)
        return (*names, FLOW_CHANNEL_NAME)

    @property
    def flow_channel(self) -> int:
        """Index of Δq̂ among the detection channels."""
        return len(self.detection_channels) - 1

    @property
    def has_positions(self) -> bool:
        """Segments exist to localize in: two or more annulus pressures."""
        return self.n_annulus >= 2

    @property
    def localization_channels(self) -> tuple[str, ...]:
        """Θ_I: the segments θ_a,1..θ_a,N where they localize; else the annulus-side friction channel.

        Without segments the localization stage still runs on that one channel (so that every layout has
        the same stages), but no position is ever reported from it (:attr:`has_positions`).
        """
        if self.has_positions:
            return tuple(f"theta_a{i}" for i in range(1, self.n_annulus + 1))
        return (self.detection_channels[-2],)

    @property
    def pressure_columns(self) -> tuple[str, ...]:
        """The pressure columns a log of this layout carries."""
        bit = (columns.BIT_PRESSURE,) if self.bit_pressure else ()
        return (
            columns.PUMP_PRESSURE,
            columns.CHOKE_PRESSURE,
            *bit,
            *columns.annulus_pressures(self.n_annulus),
        )

    def describe(self) -> str:
        """One line for notices and the diagnosis JSON."""
        parts = ["p_d" if self.bit_pressure else "no p_d"]
        parts.append(f"{self.n_annulus} annulus pressure(s)" if self.n_annulus else "no annulus pressure")
        return f"{self.name} ({', '.join(parts)}; Θ_D = {', '.join(self.detection_channels)})"

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "bit_pressure": self.bit_pressure,
            "n_annulus": self.n_annulus,
            "detection_channels": list(self.detection_channels),
            "positions": self.has_positions,
        }


def full_layout(n_annulus: int) -> SensorLayout:
    """The paper's layout: p_d and every annulus sensor of the well."""
    return SensorLayout(bit_pressure=True, n_annulus=n_annulus)


def layout_of(channels: Collection[str], n_annulus: int) -> SensorLayout:
    """The layout of the channels available (a log's columns, less any known faulty ones).

    ``n_annulus`` is the number of annulus sensors the well file lists; the annulus channels present
    must be exactly p_a1..p_aN for that N (checked by the reader, :func:`check_annulus`).
    """
    present = set(channels)
    annulus = sum(1 for c in columns.annulus_pressures(n_annulus) if c in present)
    return SensorLayout(bit_pressure=columns.BIT_PRESSURE in present, n_annulus=annulus)


def check_annulus(found: list[str], n_annulus: int, file: str, well_source: str) -> None:
    """The log's annulus pressure columns are exactly the well's sensors p_a1..p_aN (N may be 0)."""
    expected = list(columns.annulus_pressures(n_annulus))
    if sorted(found) != sorted(expected):
        listed = ", ".join(expected) if expected else "none (annulus_sensors is empty)"
        raise LogError(
            f"{file}: the log has {len(found)} annulus pressure column(s) ({', '.join(found) or 'none'}) "
            f"but the well configuration {well_source} has {n_annulus} annulus sensors ({listed}); the "
            "well file's [annulus_sensors] must list exactly the sensors the log has, p_a1 nearest the bit"
        )


def keep_first_sensors(well: WellConfig, n_annulus: int) -> WellConfig:
    """The well with only its first ``n_annulus`` annulus sensors (p_a1 nearest the bit): how a rig with
    PWD only, or with no annulus pressure, is described from the flow loop's well file."""
    return replace(
        well,
        annulus_sensor_positions_m=well.annulus_sensor_positions_m[:n_annulus],
        annulus_sensor_heights_m=well.annulus_sensor_heights_m[:n_annulus],
    )
