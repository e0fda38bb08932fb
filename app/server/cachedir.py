"""The dashboard's private folder: cached diagnoses, uploads, background jobs and the signing key.

One per user (the platform's user cache directory, e.g. ~/.cache/drilldiag on Linux), owner-only
(0700 folders, 0600 files), never a fixed path in /tmp that another account could create first or
read. A folder given with --cache-dir is created the same way and refused when others can write to it.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

import platformdirs

from drilldiag.errors import DrilldiagError

KEY_FILE = "signing.key"
KEY_BYTES = 32
PRIVATE_DIR_MODE = 0o700
PRIVATE_FILE_MODE = 0o600


def default_cache_dir() -> Path:
    return Path(platformdirs.user_cache_dir("drilldiag")) / "dashboard"


def private_dir(path: Path) -> Path:
    """``path`` (and its sub-folders to come) as an owner-only folder: created 0700, tightened to 0700
    when it exists and is ours, refused when it belongs to someone else."""
    path = Path(path)
    try:
        path.mkdir(mode=PRIVATE_DIR_MODE, parents=True, exist_ok=True)
        info = path.stat()
        if not stat.S_ISDIR(info.st_mode):
            raise DrilldiagError(f"cache folder {path} is not a folder")
        if hasattr(os, "getuid") and info.st_uid != os.getuid():
            raise DrilldiagError(
                f"cache folder {path} belongs to another user (uid {info.st_uid}); choose another "
                "with --cache-dir"
            )
        path.chmod(PRIVATE_DIR_MODE)
    except OSError as exc:
        raise DrilldiagError(f"cache folder {path}: {exc.strerror or exc}") from None
    return path


def signing_key(folder: Path) -> bytes:
    """The installation's HMAC key in ``folder``/signing.key (created 0600 on first use): only what was
    written with it is ever unpickled (signed_disk.py)."""
    path = Path(folder) / KEY_FILE
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, PRIVATE_FILE_MODE)
    except FileExistsError:
        info = path.stat()
        if info.st_mode & 0o077:
            raise DrilldiagError(
                f"{path}: the cache's signing key is readable by other users (mode "
                f"{stat.S_IMODE(info.st_mode):o}); delete the cache folder so that a new key is made"
            ) from None
        key = path.read_bytes()
        if len(key) != KEY_BYTES:
            raise DrilldiagError(
                f"{path}: not a signing key ({len(key)} bytes, expected {KEY_BYTES}); delete it and "
                "the cache folder's contents"
            ) from None
        return key
    key = secrets.token_bytes(KEY_BYTES)
    with os.fdopen(fd, "wb") as out:
        out.write(key)
    return key
