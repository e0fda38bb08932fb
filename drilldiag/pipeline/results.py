"""Result objects of the Diagnoser: the contract between the core, the CLI and the dashboard.

:class:`Event` is built by :mod:`drilldiag.detection.events` and is one of these results (imported from
here by the CLI and the dashboard). Event JSON keys follow docs/contracts.md §3 exactly; extra keys are
allowed, these keep their meaning.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from drilldiag.detection.events import Event
from drilldiag.sensors import SensorFault

__all__ = ["Diagnosis", "Event", "compact_codes", "compact_names", "name_in"]


def compact_names(names: np.ndarray | pd.Categorical) -> pd.Categorical:
    """Per-sample names (the rig state, the isolated type) as one-byte codes over the names that occur,
    decoded where read: ``== name`` gives a bool mask (all False for a name that does not occur), an
    element or an iteration gives the name (a ``str``), ``np.asarray`` the names. Lossless: the codes
    index the log's own names. A day at 10 Hz holds its rig states in 0.9 MB instead of 48 MB as
    ``'<U14'`` strings, and its isolated types in 0.9 MB instead of up to 55 MB (``'<U16'``)."""
    return pd.Categorical(names)


def compact_codes(codes: np.ndarray, names: Sequence[str]) -> pd.Categorical:
    """:func:`compact_names` of ``np.asarray(names)[codes]`` (the same categories, sorted, and codes),
    made from the codes without building the string array (56 B a row for the rig states)."""
    codes = np.asarray(codes)
    present = [int(i) for i in np.flatnonzero(np.bincount(codes, minlength=len(names)))]
    order = sorted(present, key=lambda i: names[i])
    recode = np.full(len(names), -1, dtype=np.int8)
    recode[order] = np.arange(len(order))
    return pd.Categorical.from_codes(recode[codes], categories=[names[i] for i in order])


def name_in(names: np.ndarray | pd.Categorical, wanted: Sequence[str]) -> np.ndarray:
    """Whether each sample's name is one of ``wanted``, a bool mask: a :func:`compact_names` Categorical is
    read by its codes (``np.isin`` on it would first decode every sample, 70 B a row in all)."""
    if isinstance(names, pd.Categorical):
        return np.r_[np.isin(names.categories, wanted), False][names.codes]  # code -1 (none) is False
    return np.isin(names, wanted)


@dataclass(frozen=True)
class Diagnosis:
    """Everything one run of the Diagnoser produced, sample by sample, plus its events.

    Arrays have one entry per log row. ``estimates`` holds the observer outputs (columns p_p_hat, p_c_hat,
    q_bit_hat, q_c_hat, theta_c, theta_d, theta_b, theta_a, theta_a1..theta_aN, dq_hat). ``statistics``
    holds the GLRT traces g(k): g_det_t, g_det_gauss, g_loc_t, g_loc_gauss (NaN where not computed).
    ``isolated_type`` and ``rig_state`` are held compactly (:func:`compact_names`; ``np.asarray`` gives
    the names). ``isolated_type`` is "" where there is no alarm; ``position`` is 0 where none is located.
    ``monitoring`` is True where some detector watched: the GLRTs while circulating, the flow balance
    through ramps, settling and re-referencing, the connection check with the pumps off after its
    hold-off (:mod:`.connections`); False elsewhere (observer condition (8) failed, a faulty
    transmitter, a stop's hold-off), and ``rig_state`` names why.
    ``sensor_faults``: the stretches :mod:`drilldiag.sensors` flagged, in time order.
    ``notes`` say what the run watched and why it reported what it did (:mod:`.account`); ``warnings``
    say what is wrong with its inputs, e.g. a well file that does not fit the log (:mod:`.well_fit`).
    """

    time_s: np.ndarray
    estimates: pd.DataFrame
    statistics: pd.DataFrame
    thresholds: dict[str, float]
    alarm: np.ndarray
    isolated_type: pd.Categorical
    position: np.ndarray
    monitoring: np.ndarray
    rig_state: pd.Categorical
    events: tuple[Event, ...]
    settings: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    sensor_faults: tuple[SensorFault, ...] = ()
