"""The schematic's state at a time, from a diagnosis."""

from __future__ import annotations

import numpy as np

from drilldiag.pipeline.results import Diagnosis

from ...figures.schematic import SchematicState


def schematic_state(diagnosis: Diagnosis, time_s: float) -> SchematicState:
    """The isolated incident at a time: the event covering it, else the per-sample isolation, else none."""
    k = int(np.clip(np.searchsorted(diagnosis.time_s, time_s), 0, len(diagnosis.time_s) - 1))
    monitoring = bool(diagnosis.monitoring[k])
    for e in diagnosis.events:
        if e.start_s <= time_s <= e.end_s:
            return SchematicState(time_s, e.type, e.position, e.magnitude, e.magnitude_unit, monitoring)
    kind = str(diagnosis.isolated_type[k]) or None
    position = int(diagnosis.position[k]) or None
    return SchematicState(time_s, kind, position, None, "", monitoring)
