"""How much one request, one server and one user may take: the upload size (checked from the
Content-Length before a byte of the body is read), and the number of diagnoses running at once.

An upload travels as base64 inside the JSON of a Dash callback, so the body limit is the file limit
times 4/3 plus room for the rest of the callback's JSON. Dash reads a body within the limit whole and
parses it (about twice its size in memory while the request lasts), so large bodies are read one at a
time: the memory an upload can take is bounded by the limit, not by the limit times the threads.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from flask import Flask, Response, g, request

from drilldiag.errors import DrilldiagError

from .cachedir import PRIVATE_FILE_MODE, private_dir

try:
    import fcntl
except ImportError:  # Windows has no fcntl: msvcrt's byte-range lock holds a slot instead
    fcntl = None
    import msvcrt

MEGABYTE = 1024 * 1024
#: Room for the callback's other inputs and state beside the base64 file.
CALLBACK_JSON_ROOM_BYTES = MEGABYTE
#: Bodies over this size (uploads, in practice) are read one at a time; a second one waits this long.
LARGE_BODY_BYTES = MEGABYTE
LARGE_BODY_WAIT_S = 120.0
LARGE_BODIES = "drilldiag.large_bodies"


@dataclass(frozen=True)
class ServerLimits:
    """max_upload_mb: largest log file a browser may upload. diagnoses_per_server, per_session: how
    many diagnoses run at once in all, and for one user (or client address). abandoned_after_s: a
    diagnosis whose page has not asked for its progress for this long is stopped."""

    max_upload_mb: float = 200
    diagnoses_per_server: int = 2
    diagnoses_per_session: int = 1
    abandoned_after_s: float = 30

    def __post_init__(self) -> None:
        if not self.max_upload_mb > 0:
            raise DrilldiagError(f"--max-upload-mb must be positive, got {self.max_upload_mb:g}")
        for name in ("diagnoses_per_server", "diagnoses_per_session"):
            if getattr(self, name) < 1:
                raise DrilldiagError(f"{name} must be at least 1, got {getattr(self, name)}")

    @property
    def max_upload_bytes(self) -> int:
        return int(self.max_upload_mb * MEGABYTE)

    @property
    def max_body_bytes(self) -> int:
        return math.ceil(self.max_upload_bytes * 4 / 3) + CALLBACK_JSON_ROOM_BYTES


def refuse_large_bodies(server: Flask, max_body_bytes: int) -> None:
    """413 for a request whose declared body is over the limit, before the body is read (Flask's
    MAX_CONTENT_LENGTH stops a body without a Content-Length, chunked, as it is read); large bodies
    within the limit one at a time (503 when one waited LARGE_BODY_WAIT_S in vain)."""
    server.config["MAX_CONTENT_LENGTH"] = max_body_bytes
    reading = server.extensions[LARGE_BODIES] = threading.BoundedSemaphore(1)

    @server.before_request
    def refuse() -> Response | None:
        declared = request.content_length
        if declared is not None and declared > max_body_bytes:
            return Response(
                f"The upload is too large: {declared / MEGABYTE:.1f} MB for a limit of "
                f"{max_body_bytes / MEGABYTE:.1f} MB of request body.\n",
                413,
                {"Connection": "close"},
                mimetype="text/plain",
            )
        if declared is not None and declared > LARGE_BODY_BYTES:
            if not reading.acquire(timeout=LARGE_BODY_WAIT_S):
                return Response(
                    "The server is receiving another large upload; try again in a minute.\n",
                    503,
                    mimetype="text/plain",
                )
            g.holds_large_body = True
        return None

    @server.teardown_request
    def release(_exc) -> None:
        if g.pop("holds_large_body", False):
            reading.release()


def _diagnoses(n: int) -> str:
    return f"{n} diagnosis" if n == 1 else f"{n} diagnoses"


class ServerBusyError(DrilldiagError):
    """No diagnosis slot free: the page says so and the user tries again."""


class DiagnosisSlots:
    """Slots for running diagnoses, shared by the server and its background-job processes: one lock
    file per slot in ``folder``, held with flock while a diagnosis runs (on Windows, which has no fcntl,
    with msvcrt's lock of the file's first byte). The operating system frees a slot when its process
    ends however it ends (a cancelled job is killed outright), so none ever leaks."""

    def __init__(self, folder: Path, per_server: int, per_session: int) -> None:
        self.folder = private_dir(folder)
        self.per_server = per_server
        self.per_session = per_session

    @contextlib.contextmanager
    def hold(self, session: str) -> Iterator[None]:
        """A server slot and one of ``session``'s while the block runs; ServerBusyError when none is free."""
        who = hashlib.sha256(session.encode()).hexdigest()[:16]
        with (
            self._take(
                f"session-{who}",
                self.per_session,
                f"You already have {_diagnoses(self.per_session)} running (the limit for one user); wait "
                "for it to finish or cancel it, then try again.",
            ),
            self._take(
                "server",
                self.per_server,
                f"The server is busy: {_diagnoses(self.per_server)} running (its limit). Try again "
                "in a minute.",
            ),
        ):
            yield

    @contextlib.contextmanager
    def _take(self, name: str, slots: int, busy: str) -> Iterator[None]:
        for slot in range(slots):
            fd = os.open(self.folder / f"{name}-{slot}.lock", os.O_RDWR | os.O_CREAT, PRIVATE_FILE_MODE)
            if not _lock(fd):
                os.close(fd)
                continue
            try:
                yield
            finally:
                _unlock(fd)
            return
        raise ServerBusyError(busy)


def _lock(fd: int) -> bool:
    """Take the slot file's lock without waiting; False when another process holds it."""
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True
    try:
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
    except OSError:  # msvcrt names no finer error for a byte another process has locked
        return False
    return True


def _unlock(fd: int) -> None:
    """Release the slot: closing the only descriptor frees a flock; msvcrt wants the byte unlocked first."""
    try:
        if fcntl is None:
            msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
    finally:
        os.close(fd)
