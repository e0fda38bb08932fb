"""Follow a growing text file like ``tail -f``: complete new lines only, a truncation or a replacement
noticed and said.

A partial last line (a writer caught between two ``write`` calls) waits in the follower until its newline
arrives. A file that got shorter than what was read (truncated, rewritten) or whose inode changed
(replaced, rotated) is read again from its start; :attr:`FollowedLines.restarted` then says why, so that
the caller starts over instead of gluing two files together.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from drilldiag.errors import LogError

#: Most bytes read in one call: a long existing file is caught up in slices, so a caller stays responsive.
READ_LIMIT_BYTES = 4 << 20


@dataclass(frozen=True)
class FollowedLines:
    """What one :meth:`FileFollower.read` found: complete lines (without their line break) and, when the
    file was truncated or replaced since the last read, the reason (``""`` otherwise)."""

    lines: tuple[str, ...]
    restarted: str = ""


class FileFollower:
    """Reads the complete lines appended to ``path`` since the last :meth:`read`."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._identity: tuple[int, int] | None = None
        self._offset = 0
        self._partial = b""

    def read(self) -> FollowedLines:
        """New complete lines; a missing file (not yet created, or between a removal and its
        replacement) gives none."""
        try:
            stat = os.stat(self.path)
        except FileNotFoundError:
            return FollowedLines(())
        except OSError as exc:
            raise LogError(f"{self.path}: cannot read the file ({exc.strerror or exc})") from None
        restarted = self._restart_reason(stat)
        if restarted:
            self._offset, self._partial = 0, b""
        self._identity = (stat.st_dev, stat.st_ino)
        if stat.st_size == self._offset:
            return FollowedLines((), restarted)
        try:
            with open(self.path, "rb") as handle:
                handle.seek(self._offset)
                data = handle.read(READ_LIMIT_BYTES)
        except OSError as exc:
            raise LogError(f"{self.path}: cannot read the file ({exc.strerror or exc})") from None
        self._offset += len(data)
        *complete, self._partial = (self._partial + data).split(b"\n")
        lines = tuple(line.rstrip(b"\r").decode("utf-8", errors="replace") for line in complete)
        return FollowedLines(lines, restarted)

    def _restart_reason(self, stat: os.stat_result) -> str:
        if self._identity is None:
            return ""
        if (stat.st_dev, stat.st_ino) != self._identity:
            return f"{self.path} was replaced by another file"
        if stat.st_size < self._offset:
            return f"{self.path} was truncated ({stat.st_size} bytes, {self._offset} had been read)"
        return ""
