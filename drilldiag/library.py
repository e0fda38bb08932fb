"""A folder of the user's logs and their optional sidecars (the dashboard's library, ``drilldiag batch``).

Every log file under the folder (sub-folders included) is an entry; its sidecars are found by name, each
optional, nearest first:

- the well: ``NAME.well.toml`` beside the log, else ``well.toml`` in the log's folder, else the bundled
  flow loop (``well_source`` says which);
- the channel mapping: ``NAME.mapping.toml``, else the folder's ``mapping.toml``, else none;
- the truth file: ``NAME.truth.json`` (its ``calibration`` is the default H0 interval; its incidents are
  the reference that evaluation scores against).

Only names are resolved here; the files are parsed by :func:`drilldiag.well.load_well`,
:func:`drilldiag.logs.mapping.load_mapping` and :func:`read_truth`, each naming the file in its error.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from drilldiag.errors import LogError

LOG_SUFFIXES = (".csv", ".parquet", ".las", ".xml")
SIDECAR_SUFFIXES = (".well.toml", ".mapping.toml", ".truth.json", ".scenario.toml")
FOLDER_WELL = "well.toml"
FOLDER_MAPPING = "mapping.toml"


@dataclass(frozen=True)
class LibraryEntry:
    """One log of a library and the sidecars that apply to it (None where there is none)."""

    log: Path
    well: Path | None
    well_source: str  # "NAME.well.toml", "folder well.toml" or "bundled flow loop"
    mapping: Path | None
    truth: Path | None

    @property
    def name(self) -> str:
        """The log's file name without its extension (the name its sidecars start with)."""
        return self.log.stem


def is_log_file(path: Path) -> bool:
    """A file with a log extension that is not itself a sidecar (``x.mapping.toml`` is never a log)."""
    name = path.name.lower()
    return (
        path.is_file()
        and not name.startswith(".")
        and name.endswith(LOG_SUFFIXES)
        and not name.endswith(SIDECAR_SUFFIXES)
    )


def sidecars(log: Path) -> LibraryEntry:
    """The sidecars of one log file, nearest first (see the module docstring)."""
    log = Path(log)
    stem = log.with_suffix("")
    own_well = stem.with_name(stem.name + ".well.toml")
    folder_well = log.parent / FOLDER_WELL
    if own_well.is_file():
        well, source = own_well, own_well.name
    elif folder_well.is_file():
        well, source = folder_well, f"folder {FOLDER_WELL}"
    else:
        well, source = None, "bundled flow loop"
    own_mapping = stem.with_name(stem.name + ".mapping.toml")
    folder_mapping = log.parent / FOLDER_MAPPING
    mapping = own_mapping if own_mapping.is_file() else folder_mapping if folder_mapping.is_file() else None
    truth = stem.with_name(stem.name + ".truth.json")
    return LibraryEntry(log, well, source, mapping, truth if truth.is_file() else None)


def scan_library(root: str | Path) -> list[LibraryEntry]:
    """Every log file under ``root`` (sub-folders included), sorted by path, with its sidecars."""
    root = Path(root)
    if not root.is_dir():
        raise LogError(f"library folder {root} does not exist or is not a folder")
    return [sidecars(p) for p in sorted(root.rglob("*")) if is_log_file(p)]


def read_truth(path: str | Path) -> dict[str, Any]:
    """A truth file (docs/contracts.md §2) as a dict; a malformed one is a LogError naming the file."""
    path = Path(path)
    try:
        truth = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise LogError(f"truth file {path}: not readable JSON ({exc})") from None
    if not isinstance(truth, dict):
        raise LogError(f"truth file {path}: expected a JSON object with 'calibration' and 'incidents'")
    return truth


def truth_calibration(path: str | Path) -> tuple[float, float] | None:
    """The truth file's ``calibration`` interval [start_s, end_s], None when it has none."""
    truth = read_truth(path)
    if "calibration" not in truth:
        return None
    try:
        start, end = (float(v) for v in truth["calibration"])
    except (TypeError, ValueError):
        raise LogError(
            f"truth file {path}: key 'calibration' must be [start_s, end_s], got {truth['calibration']!r}"
        ) from None
    if not end > start:
        raise LogError(f"truth file {path}: key 'calibration' ends before it starts: {[start, end]}")
    return start, end
