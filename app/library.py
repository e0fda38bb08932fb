"""The user's log library (``drilldiag app --library DIR``) as the page sees it.

The browser only ever holds ids: ``library:`` and a path relative to the library folder, checked to
stay inside it, so a crafted id cannot reach any other file. Sidecars are resolved by
:func:`drilldiag.library.sidecars` (NAME.well.toml, else the folder's well.toml, else the bundled loop;
NAME.mapping.toml, else the folder's mapping.toml; NAME.truth.json).
"""

from __future__ import annotations

from pathlib import Path

from drilldiag.errors import LogError
from drilldiag.library import (
    FOLDER_MAPPING,
    FOLDER_WELL,
    LibraryEntry,
    is_log_file,
    scan_library,
    sidecars,
)

LIBRARY_PREFIX = "library:"


class Library:
    """A folder of logs with their sidecars; an empty library when there is no folder."""

    def __init__(self, root: str | Path | None) -> None:
        self.root = Path(root).resolve() if root else None

    def entries(self) -> list[LibraryEntry]:
        return scan_library(self.root) if self.root else []

    def file_id(self, path: Path) -> str:
        """The id of a file inside the library (a log, a well or a mapping)."""
        return LIBRARY_PREFIX + Path(path).resolve().relative_to(self.root).as_posix()

    def label(self, path: Path) -> str:
        return Path(path).resolve().relative_to(self.root).as_posix()

    def path(self, file_id: str) -> Path:
        """The file of an id; a LogError when it is not a file inside the library."""
        relative = file_id[len(LIBRARY_PREFIX) :]
        if self.root is None:
            raise LogError(f"'{relative}' is not in a library: the server was started without --library")
        path = (self.root / relative).resolve()
        if not path.is_relative_to(self.root) or not path.is_file():
            raise LogError(f"there is no file '{relative}' in the library {self.root}")
        return path

    def entry(self, log_id: str) -> LibraryEntry:
        path = self.path(log_id)
        if not is_log_file(path):
            raise LogError(f"'{self.label(path)}' in the library is not a log file")
        return sidecars(path)

    def wells(self) -> list[Path]:
        """Every well file of the library: NAME.well.toml and each folder's well.toml."""
        return self._files(lambda name: name.endswith(".well.toml") or name == FOLDER_WELL)

    def mappings(self) -> list[Path]:
        return self._files(lambda name: name.endswith(".mapping.toml") or name == FOLDER_MAPPING)

    def _files(self, wanted) -> list[Path]:
        if self.root is None:
            return []
        return sorted(p for p in self.root.rglob("*.toml") if p.is_file() and wanted(p.name.lower()))
