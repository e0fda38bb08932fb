"""What the evaluation view reads: an ``evaluate`` result folder (``tables/*.csv``) or a ``batch`` output
folder (``summary.csv``). Only those named tables are read, never other files of the folder."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pandas as pd

EVALUATE, FLEET = "evaluate", "fleet"
#: The tables of an evaluate result the view draws (tables/<name>.csv).
EVALUATE_TABLES = ("detection", "delays", "false_alarms", "roc")
FLEET_SUMMARY = "summary.csv"


class SourceError(ValueError):
    """The folder is neither an evaluate result nor a batch output; the message says what is missing."""


@dataclass(frozen=True)
class EvaluationSource:
    kind: str  # EVALUATE or FLEET
    folder: Path
    tables: dict[str, pd.DataFrame]

    @property
    def variants(self) -> list[str]:
        """Detection variants with incident results, base ones first as the tables order them."""
        if self.kind != EVALUATE:
            return []
        return list(dict.fromkeys(self.tables["detection"]["variant"]))

    @property
    def detectors(self) -> list[str]:
        if self.kind != EVALUATE:
            return []
        return list(dict.fromkeys(self.tables["false_alarms"]["detector"].dropna()))


def _read(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()
    except (OSError, ValueError) as exc:
        raise SourceError(f"{path}: not a readable table ({exc})") from None


def load_source(folder: str | Path) -> EvaluationSource:
    """The tables of ``folder``: an evaluate result (``tables/``) or a batch output (``summary.csv``)."""
    folder = Path(str(folder).strip()).expanduser()
    if not folder.is_dir():
        raise SourceError(f"{folder}: no such folder")
    if (folder / FLEET_SUMMARY).is_file():
        return EvaluationSource(FLEET, folder, {"summary": _read(folder / FLEET_SUMMARY)})
    tables = folder / "tables"
    missing = [n for n in EVALUATE_TABLES if not (tables / f"{n}.csv").is_file()]
    if missing:
        raise SourceError(
            f"{folder}: neither a batch output ({FLEET_SUMMARY}) nor an evaluate result "
            f"(tables/{', tables/'.join(m + '.csv' for m in missing)} missing)"
        )
    return EvaluationSource(EVALUATE, folder, {n: _read(tables / f"{n}.csv") for n in EVALUATE_TABLES})
