"""Per-sample arrays on disk: Arrow IPC files laid out once, filled in place, read back memory-mapped.

A long run's per-sample results (the observer estimates, the GLRT traces, the decisions) are most of
what it holds: 197 B a row of a day at 10 Hz, 340 MB for 48 hours. Here they live in files instead, and
the resident memory holds only the pages being read or written:

* :class:`ColumnFile` is one Arrow IPC file of one record batch, its columns laid out when it is made
  (from one shared buffer of zeros, so that making it holds no column in memory). Its columns are then
  numpy arrays over a memory map of the file, written in place as a run fills them; :meth:`release`
  drops their pages from the process (the data stays in the file). One record batch, so that every
  column is one contiguous buffer that numpy reads without a copy; Arrow IPC rather than Parquet,
  because Parquet's pages are encoded and must be decoded into memory to be read.
* :class:`Scratch` gives a run its full-length working arrays in such files (a temporary folder,
  removed when the run ends), or in memory when it has no folder (small logs, tests).
* :func:`save_samples` writes a :class:`~.results.Diagnosis`'s per-sample arrays to a file that
  :func:`load_samples` maps back (:func:`attached` puts them back into a Diagnosis): the same values,
  bit for bit.

The file is a plain Arrow IPC file (``pyarrow.ipc.open_file`` reads it): booleans are stored as uint8
(Arrow's booleans are bits, which numpy cannot view), names as int8 codes with their categories in the
schema's metadata.
"""

from __future__ import annotations

import json
import mmap
import os
import shutil
import tempfile
from collections.abc import Callable, Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa

from drilldiag.errors import DrilldiagError
from drilldiag.pipeline.results import Diagnosis, compact_names

#: The per-sample results file of a diagnosis: ``RUN.json``'s is ``RUN.samples.arrow``.
SUFFIX = ".samples.arrow"
#: The schema metadata key of what a results file holds beside its columns.
META_KEY = b"drilldiag"
FORMAT = 1

#: A column: its numpy dtype and the shape of each row (``()`` for one value, ``(c,)`` for c values).
Layout = Mapping[str, tuple[np.dtype, tuple[int, ...]]]

_ARROW = {
    np.dtype(float): pa.float64(),
    np.dtype(np.int64): pa.int64(),
    np.dtype(np.int32): pa.int32(),
    np.dtype(np.int8): pa.int8(),
    np.dtype(bool): pa.uint8(),
}
_BOOL = b"bool"


class ColumnFile:
    """An Arrow IPC file of ``n`` rows in one record batch, its columns as numpy arrays over a memory map:
    writable when made by :meth:`create`, read-only when opened by :meth:`open`."""

    def __init__(self, path: Path, mapped: mmap.mmap, columns: dict[str, np.ndarray], meta: dict) -> None:
        self.path = path
        self.columns = columns
        self.meta = meta
        self._map = mapped

    @classmethod
    def create(cls, path: str | Path, n: int, layout: Layout, meta: dict | None = None) -> ColumnFile:
        path = Path(path)
        widths = {name: int(np.prod(shape)) for name, (_, shape) in layout.items()}
        zeros = pa.allocate_buffer(max([8 * n * w for w in widths.values()] + [8]))
        arrays, fields = [], []
        for name, (dtype, shape) in layout.items():
            dtype = np.dtype(dtype)
            kind = _ARROW.get(dtype)
            if kind is None or len(shape) > 1:
                raise DrilldiagError(f"{path}: column {name!r} of {dtype}{shape} cannot be stored")
            array = pa.Array.from_buffers(kind, n * widths[name], [None, zeros])
            if shape:
                array = pa.FixedSizeListArray.from_arrays(array, widths[name])
            arrays.append(array)
            fields.append(pa.field(name, array.type, False, {b"numpy": _BOOL} if dtype.kind == "b" else None))
        schema = pa.schema(fields, metadata={META_KEY: json.dumps({"format": FORMAT, **(meta or {})})})
        with pa.OSFile(str(path), "wb") as sink, pa.ipc.new_file(sink, schema) as writer:
            writer.write_batch(pa.record_batch(arrays, schema=schema))
        return cls._mapped(path, writable=True)

    @classmethod
    def open(cls, path: str | Path) -> ColumnFile:
        """The file's columns, read-only; an error naming the file when it is missing, truncated or not
        a drilldiag results file."""
        path = Path(path)
        if not path.is_file():
            raise DrilldiagError(f"{path}: per-sample results file not found")
        return cls._mapped(path, writable=False)

    @classmethod
    def _mapped(cls, path: Path, writable: bool) -> ColumnFile:
        with open(path, "r+b" if writable else "rb") as f:
            try:
                mapped = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_WRITE if writable else mmap.ACCESS_READ)
            except ValueError as exc:  # an empty file cannot be mapped
                raise DrilldiagError(f"{path}: not a per-sample results file ({exc})") from None
        whole = pa.py_buffer(mapped)
        try:
            reader = pa.ipc.open_file(whole)
            batch = reader.get_batch(0)
            meta = json.loads(reader.schema.metadata[META_KEY])
        except (pa.ArrowException, KeyError, TypeError, ValueError, IndexError) as exc:
            raise DrilldiagError(f"{path}: not a readable per-sample results file ({exc})") from None
        if reader.num_record_batches != 1 or meta.get("format") != FORMAT:
            raise DrilldiagError(f"{path}: not a per-sample results file of format {FORMAT}")
        n, columns = batch.num_rows, {}
        for field, array in zip(batch.schema, batch.columns, strict=True):
            width = 1
            if pa.types.is_fixed_size_list(field.type):
                width, array = field.type.list_size, array.values
            dtype = bool if (field.metadata or {}).get(b"numpy") == _BOOL else array.type.to_pandas_dtype()
            shape = (n, width) if pa.types.is_fixed_size_list(field.type) else (n,)
            if n == 0:  # no buffer to point into
                columns[field.name] = np.empty(shape, dtype)
                continue
            offset = array.buffers()[1].address - whole.address
            columns[field.name] = np.ndarray(shape, dtype, buffer=mapped, offset=offset)
        del reader, batch, whole  # only the arrays hold the map
        return cls(path, mapped, columns, meta)

    def release(self) -> None:
        """Drop the file's pages from this process's resident memory (no-op where the OS cannot): what was
        written stays in the file, what is read again is paged back in."""
        if hasattr(mmap, "MADV_DONTNEED"):
            self._map.madvise(mmap.MADV_DONTNEED)


class Scratch:
    """Full-length working arrays of one run: in files of a temporary folder inside ``folder`` (removed by
    :meth:`close`), or in memory when ``folder`` is None."""

    def __init__(self, folder: str | Path | None = None) -> None:
        self._dir = None if folder is None else Path(tempfile.mkdtemp(prefix=".drilldiag-work-", dir=folder))
        self._files: list[ColumnFile] = []

    def arrays(self, name: str, n: int, layout: Layout) -> dict[str, np.ndarray]:
        """Writable (n, *shape) arrays of ``layout``'s columns, their values not set."""
        if self._dir is None:
            return {c: np.empty((n, *shape), dtype) for c, (dtype, shape) in layout.items()}
        file = ColumnFile.create(self._dir / f"{name}.arrow", n, layout)
        self._files.append(file)
        return file.columns

    def frame(self, name: str, frame: pd.DataFrame) -> pd.DataFrame:
        """``frame`` itself in memory; on disk, a frame of the same columns over a file of them (the
        caller drops ``frame``)."""
        if self._dir is None:
            return frame
        columns = {c: frame[c].to_numpy() for c in frame.columns}
        file = ColumnFile.create(self._dir / f"{name}.arrow", len(frame), layout_of(columns))
        self._files.append(file)
        copy_into(file, columns)
        return pd.DataFrame(file.columns, copy=False)

    def release(self) -> None:
        """Drop the pages of every file from resident memory (:meth:`ColumnFile.release`)."""
        for file in self._files:
            file.release()

    def close(self) -> None:
        self._files.clear()
        if self._dir is not None:
            shutil.rmtree(self._dir, ignore_errors=True)


def layout_of(arrays: Mapping[str, np.ndarray]) -> dict[str, tuple[np.dtype, tuple[int, ...]]]:
    return {name: (a.dtype, a.shape[1:]) for name, a in arrays.items()}


def copy_into(
    file: ColumnFile, arrays: Mapping[str, np.ndarray], release_sources: Callable[[], None] | None = None
) -> None:
    """Each array into its column, one column at a time, its pages released after it; and the pages the
    copy read, by ``release_sources``, when the arrays are themselves mapped from files (a Diagnosis
    whose arrays live in a run's scratch files would otherwise page all of them back in while it is
    saved: 250 MB at the end of a 48-hour log)."""
    for name, a in arrays.items():
        file.columns[name][...] = a
        file.release()
        if release_sources is not None:
            release_sources()


#: The per-sample fields of a :class:`~.results.Diagnosis`, the columns of its results file.
SAMPLE_FIELDS = (
    "time_s",
    "estimates",
    "statistics",
    "alarm",
    "isolated_type",
    "position",
    "monitoring",
    "rig_state",
)
_FRAMES = ("estimates", "statistics")
_NAMES = ("isolated_type", "rig_state")


def save_samples(
    diagnosis: Diagnosis, path: str | Path, release_sources: Callable[[], None] | None = None
) -> Path:
    """Write the per-sample arrays of ``diagnosis`` (:data:`SAMPLE_FIELDS`) to a results file at ``path``
    (an existing one is replaced whole); the file's pages are released as each column is written, and
    the pages read from ``diagnosis``'s own files by ``release_sources`` (:func:`copy_into`)."""
    path = Path(path)
    columns: dict[str, np.ndarray] = {}
    meta: dict = {}
    for name in SAMPLE_FIELDS:
        value = getattr(diagnosis, name)
        if name in _FRAMES:
            meta[name] = [str(c) for c in value.columns]
            columns.update({f"{name}/{c}": value[c].to_numpy() for c in value.columns})
        elif name in _NAMES:
            names = compact_names(value)  # already compact in a Diagnoser's results
            meta[name] = [str(c) for c in names.categories]
            columns[name] = np.asarray(names.codes, dtype=np.int8)
        else:
            columns[name] = np.asarray(value)
    # Made under another name and moved into place whole: a process that has the old file mapped keeps
    # reading it (replacing it in place would cut its pages short), and a failed write leaves no file.
    part = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        file = ColumnFile.create(part, len(diagnosis.time_s), layout_of(columns), meta)
        copy_into(file, columns, release_sources)
        os.replace(part, path)
    finally:
        part.unlink(missing_ok=True)
    return path


def load_samples(path: str | Path) -> dict:
    """The per-sample fields of a results file (:func:`save_samples`), as arrays over its memory map."""
    return mapped_samples(path)[0]


def mapped_samples(path: str | Path) -> tuple[dict, ColumnFile]:
    """:func:`load_samples` and the file they map (whose :meth:`~ColumnFile.release` drops the pages read)."""
    file = ColumnFile.open(path)
    meta, cols = file.meta, file.columns
    try:
        out = {}
        for name in SAMPLE_FIELDS:
            if name in _FRAMES:
                out[name] = pd.DataFrame({c: cols[f"{name}/{c}"] for c in meta[name]}, copy=False)
            elif name in _NAMES:
                out[name] = pd.Categorical.from_codes(cols[name], categories=meta[name])
            else:
                out[name] = cols[name]
    except (KeyError, ValueError) as exc:
        raise DrilldiagError(f"{file.path}: not a diagnosis's per-sample results file ({exc})") from None
    return out, file


def detached(diagnosis: Diagnosis) -> Diagnosis:
    """``diagnosis`` without its per-sample arrays (no row of them): what is kept beside a results file
    that :func:`attached` reads them back from."""
    return replace(
        diagnosis,
        **{
            name: getattr(diagnosis, name).iloc[:0] if name in _FRAMES else getattr(diagnosis, name)[:0]
            for name in SAMPLE_FIELDS
        },
    )


def attached(diagnosis: Diagnosis, path: str | Path) -> Diagnosis:
    """A :func:`detached` diagnosis with its per-sample arrays memory-mapped from ``path`` (an error
    naming the file when it is missing or unreadable)."""
    return replace(diagnosis, **load_samples(path))
