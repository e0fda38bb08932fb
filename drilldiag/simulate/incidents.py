"""Where on the grid each incident acts, and which annulus segment (position j) that is."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drilldiag.errors import ConfigError
from drilldiag.simulate.grid import Grid
from drilldiag.simulate.scenario import Incident
from drilldiag.well import WellConfig


@dataclass(frozen=True)
class PlacedIncident:
    """An incident with its grid location: annulus node (loss, gas, washout's outlet), drillstring node
    (washout's inlet) or annulus face (pack-off), its distance from the bit and its segment 1..N."""

    incident: Incident
    distance_m: float | None
    position: int | None
    annulus_node: int | None = None
    drill_node: int | None = None
    annulus_face: int | None = None


def segment_of(well: WellConfig, distance_m: float) -> int:
    """Annulus position j (1..N) holding a point at ``distance_m`` from the bit (0 if below p_a1)."""
    return int(np.searchsorted(np.asarray(well.annulus_sensor_positions_m), distance_m, side="right"))


def place(incident: Incident, well: WellConfig, grid: Grid, index: int) -> PlacedIncident:
    key = f"incidents[{index}]"
    if incident.type == "bit_plugging":
        return PlacedIncident(incident, None, None)
    bounds = well.segment_bounds_m
    if incident.position is not None and incident.position > len(bounds):
        raise ConfigError(
            f"<scenario>: key '{key}.position' must be 1..{len(bounds)}, got {incident.position}"
        )
    if incident.distance_m is not None:
        target = incident.distance_m
    elif incident.type == "gas_influx" and incident.position is None:
        target = well.annulus.length_m / 2.0  # the flow loop injects nitrogen mid-annulus (paper, Sec. 2)
    else:
        lo, hi = bounds[incident.position - 1]
        target = (lo + hi) / 2.0
    spacing = grid.annulus_spacing_m
    if incident.type == "pack_off":
        mids = (np.arange(grid.cells) + 0.5) * spacing
        k = _nearest_in_segment(well, mids, target, incident, key)
        return PlacedIncident(
            incident, float(mids[k]), segment_of(well, mids[k]), annulus_face=grid.annulus_face(k)
        )
    nodes = np.arange(grid.cells + 1) * spacing
    k = _nearest_in_segment(well, nodes, target, incident, key)
    distance = float(nodes[k])
    drill = None
    if incident.type == "washout":
        drill_distance = grid.node_distance_m[: grid.cells + 1]
        drill = int(np.argmin(np.abs(drill_distance - distance)))
    return PlacedIncident(
        incident, distance, segment_of(well, distance), annulus_node=grid.annulus_node(k), drill_node=drill
    )


def _nearest_in_segment(
    well: WellConfig, points: np.ndarray, target: float, incident: Incident, key: str
) -> int:
    """Grid point nearest ``target`` that lies strictly inside the wanted segment (not on a sensor)."""
    wanted = incident.position if incident.position is not None else segment_of(well, target)
    if wanted < 1:
        raise ConfigError(
            f"<scenario>: key '{key}.distance_m' = {target} m lies below p_a1, outside the segments"
        )
    lo, hi = well.segment_bounds_m[wanted - 1]
    inside = np.flatnonzero((points > lo) & (points < hi))
    if inside.size == 0:
        raise ConfigError(
            f"<scenario>: '{key}': no grid point inside segment {wanted} ({lo}-{hi} m); raise plant.cells"
        )
    return int(inside[np.argmin(np.abs(points[inside] - target))])
