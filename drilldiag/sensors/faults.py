"""The result of sensor validation: faulty stretches per channel, as masks and as listed faults."""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

import numpy as np

from drilldiag.masks import true_runs

FROZEN = "frozen"
ZERO_FLOW = "zero_flow"
SPIKE = "spike"
DRIFT = "drift"
DROPOUT = "dropout"
#: The kinds of sensor fault, as the diagnosis JSON names them (docs/contracts.md §3, sensor_faults).
FAULT_KINDS = (FROZEN, ZERO_FLOW, SPIKE, DRIFT, DROPOUT)
#: Kinds whose samples are repaired (held at the last good value) instead of muting the diagnosis: an
#: isolated spike is one sample, and muting would cost a whole settle-and-re-reference (about a minute).
REPAIRED_KINDS = (SPIKE,)


@dataclass(frozen=True)
class SensorFault:
    """One faulty stretch of one channel: [start_s, end_s] are the first and last flagged samples."""

    channel: str
    kind: str
    start_s: float
    end_s: float

    def to_dict(self) -> dict:
        return {"channel": self.channel, "kind": self.kind, "start_s": self.start_s, "end_s": self.end_s}


@dataclass(frozen=True)
class SensorCheck:
    """Per channel and kind, the samples flagged faulty (boolean masks over the log's rows)."""

    masks: Mapping[tuple[str, str], np.ndarray]
    n_rows: int

    def channel_mask(self, channel: str, kinds: tuple[str, ...] = FAULT_KINDS) -> np.ndarray:
        """Samples where ``channel`` is faulty in any of ``kinds``."""
        out = np.zeros(self.n_rows, dtype=bool)
        for (c, kind), mask in self.masks.items():
            if c == channel and kind in kinds:
                out |= mask
        return out

    def muting(self, channels: Collection[str]) -> np.ndarray:
        """Samples where one of ``channels`` has a fault that mutes what it feeds (every kind but the
        repaired ones). A reduced sensor layout without the channel could run there instead."""
        out = np.zeros(self.n_rows, dtype=bool)
        for (channel, kind), mask in self.masks.items():
            if channel in channels and kind not in REPAIRED_KINDS:
                out |= mask
        return out

    def faults(self, time_s: np.ndarray) -> tuple[SensorFault, ...]:
        """Every flagged stretch, in time order."""
        found = [
            SensorFault(channel, kind, float(time_s[a]), float(time_s[b - 1]))
            for (channel, kind), mask in self.masks.items()
            for a, b in true_runs(mask)
        ]
        return tuple(sorted(found, key=lambda f: (f.start_s, f.channel, f.kind)))
