"""Disk caches whose pickles are signed: a diskcache ``Disk`` that puts an HMAC-SHA256 tag (the
installation's key, cachedir.signing_key) in front of every pickle it writes and verifies it before
unpickling, for the engine's results and uploads and for Dash's background-callback jobs.

Why sign rather than store JSON/Parquet: the cached values are the core's frozen dataclasses (a
Diagnosis with its DataFrames) and Dash's own job records, which Dash pickles through the same cache;
a JSON codec would cover ours and not Dash's. Signing covers both with one small class, and an entry
planted by anyone without the key (another account, a restored backup, a copied folder) is refused
before ``pickle`` sees a byte of it.
"""

from __future__ import annotations

import contextlib
import hashlib
import hmac
import io
import os
import pickle
import sqlite3
from pathlib import Path

import diskcache
from diskcache.core import MODE_PICKLE, UNKNOWN

from drilldiag.errors import DrilldiagError

from .cachedir import PRIVATE_DIR_MODE, PRIVATE_FILE_MODE, private_dir, signing_key

TAG_BYTES = hashlib.sha256().digest_size
INT64 = range(-(2**63), 2**63)


class UnsignedEntryError(DrilldiagError):
    """A cache entry not written with this installation's key: refused, never unpickled."""


class SignedDisk(diskcache.Disk):
    """diskcache's Disk with signed pickles (keys and values); raw strings, bytes and numbers, which
    diskcache stores without pickle, pass through unchanged. Subclassed per key by :func:`signed_disk`
    (diskcache stores its Disk settings in the database, so the key must not be one of them)."""

    key: bytes = b""

    def _seal(self, data: bytes) -> bytes:
        return hmac.new(self.key, data, hashlib.sha256).digest() + data

    def _unseal(self, sealed: bytes) -> bytes:
        tag, data = sealed[:TAG_BYTES], sealed[TAG_BYTES:]
        if not hmac.compare_digest(tag, hmac.new(self.key, data, hashlib.sha256).digest()):
            raise UnsignedEntryError(
                f"{self._directory}: a cache entry is not signed with this installation's key and was "
                "refused (delete the cache folder if it was copied from elsewhere)"
            )
        return data

    def put(self, key):
        db_key, raw = super().put(key)
        return (db_key, raw) if raw else (sqlite3.Binary(self._seal(bytes(db_key))), False)

    def get(self, key, raw):
        return super().get(key, raw) if raw else pickle.loads(self._unseal(bytes(key)))

    def store(self, value, read, key=UNKNOWN):
        kind = type(value)
        if read or kind in (str, bytes, float) or (kind is int and value in INT64):
            size, mode, filename, db_value = super().store(value, read, key=key)
            if filename:
                os.chmod(os.path.join(self._directory, filename), PRIVATE_FILE_MODE)
            return size, mode, filename, db_value
        sealed = self._seal(pickle.dumps(value, protocol=self.pickle_protocol))
        if len(sealed) < self.min_file_size:
            return 0, MODE_PICKLE, None, sqlite3.Binary(sealed)
        filename, full_path = self.filename(key, value)
        self._write(full_path, io.BytesIO(sealed), "xb")
        os.chmod(full_path, PRIVATE_FILE_MODE)
        return len(sealed), MODE_PICKLE, filename, None

    def _write(self, full_path, iterator, mode, encoding=None):
        # diskcache makes its two levels of sub-folders with the umask's mode; these are owner-only
        # (os.makedirs would give only the last level the mode asked for).
        first = os.path.dirname(os.path.dirname(full_path))
        for folder in (first, os.path.dirname(full_path)):
            with contextlib.suppress(FileExistsError):
                os.mkdir(folder, PRIVATE_DIR_MODE)
        return super()._write(full_path, iterator, mode, encoding)

    def fetch(self, mode, filename, value, read):
        if mode != MODE_PICKLE:
            return super().fetch(mode, filename, value, read)
        if value is None:
            with open(os.path.join(self._directory, filename), "rb") as reader:
                value = reader.read()
        return pickle.loads(self._unseal(bytes(value)))


def signed_disk(key: bytes) -> type[SignedDisk]:
    return type("KeyedSignedDisk", (SignedDisk,), {"key": key})


def private_cache(root: Path, name: str) -> diskcache.Cache:
    """The signed cache ``root``/``name``: owner-only folder and database, pickles signed with the key
    kept in ``root``."""
    root = private_dir(root)
    folder = private_dir(root / name)
    cache = diskcache.Cache(str(folder), disk=signed_disk(signing_key(root)))
    for database in Path(folder).glob("cache.db*"):
        database.chmod(PRIVATE_FILE_MODE)
    return cache
