"""Saving and reloading calibrations (JSON) and diagnoses (Arrow IPC + JSON) for later sessions.

A saved file is {"format_version": FORMAT_VERSION, "content": ...}. Inside, dataclasses are written as
{"__dataclass__": "module:Class", field: value, ...}, numpy arrays as {"__ndarray__": nested list,
"dtype": ...}, tuples as {"__tuple__": [...]}. Only classes inside the ``drilldiag`` package are rebuilt,
so a calibration file cannot import arbitrary code.

Versions: 1 is the bare content without the envelope (drilldiag up to commit f82c439); 2 adds the
envelope. A class that has moved since a file was written is found through :data:`MOVED_CLASSES`, so
that a calibration saved by an older drilldiag still loads; a file of an unknown version is refused.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from drilldiag.errors import DrilldiagError
from drilldiag.pipeline.calibration import Calibration
from drilldiag.pipeline.results import Diagnosis, compact_names
from drilldiag.pipeline.stored import SUFFIX, load_samples, save_samples

FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
#: "module:Class" an older file names → where that class lives now.
MOVED_CLASSES = {
    "drilldiag.pipeline.diagnoser:Calibration": "drilldiag.pipeline.calibration:Calibration",
    "drilldiag.pipeline.diagnoser:GaussianFit": "drilldiag.pipeline.statistics:GaussianFit",
    "drilldiag.pipeline.results:Event": "drilldiag.detection.events:Event",
    "drilldiag.estimation.friction:FrictionCharacteristic": "drilldiag.friction_laws:FrictionCharacteristic",
    "drilldiag.estimation.friction:FrictionModel": "drilldiag.friction_laws:FrictionModel",
}


def to_jsonable(obj: Any) -> Any:
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out: dict[str, Any] = {"__dataclass__": f"{type(obj).__module__}:{type(obj).__qualname__}"}
        for f in dataclasses.fields(obj):
            if f.init:
                out[f.name] = to_jsonable(getattr(obj, f.name))
        return out
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": obj.tolist(), "dtype": str(obj.dtype)}
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, tuple):
        return {"__tuple__": [to_jsonable(v) for v in obj]}
    if isinstance(obj, list):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, float) and not np.isfinite(obj):
        return {"__float__": repr(obj)}
    return obj


def from_jsonable(obj: Any) -> Any:
    if isinstance(obj, list):
        return [from_jsonable(v) for v in obj]
    if not isinstance(obj, dict):
        return obj
    if "__ndarray__" in obj:
        return np.asarray(obj["__ndarray__"], dtype=obj["dtype"])
    if "__tuple__" in obj:
        return tuple(from_jsonable(v) for v in obj["__tuple__"])
    if "__float__" in obj:
        return float(obj["__float__"])
    if "__dataclass__" in obj:
        qualified = MOVED_CLASSES.get(obj["__dataclass__"], obj["__dataclass__"])
        module, _, name = qualified.partition(":")
        if not module.startswith("drilldiag."):
            raise DrilldiagError(f"refusing to rebuild {obj['__dataclass__']!r}: not a drilldiag class")
        cls: Any = importlib.import_module(module)
        for part in name.split("."):
            cls = getattr(cls, part)
        kwargs = {k: from_jsonable(v) for k, v in obj.items() if k != "__dataclass__"}
        return cls(**kwargs)
    return {k: from_jsonable(v) for k, v in obj.items()}


def save_json(obj: Any, path: str | Path) -> None:
    envelope = {"format_version": FORMAT_VERSION, "content": to_jsonable(obj)}
    Path(path).write_text(json.dumps(envelope), encoding="utf-8")


def load_json(path: str | Path) -> Any:
    try:
        saved = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DrilldiagError(f"{path}: not a readable drilldiag file ({exc})") from None
    content = _content(saved, path)
    try:
        return from_jsonable(content)
    except (ValueError, TypeError, AttributeError, ImportError) as exc:
        raise DrilldiagError(f"{path}: not a readable drilldiag file ({exc})") from None


def _content(saved: Any, path: str | Path) -> Any:
    """The saved object of a version 2 envelope, or the whole of a version 1 file."""
    if not (isinstance(saved, dict) and "format_version" in saved):
        return saved
    version = saved["format_version"]
    if version not in READABLE_VERSIONS or "content" not in saved:
        raise DrilldiagError(
            f"{path}: saved in file format version {version!r}, which this drilldiag cannot read "
            f"(it reads versions {', '.join(map(str, READABLE_VERSIONS))}); save it again with this version"
        )
    return saved["content"]


def save_calibration(calibration: Calibration, path: str | Path) -> None:
    """Write a Calibration as JSON (reload with :func:`load_calibration`)."""
    save_json(calibration, path)


def load_calibration(path: str | Path) -> Calibration:
    """Read a Calibration written by :func:`save_calibration` (this version or an older one)."""
    obj = load_json(path)
    if not isinstance(obj, Calibration):
        raise DrilldiagError(f"{path}: not a drilldiag calibration file")
    return obj


def save_diagnosis(diagnosis: Diagnosis, path: str | Path) -> tuple[Path, Path]:
    """Per-sample arrays to PATH.samples.arrow (:mod:`.stored`, read back memory-mapped),
    events/thresholds/settings to PATH.json (PATH without suffix)."""
    base = Path(path)
    table, meta = save_samples(diagnosis, base.with_suffix(SUFFIX)), base.with_suffix(".json")
    save_json(
        {
            "events": list(diagnosis.events),
            "thresholds": diagnosis.thresholds,
            "settings": diagnosis.settings,
            "estimate_columns": list(diagnosis.estimates.columns),
            "statistic_columns": list(diagnosis.statistics.columns),
            "sensor_faults": list(diagnosis.sensor_faults),
            "notes": list(diagnosis.notes),
            "warnings": list(diagnosis.warnings),
        },
        meta,
    )
    return table, meta


def load_diagnosis(path: str | Path) -> Diagnosis:
    """A diagnosis written by :func:`save_diagnosis`: its per-sample arrays memory-mapped from
    PATH.samples.arrow, or read from PATH.parquet as drilldiag wrote them up to this version."""
    base = Path(path)
    meta = load_json(base.with_suffix(".json"))
    old = base.with_suffix(".parquet")
    samples = _parquet_samples(old, meta) if old.is_file() else load_samples(base.with_suffix(SUFFIX))
    return Diagnosis(
        **samples,
        thresholds=meta["thresholds"],
        events=tuple(meta["events"]),
        settings=meta["settings"],
        notes=tuple(meta.get("notes", ())),
        warnings=tuple(meta.get("warnings", ())),
        sensor_faults=tuple(meta.get("sensor_faults", ())),
    )


def _parquet_samples(path: Path, meta: dict) -> dict:
    """The per-sample fields of a Parquet file of an older :func:`save_diagnosis`."""
    try:
        frame = pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise DrilldiagError(f"{path}: not readable ({exc})") from None
    return {
        "time_s": frame["time_s"].to_numpy(dtype=float),
        "estimates": frame[meta["estimate_columns"]].reset_index(drop=True),
        "statistics": frame[meta["statistic_columns"]].reset_index(drop=True),
        "alarm": frame["alarm"].to_numpy(dtype=bool),
        "isolated_type": compact_names(frame["isolated_type"].to_numpy(dtype=str)),
        "position": frame["position"].to_numpy(dtype=int),
        "monitoring": frame["monitoring"].to_numpy(dtype=bool),
        "rig_state": compact_names(frame["rig_state"].to_numpy(dtype=str)),
    }
