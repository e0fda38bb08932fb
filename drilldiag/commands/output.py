"""Output files of the commands, checked before the work that fills them: a path into a missing folder,
onto a folder or into a read-only folder is an error at once, not a traceback after a long run."""

from __future__ import annotations

import os
from pathlib import Path

from drilldiag.errors import ConfigError, DrilldiagError


def output_path(path: str | Path, option: str) -> Path:
    """``path`` as a file the command can write: its folder exists and is writable, it is no folder."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ConfigError(f"{option} {path}: is a folder; give a file name inside it")
    if not folder.is_dir():
        raise ConfigError(f"{option} {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise ConfigError(f"{option} {path}: the folder {folder} is not writable")
    return path


def write_text(path: Path, text: str, option: str) -> None:
    """Write ``text``; a failure (disk full, the folder removed meanwhile) is a plain error."""
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise DrilldiagError(f"{option} {path}: cannot write ({exc.strerror or exc})") from None
