"""Saving and reloading calibrations (JSON) and diagnoses (Parquet + JSON) for later sessions.

Dataclasses are written as {"__dataclass__": "module:Class", field: value, ...}, numpy arrays as
{"__ndarray__": nested list, "dtype": ...}, tuples as {"__tuple__": [...]}. Only classes inside the
``drilldiag`` package are rebuilt, so a calibration file cannot import arbitrary code.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from drilldiag.errors import DrilldiagError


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
        module, _, name = obj["__dataclass__"].partition(":")
        if not module.startswith("drilldiag."):
            raise DrilldiagError(f"refusing to rebuild {obj['__dataclass__']!r}: not a drilldiag class")
        cls: Any = importlib.import_module(module)
        for part in name.split("."):
            cls = getattr(cls, part)
        kwargs = {k: from_jsonable(v) for k, v in obj.items() if k != "__dataclass__"}
        return cls(**kwargs)
    return {k: from_jsonable(v) for k, v in obj.items()}


def save_json(obj: Any, path: str | Path) -> None:
    Path(path).write_text(json.dumps(to_jsonable(obj)), encoding="utf-8")


def load_json(path: str | Path) -> Any:
    try:
        return from_jsonable(json.loads(Path(path).read_text(encoding="utf-8")))
    except (OSError, ValueError, TypeError, AttributeError, ImportError) as exc:
        raise DrilldiagError(f"{path}: not a readable drilldiag file ({exc})") from None


def save_calibration(calibration: Any, path: str | Path) -> None:
    """Write a Calibration as JSON (reload with :func:`load_calibration`)."""
    save_json(calibration, path)


def load_calibration(path: str | Path) -> Any:
    from drilldiag.pipeline.diagnoser import Calibration

    obj = load_json(path)
    if not isinstance(obj, Calibration):
        raise DrilldiagError(f"{path}: not a drilldiag calibration file")
    return obj


def save_diagnosis(diagnosis: Any, path: str | Path) -> tuple[Path, Path]:
    """Per-sample arrays to PATH.parquet, events/thresholds/settings to PATH.json (PATH without suffix)."""
    import pandas as pd

    base = Path(path)
    frame = pd.concat(
        [
            pd.DataFrame({"time_s": diagnosis.time_s}),
            diagnosis.estimates.drop(columns=["time_s"], errors="ignore"),
            diagnosis.statistics,
            pd.DataFrame(
                {
                    "alarm": diagnosis.alarm,
                    "isolated_type": diagnosis.isolated_type.astype(str),
                    "position": diagnosis.position,
                    "monitoring": diagnosis.monitoring,
                    "rig_state": diagnosis.rig_state.astype(str),
                }
            ),
        ],
        axis=1,
    )
    table, meta = base.with_suffix(".parquet"), base.with_suffix(".json")
    frame.to_parquet(table, index=False)
    save_json(
        {
            "events": list(diagnosis.events),
            "thresholds": diagnosis.thresholds,
            "settings": diagnosis.settings,
            "estimate_columns": list(diagnosis.estimates.columns),
            "statistic_columns": list(diagnosis.statistics.columns),
        },
        meta,
    )
    return table, meta


def load_diagnosis(path: str | Path) -> Any:
    import pandas as pd

    from drilldiag.pipeline.results import Diagnosis

    base = Path(path)
    meta = load_json(base.with_suffix(".json"))
    try:
        frame = pd.read_parquet(base.with_suffix(".parquet"))
    except (OSError, ValueError) as exc:
        raise DrilldiagError(f"{base.with_suffix('.parquet')}: not readable ({exc})") from None
    return Diagnosis(
        time_s=frame["time_s"].to_numpy(dtype=float),
        estimates=frame[meta["estimate_columns"]].reset_index(drop=True),
        statistics=frame[meta["statistic_columns"]].reset_index(drop=True),
        thresholds=meta["thresholds"],
        alarm=frame["alarm"].to_numpy(dtype=bool),
        isolated_type=frame["isolated_type"].to_numpy(dtype=str),
        position=frame["position"].to_numpy(dtype=int),
        monitoring=frame["monitoring"].to_numpy(dtype=bool),
        rig_state=frame["rig_state"].to_numpy(dtype=str),
        events=tuple(meta["events"]),
        settings=meta["settings"],
    )
