"""The validated log that every later stage reads."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout


@dataclass(frozen=True)
class Log:
    """A log in canonical columns (docs/contracts.md §1) on a uniform time grid.

    ``frame`` holds the canonical columns first, then every ``ref_`` and unknown column untouched.
    ``segments`` are the [start, stop) row ranges of contiguous usable data: a long NaN gap splits the
    log, and later stages restart their filters at each segment's start. ``bridged`` marks rows whose
    values were interpolated across a short gap. ``bit_pressure``: the log has p_d (with ``n_annulus``, its
    sensor layout, drilldiag.logs.layout). ``pulsed``: downhole channels sent by mud pulse, NaN between
    their own samples (drilldiag.logs.pulsed). ``notices`` say, in plain words naming file, column and
    rows, every handling the reader applied (resampling, bridged gaps, splits).
    """

    frame: pd.DataFrame
    source: str
    n_annulus: int
    sample_period_s: float
    segments: tuple[tuple[int, int], ...]
    bridged: np.ndarray
    notices: tuple[str, ...] = ()
    bit_pressure: bool = True
    pulsed: tuple[str, ...] = ()

    @property
    def layout(self) -> SensorLayout:
        """The sensor layout of the log's channels."""
        return SensorLayout(bit_pressure=self.bit_pressure, n_annulus=self.n_annulus)

    @property
    def time_s(self) -> np.ndarray:
        return self.frame[columns.TIME].to_numpy(dtype=float)

    def __len__(self) -> int:
        return len(self.frame)

    def column(self, name: str) -> np.ndarray:
        return self.frame[name].to_numpy(dtype=float)

    def reference_columns(self) -> tuple[str, ...]:
        """The ``ref_`` columns: ground truth for plots, never read by the diagnosis."""
        return tuple(c for c in self.frame.columns if c.startswith(columns.REFERENCE_PREFIX))

    def reduced(self, layout: SensorLayout) -> Log:
        """The log with only the downhole channels of ``layout`` (p_d dropped without it, annulus
        pressures beyond its N dropped): a rig's layout simulated from a flow-loop log, or the channels
        left when some are known to be faulty. The well must then list only those annulus sensors."""
        if layout.n_annulus > self.n_annulus or (layout.bit_pressure and not self.bit_pressure):
            raise ValueError(f"{self.source}: cannot reduce the layout {self.layout.name} to {layout.name}")
        drop = list(columns.annulus_pressures(self.n_annulus)[layout.n_annulus :])
        if not layout.bit_pressure and self.bit_pressure:
            drop.append(columns.BIT_PRESSURE)
        return replace(
            self,
            frame=self.frame.drop(columns=drop),
            n_annulus=layout.n_annulus,
            bit_pressure=layout.bit_pressure,
            pulsed=tuple(c for c in self.pulsed if c not in drop),
        )

    def at_log_rate(self) -> Log:
        """The log without its mud-pulse channels (and the annulus pressures above a pulsed one): the
        channels the diagnosis reads. Its statistics assume a new, independent sample every row; a
        pulsed channel has one every 5-20 s (drilldiag.logs.pulsed, docs/method.md "Mud-pulse PWD")."""
        if not self.pulsed:
            return self
        annulus = columns.annulus_pressures(self.n_annulus)
        n = next((i for i, c in enumerate(annulus) if c in self.pulsed), self.n_annulus)
        return self.reduced(SensorLayout(self.bit_pressure and columns.BIT_PRESSURE not in self.pulsed, n))

    def slice_time(self, start_s: float, end_s: float) -> Log:
        """Rows with start_s <= t < end_s, segments clipped to them."""
        t = self.time_s
        lo, hi = int(np.searchsorted(t, start_s, "left")), int(np.searchsorted(t, end_s, "left"))
        segs = tuple((max(a, lo) - lo, min(b, hi) - lo) for a, b in self.segments if min(b, hi) > max(a, lo))
        return Log(
            frame=self.frame.iloc[lo:hi].reset_index(drop=True),
            source=self.source,
            n_annulus=self.n_annulus,
            sample_period_s=self.sample_period_s,
            segments=segs,
            bridged=self.bridged[lo:hi],
            notices=self.notices,
            bit_pressure=self.bit_pressure,
            pulsed=self.pulsed,
        )
