"""The one seam between the dashboard and the drilldiag core: read logs, run diagnoses, cache results.

Only ids and settings travel to the browser; the logs and diagnoses stay here, in a signed
``diskcache`` (app/server/signed_disk.py) under the owner-only ``cache_dir``, keyed by a hash of the
log's bytes, the calibration interval, the settings, the well and mapping files' contents and the core's
code, so every worker process (and the background-callback processes) shares them and two sessions never
mix: a session only ever holds the keys of what it asked for.

Logs come from the bundled cases, the user's library (:mod:`.library`) or uploads. Each log is read and
diagnosed with its own well and mapping: by default its sidecars (a bundled case or an upload: the
bundled flow loop, no mapping), or any well or mapping of the library or uploaded, chosen in the page.

``DrilldiagCore`` is the real core; tests hand :class:`Engine` a stand-in with the same methods. The
callbacks reach the core only through :class:`Engine`. Every diagnosis it runs or serves is recorded in
the review log (:class:`drilldiag.reviews.ReviewStore`), where the review view's labels are kept.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
import time
import weakref
from collections import OrderedDict
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

import drilldiag
from drilldiag.errors import CalibrationError, ConfigError, DrilldiagError, LogError
from drilldiag.library import read_truth, truth_calibration
from drilldiag.logs.log import Log
from drilldiag.logs.mapping import Mapping, load_mapping
from drilldiag.pipeline.auto_interval import choose_calibration_interval
from drilldiag.pipeline.calibration import Calibration, check_calibration_interval, check_windows_fit
from drilldiag.pipeline.results import Diagnosis
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.stored import SUFFIX, attached, detached, save_samples
from drilldiag.reviews import DiagnosisRecord, EventReview, ReviewStore, content_hash, diagnosis_record
from drilldiag.well import WellConfig, load_well

from .library import LIBRARY_PREFIX, Library
from .server.limits import DiagnosisSlots, ServerLimits
from .server.signed_disk import private_cache

UPLOAD_PREFIX = "upload:"
#: Ids of wells and mappings that are not library files: the bundled loop, no mapping, uploaded TOML.
BUNDLED_WELL = "bundled"
NO_MAPPING = "none"
WELL_UPLOAD_PREFIX = "well-upload:"
MAPPING_UPLOAD_PREFIX = "mapping-upload:"
LOG_SUFFIXES = (".csv", ".parquet", ".las", ".xml")
MEMORY_ITEMS = 6
MIN_FIT_SAMPLES = 20
#: Age [s] beyond which a per-sample results file whose run the disk cache no longer holds is removed: a
#: run's file is written seconds before its cache entry, and no run takes an hour between the two.
ORPHAN_SAMPLES_AGE_S = 3600.0
#: Live sessions one process keeps (the oldest is dropped beyond it): each holds a replay's stream.
LIVE_SESSIONS = 16
#: Decimals of the automatic calibration interval's ends shown in the page's fields [s].
INTERVAL_DECIMALS = 3
#: How often a running diagnosis reports its progress [s].
PROGRESS_PERIOD_S = 0.5


class Core(Protocol):
    """What the dashboard needs from drilldiag."""

    def read_log(self, source: Path | bytes, name: str, well: WellConfig, mapping: Mapping | None) -> Log: ...

    def diagnose(
        self,
        log: Log,
        interval_s: tuple[float, float],
        settings: DiagnoserSettings,
        well: WellConfig,
        progress: Callable[[float, str], None] | None = None,
    ) -> tuple[Diagnosis, Calibration]:
        """The diagnosis and its Calibration (figures draw its ``h0_band``, the report shows its fits);
        ``progress(fraction, stage)`` is told how far the run after calibration has gone (the core's
        hook, drilldiag.pipeline.progress)."""
        ...

    def fit_weibull(self, g: np.ndarray) -> Any:
        """An object with scale α, shape β, threshold(p) and sf(h) (eq. 23-25)."""
        ...

    def probability_plot(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sorted positive g and their plotting positions on the Weibull scale, ln(−ln(1 − F))."""
        ...

    def false_alarm_rates(
        self, p_fa: float, sample_rate_hz: float, window: int, g_h0: np.ndarray, h: float
    ) -> tuple[float, float | None]: ...

    def empirical_exceedance(self, g: np.ndarray, h: float) -> float: ...

    def calibrate(
        self, log: Log, interval_s: tuple[float, float], settings: DiagnoserSettings, well: WellConfig
    ) -> Any:
        """The calibration of ``log`` on the H0 interval (for live replays), in a form that pickles."""
        ...

    def follow(
        self, path: Path, well: WellConfig, mapping: Mapping | None, interval_s: tuple[float, float]
    ) -> Any:
        """A live source (drilldiag.live.replay.FollowedFile) reading a CSV log as it is written,
        calibrating once the log has passed ``interval_s``."""
        ...

    def replay(self, log: Log, calibration: Any, well: WellConfig) -> Any:
        """A live source (drilldiag.live.replay.LogReplay) replaying ``log`` through the incremental
        diagnosis."""
        ...


#: Key of Diagnosis.settings under which the real core passes the calibration's warnings to the page.


class DrilldiagCore:
    """The real core: drilldiag.logs.read_log, Diagnoser, and drilldiag.detection.thresholds."""

    def read_log(self, source: Path | bytes, name: str, well: WellConfig, mapping: Mapping | None) -> Log:
        from drilldiag.logs import read_log

        return read_log(source, mapping=mapping, well=well, name=name)

    def diagnose(
        self,
        log: Log,
        interval_s: tuple[float, float],
        settings: DiagnoserSettings,
        well: WellConfig,
        progress: Callable[[float, str], None] | None = None,
    ) -> tuple[Diagnosis, Calibration]:
        from drilldiag.pipeline.diagnoser import Diagnoser

        diagnoser = Diagnoser(well, settings)
        calibration = diagnoser.calibrate(log, interval_s)
        return diagnoser.run(log, calibration, progress), calibration

    def fit_weibull(self, g: np.ndarray) -> Any:
        from drilldiag.detection.thresholds import fit_weibull

        return fit_weibull(g)

    def probability_plot(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sorted g (the core gives ln g; the plot's log axis wants g) and the core's ln(−ln(1−F))."""
        from drilldiag.detection.thresholds import probability_plot

        plot = probability_plot(g)
        return np.exp(plot.x), plot.y

    def false_alarm_rates(
        self, p_fa: float, sample_rate_hz: float, window: int, g_h0: np.ndarray, h: float
    ) -> tuple[float, float | None]:
        """(paper's per-window rate, cluster-corrected rate with the extremal index of g under H0)."""
        from drilldiag.detection.thresholds import extremal_index, false_alarms_per_hour

        theta = extremal_index(g_h0, h, run_length=window)
        rate = false_alarms_per_hour(p_fa, sample_rate_hz, window, None if np.isnan(theta) else theta)
        return float(rate.per_window), None if rate.clustered is None else float(rate.clustered)

    def empirical_exceedance(self, g: np.ndarray, h: float) -> float:
        from drilldiag.detection.thresholds import empirical_exceedance

        return float(empirical_exceedance(g, h))

    def calibrate(
        self, log: Log, interval_s: tuple[float, float], settings: DiagnoserSettings, well: WellConfig
    ) -> Any:
        """The Calibration as its saved JSON text (drilldiag.pipeline.serialize): the disk cache pickles,
        and a Calibration holds friction laws that do not pickle."""
        from drilldiag.pipeline.diagnoser import Diagnoser
        from drilldiag.pipeline.serialize import to_jsonable

        return json.dumps(to_jsonable(Diagnoser(well, settings).calibrate(log, interval_s)))

    def follow(
        self, path: Path, well: WellConfig, mapping: Mapping | None, interval_s: tuple[float, float]
    ) -> Any:
        from drilldiag.live.incremental import LogMonitor
        from drilldiag.live.replay import FollowedFile
        from drilldiag.pipeline.diagnoser import Diagnoser

        monitor = LogMonitor(Diagnoser(well), path.name, mapping, interval=interval_s)
        return FollowedFile(str(path), monitor)

    def replay(self, log: Log, calibration: Any, well: WellConfig) -> Any:
        from drilldiag.live.incremental import LiveDiagnosis
        from drilldiag.live.replay import LogReplay
        from drilldiag.pipeline.diagnoser import Diagnoser
        from drilldiag.pipeline.serialize import from_jsonable

        calibration = from_jsonable(json.loads(calibration))
        stream = Diagnoser(well, calibration.settings).stream(calibration)
        return LogReplay(log, LiveDiagnosis(stream))


@dataclass(frozen=True)
class DefaultInterval:
    """The calibration interval a log opens with (None: none could be chosen) and where it comes from:
    the truth file, or the automatic rule's words (drilldiag.pipeline.auto_interval), shown in the page."""

    start_s: float | None
    end_s: float | None
    source: str
    automatic: bool

    def describe(self) -> str:
        if self.start_s is None:
            return f"No calibration interval chosen: {self.source}"
        return f"Calibration interval {self.start_s:g}-{self.end_s:g} s: {self.source}."


@dataclass(frozen=True)
class WeibullFits:
    """Weibull fits of one statistic under H0 (calibration interval) and H1 (a selected interval)."""

    h0: Any
    h1: Any


@dataclass(frozen=True)
class Case:
    """A bundled log with its one-line story, for the landing view."""

    name: str
    file: str
    title: str
    story: str


@dataclass(frozen=True)
class LogChoice:
    """What a log is diagnosed with by default: its well and mapping ids, where the well comes from
    (drilldiag.library's words: "NAME.well.toml", "folder well.toml", "bundled flow loop"), and its
    truth file, if any."""

    well_id: str
    well_source: str
    mapping_id: str
    truth: Path | None


@dataclass(frozen=True)
class RunResult:
    """A finished diagnosis and what is needed to draw it."""

    key: str
    log_id: str
    interval_s: tuple[float, float]
    settings: DiagnoserSettings
    diagnosis: Diagnosis
    #: The calibration's record {estimate column: (mean, σ) under H0}; figures draw the band from it.
    h0_band: dict[str, tuple[float, float]] = field(default_factory=dict)
    #: The run's Calibration (interval, Weibull fits, thresholds, H0 band), for the report.
    calibration: Calibration | None = None
    well_id: str = BUNDLED_WELL
    mapping_id: str = NO_MAPPING


def code_fingerprint() -> str:
    """Identity of the installed core and dashboard code (the cached RunResult is the dashboard's type):
    a cached diagnosis from other code is never served."""
    parts = []
    for root in (Path(drilldiag.__file__).parent, Path(__file__).parent):
        files = sorted(root.rglob("*.py")) + sorted(root.rglob("*.toml"))
        parts += [
            f"{root.name}/{p.relative_to(root)}:{p.stat().st_size}:{p.stat().st_mtime_ns}" for p in files
        ]
    return _digest(*parts)


def _naming(shown: str, path: Path | None, load: Callable[[], Any]) -> Any:
    """``load()``, with an uploaded file's stored path replaced by the name the user knows it by."""
    try:
        return load()
    except DrilldiagError as exc:
        if path is None or shown == str(path):
            raise
        raise type(exc)(str(exc).replace(str(path), shown)) from None


def _digest(*parts: bytes | str) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part if isinstance(part, bytes) else part.encode())
        h.update(b"\0")
    return h.hexdigest()[:24]


def _is_incident(item: Any) -> bool:
    """A truth-file incident that can be drawn: a type and a finite [start_s, end_s]."""
    if not isinstance(item, dict) or "type" not in item:
        return False
    try:
        return bool(np.isfinite([float(item["start_s"]), float(item["end_s"])]).all())
    except (KeyError, TypeError, ValueError):
        return False


class _Memory:
    """A few recent items per process, in front of the disk cache (values are immutable)."""

    def __init__(self, size: int = MEMORY_ITEMS) -> None:
        self.items: OrderedDict[str, Any] = OrderedDict()
        self.size = size
        self._new_locks()
        _memories.add(self)

    def _new_locks(self) -> None:
        self._making: dict[str, threading.Lock] = {}
        self._lock = threading.Lock()

    def get(self, key: str, make: Callable[[], Any]) -> Any:
        """The item, made once: callbacks that ask for the same new item at once (a new run's table and
        its plots) wait for one ``make`` instead of each unpickling a day's diagnosis."""
        with self._lock:
            making = self._making.setdefault(key, threading.Lock())
        with making:
            if key in self.items:
                self.items.move_to_end(key)
                return self.items[key]
            return self.put(key, make())

    def put(self, key: str, value: Any) -> Any:
        self.items[key] = value
        while len(self.items) > self.size:
            self.items.popitem(last=False)
        return value

    def peek(self, key: str) -> Any | None:
        return self.items.get(key)


#: Every _Memory of this process, so that a forked copy of it can be given fresh locks.
_memories: weakref.WeakSet[_Memory] = weakref.WeakSet()


def _new_locks_in_child() -> None:
    """A background diagnosis runs in a fork of the server (Dash's DiskcacheManager). A lock that another
    server thread held at the fork (the overview strip reading the log with a newly chosen well) stays
    held in the copy with no thread to release it: the job would wait on it for ever, and the page would
    never show the run's result or its error. The copy starts with no lock held instead."""
    for memory in list(_memories):
        memory._new_locks()


if hasattr(os, "register_at_fork"):  # no fork on Windows
    os.register_at_fork(after_in_child=_new_locks_in_child)


class Engine:
    """Bundled cases, the library, uploaded logs and cached diagnoses, shared by all sessions through
    ``cache_dir``."""

    def __init__(
        self,
        sample_dir: Path,
        cache_dir: Path,
        core: Core | None = None,
        well: WellConfig | None = None,
        reviews: ReviewStore | None = None,
        limits: ServerLimits | None = None,
        library: Path | None = None,
    ):
        #: What a background job's process builds its own Engine from (:meth:`__reduce__`).
        self._made_with = (sample_dir, cache_dir, core, well, reviews, limits, library)
        limits = limits or ServerLimits()
        self.sample_dir = Path(sample_dir)
        self.cache_dir = Path(cache_dir)
        self.reviews = reviews or ReviewStore()
        #: sha256 of each log's bytes (the review log's identity of a log), by the cache's content key.
        self._log_hashes: dict[str, str] = {}
        #: The bundled flow loop (or the well given): the well of bundled cases and uploads by default.
        self.well = well or load_well()
        self.library = Library(library)
        self.core = core or DrilldiagCore()
        self.cache = private_cache(self.cache_dir, "results")
        self.slots = DiagnosisSlots(
            self.cache_dir / "slots", limits.diagnoses_per_server, limits.diagnoses_per_session
        )
        self.max_upload_bytes = limits.max_upload_bytes
        self._memory = _Memory()
        self._code = code_fingerprint()
        self._live = _Memory(LIVE_SESSIONS)

    def __reduce__(self):
        """An Engine pickles as its constructor's arguments: a background job (app.server.jobs) builds its
        own from them, sharing the disk caches and the review log, with its own memory and locks."""
        return (Engine, self._made_with)

    # -- logs ------------------------------------------------------------------------------------------
    def cases(self) -> list[Case]:
        """Bundled logs from sample_dir/index.json, or every log file there when it has no index."""
        index = self.sample_dir / "index.json"
        if index.is_file():
            try:
                return [
                    Case(c["name"], c["file"], c.get("title", c["name"]), c.get("story", ""))
                    for c in json.loads(index.read_text(encoding="utf-8"))
                ]
            except (ValueError, KeyError, TypeError) as exc:
                raise DrilldiagError(f"{index}: not a list of cases with name and file ({exc})") from None
        if not self.sample_dir.is_dir():
            return []
        return [
            Case(p.stem, p.name, p.stem.replace("_", " "), "")
            for p in sorted(self.sample_dir.iterdir())
            if p.suffix.lower() in LOG_SUFFIXES
        ]

    def library_cases(self) -> list[Case]:
        """The library's logs (ids ``library:PATH``), with the story of the folder's optional index.json."""
        stories = {}
        for entry in self.library.entries():
            index = entry.log.parent / "index.json"
            if index.is_file() and index not in stories:
                try:
                    stories[index] = {c["file"]: c for c in json.loads(index.read_text(encoding="utf-8"))}
                except (ValueError, KeyError, TypeError) as exc:
                    raise DrilldiagError(f"{index}: not a list of cases with name and file ({exc})") from None
        cases = []
        for entry in self.library.entries():
            told = stories.get(entry.log.parent / "index.json", {}).get(entry.log.name, {})
            label = self.library.label(entry.log)
            cases.append(
                Case(self.library.file_id(entry.log), label, told.get("title", label), told.get("story", ""))
            )
        return cases

    def _case(self, name: str) -> Case:
        for case in self.cases():
            if case.name == name:
                return case
        raise LogError(f"there is no bundled log named '{name}' in {self.sample_dir}")

    def _source(self, log_id: str) -> tuple[str, Path | bytes, str]:
        """(content hash, source for read_log, file name) of a log id."""
        if log_id.startswith(UPLOAD_PREFIX):
            stored = self.cache.get(log_id)
            if stored is None:
                raise LogError("that uploaded log is no longer on the server; upload it again")
            name, data = stored
            return log_id[len(UPLOAD_PREFIX) :], data, name
        if log_id.startswith(LIBRARY_PREFIX):
            path = self.library.entry(log_id).log
        else:
            path = self.sample_dir / self._case(log_id).file
        try:
            stat = path.stat()
        except OSError:
            raise LogError(f"log file {path} is missing") from None
        return _digest(str(path), str(stat.st_mtime_ns), str(stat.st_size)), path, path.name

    def choice(self, log_id: str) -> LogChoice:
        """The well, mapping and truth file a log is diagnosed with unless the page picks others."""
        if log_id.startswith(LIBRARY_PREFIX):
            entry = self.library.entry(log_id)
            well_id = self.library.file_id(entry.well) if entry.well else BUNDLED_WELL
            mapping_id = self.library.file_id(entry.mapping) if entry.mapping else NO_MAPPING
            return LogChoice(well_id, entry.well_source, mapping_id, entry.truth)
        if log_id.startswith(UPLOAD_PREFIX):
            return LogChoice(BUNDLED_WELL, "bundled flow loop", NO_MAPPING, None)
        truth = (self.sample_dir / self._case(log_id).file).with_suffix(".truth.json")
        return LogChoice(BUNDLED_WELL, "bundled flow loop", NO_MAPPING, truth if truth.is_file() else None)

    def log(self, log_id: str, well_id: str | None = None, mapping_id: str | None = None) -> Log:
        """The log read with a well and mapping (None: the log's own, see :meth:`choice`)."""
        if well_id is None or mapping_id is None:
            default = self.choice(log_id)
            well_id, mapping_id = well_id or default.well_id, mapping_id or default.mapping_id
        content, source, name = self._source(log_id)
        well_digest, mapping_digest = self._file(well_id)[0], self._file(mapping_id)[0]
        return self._memory.get(
            f"log:{content}:{well_digest}:{mapping_digest}",
            lambda: self.core.read_log(source, name, self.well_config(well_id), self.mapping(mapping_id)),
        )

    def add_upload(
        self, name: str, data: bytes, well_id: str = BUNDLED_WELL, mapping_id: str = NO_MAPPING
    ) -> tuple[str, Log]:
        """Validate an uploaded file (read with the well and mapping chosen) and keep it server-side under
        its content hash; returns its log id and the Log."""
        content = _digest(data)
        log_id = f"{UPLOAD_PREFIX}{content}"
        log = self.core.read_log(data, name, self.well_config(well_id), self.mapping(mapping_id))
        self.cache.set(log_id, (name, data))
        return log_id, log

    def label(self, log_id: str) -> str:
        if log_id.startswith(UPLOAD_PREFIX):
            stored = self.cache.get(log_id)
            return f"Uploaded: {stored[0]}" if stored else "Uploaded log"
        if log_id.startswith(LIBRARY_PREFIX):
            return f"Library: {self.library.label(self.library.path(log_id))}"
        return self._case(log_id).title

    def log_options(self) -> list[dict]:
        """The dropdown's bundled and library logs (uploads are added per session)."""
        bundled = [{"label": c.title, "value": c.name} for c in self.cases()]
        return bundled + [{"label": f"Library: {c.file}", "value": c.name} for c in self.library_cases()]

    # -- wells and mappings ------------------------------------------------------------------------------
    def _file(self, file_id: str) -> tuple[str, Path | None, str]:
        """(content hash, file or None, name shown) of a well or mapping id."""
        if file_id in (BUNDLED_WELL, NO_MAPPING):
            return file_id, None, file_id
        if file_id.startswith((WELL_UPLOAD_PREFIX, MAPPING_UPLOAD_PREFIX)):
            stored = self.cache.get(file_id)
            if stored is None:
                raise ConfigError("that uploaded TOML file is no longer on the server; upload it again")
            name, path = stored
            return file_id.split(":", 1)[1], Path(path), f"uploaded {name}"
        if not file_id.startswith(LIBRARY_PREFIX):
            raise ConfigError(f"unknown well or mapping '{file_id}'")
        path = self.library.path(file_id)
        return _digest(path.read_bytes()), path, str(path)

    def well_config(self, well_id: str) -> WellConfig:
        """The well of an id: the bundled loop, a library well file or an uploaded one."""
        if well_id == BUNDLED_WELL:
            return self.well
        content, path, shown = self._file(well_id)
        return self._memory.get(f"well:{content}", lambda: _naming(shown, path, lambda: load_well(path)))

    def mapping(self, mapping_id: str) -> Mapping | None:
        if mapping_id == NO_MAPPING:
            return None
        content, path, shown = self._file(mapping_id)
        return self._memory.get(
            f"mapping:{content}", lambda: _naming(shown, path, lambda: load_mapping(path))
        )

    def add_toml_upload(self, kind: str, name: str, data: bytes) -> str:
        """Keep an uploaded well or mapping file (kind "well" or "mapping") under its content hash, after
        checking it parses; returns its id. The browser's file name is only ever a label."""
        prefix = WELL_UPLOAD_PREFIX if kind == "well" else MAPPING_UPLOAD_PREFIX
        content = _digest(data)
        folder = self.cache_dir / "uploads"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{content}.{kind}.toml"
        path.write_bytes(data)
        file_id = f"{prefix}{content}"
        self.cache.set(file_id, (Path(name).name, str(path)))
        if kind == "well":
            self.well_config(file_id)
        else:
            self.mapping(file_id)
        return file_id

    def well_options(self) -> list[dict]:
        """The bundled loop and every well file of the library (uploads are added per session)."""
        return [{"label": f"Bundled: {self.well.name}", "value": BUNDLED_WELL}] + [
            {"label": f"Library: {self.library.label(p)}", "value": self.library.file_id(p)}
            for p in self.library.wells()
        ]

    def mapping_options(self) -> list[dict]:
        return [{"label": "No mapping (canonical columns)", "value": NO_MAPPING}] + [
            {"label": f"Library: {self.library.label(p)}", "value": self.library.file_id(p)}
            for p in self.library.mappings()
        ]

    def describe_well(self, well_id: str, log_id: str | None = None) -> str:
        """ "Well: NAME, file F (the log's NAME.well.toml)": the well in use, always said in the page."""
        _, path, shown = self._file(well_id)
        well = self.well_config(well_id)
        where = "the bundled well file" if path is None else shown
        text = f"Well: {well.name} ({where}; {well.annulus.length_m:g} m, {well.n_annulus} annulus sensors)"
        if log_id is not None:
            default = self.choice(log_id)
            if default.well_id == well_id:
                text += f", from the log's {default.well_source}"
            else:
                text += f", chosen instead of the log's {default.well_source}"
        return text + "."

    def truth(self, log_id: str) -> dict | None:
        """The log's truth file (docs/contracts.md §2), None when it has none."""
        truth = self.choice(log_id).truth
        return read_truth(truth) if truth else None

    def truth_incidents(self, log_id: str) -> list[dict]:
        """The incidents of the log's truth file, drawn as reference in the review; none when it has no
        truth file, or one that cannot be read (the page says so where it reads the calibration)."""
        try:
            truth = self.truth(log_id)
        except LogError:
            return []
        incidents = (truth or {}).get("incidents")
        return [i for i in incidents if _is_incident(i)] if isinstance(incidents, list) else []

    def default_interval(
        self, log_id: str, well_id: str | None = None, mapping_id: str | None = None
    ) -> DefaultInterval:
        """The truth file's calibration interval, else the core's automatic choice (the first 10 minutes
        of steady circulation), else none, with the reason, so that the page says what it shows."""
        truth, problem = self.choice(log_id).truth, ""
        if truth is not None:
            try:
                interval = truth_calibration(truth)
            except LogError as exc:  # said in the page, and the automatic rule takes over
                interval, problem = None, f"{exc}; "
            if interval is not None:
                return DefaultInterval(*interval, "the truth file's", automatic=False)
        try:
            chosen = choose_calibration_interval(self.log(log_id, well_id, mapping_id), DiagnoserSettings())
        except CalibrationError as exc:
            return DefaultInterval(None, None, problem + str(exc), automatic=True)
        # The rule ends the interval one sample period after its last sample (659.9 s + 0.1 s shows as
        # 660.0000000000001); to 1 ms, a hundredth of a 10 Hz period, that last sample stays inside.
        start_s, end_s = round(chosen.start_s, INTERVAL_DECIMALS), round(chosen.end_s, INTERVAL_DECIMALS)
        return DefaultInterval(start_s, end_s, problem + chosen.reason, automatic=True)

    # -- diagnoses -------------------------------------------------------------------------------------
    def run_key(
        self,
        log_id: str,
        interval_s: tuple[float, float],
        settings: DiagnoserSettings,
        well_id: str = BUNDLED_WELL,
        mapping_id: str = NO_MAPPING,
    ) -> str:
        content, _, _ = self._source(log_id)
        return _digest(
            self._code,
            self.well.source if well_id == BUNDLED_WELL else self._file(well_id)[0],
            self._file(mapping_id)[0],
            content,
            json.dumps([*interval_s]),
            json.dumps(settings.to_dict(), sort_keys=True),
        )

    def run(
        self,
        log_id: str,
        interval_s: tuple[float, float],
        settings: DiagnoserSettings,
        progress: Callable[[str], None] = lambda _: None,
        session: str = "",
        well_id: str | None = None,
        mapping_id: str | None = None,
    ) -> str:
        """Diagnose (or find in the cache) and return the run key. ``well_id``/``mapping_id`` None: the
        log's own (:meth:`choice`). A new diagnosis takes one of the server's slots and one of
        ``session``'s (ServerBusyError, a DrilldiagError, when none is free)."""
        default = self.choice(log_id)
        well_id, mapping_id = well_id or default.well_id, mapping_id or default.mapping_id
        key = self.run_key(log_id, interval_s, settings, well_id, mapping_id)
        if f"run:{key}" not in self.cache:
            progress("Reading the log")
            log = self.log(log_id, well_id, mapping_id)
            check_calibration_interval(log, interval_s)  # the core's rules, before the slow part starts
            windows = {
                "window_detection": settings.window_detection,
                "window_localization": settings.window_localization,
            }
            check_windows_fit(log, interval_s, windows)
            with self.slots.hold(session):
                progress("Calibrating on the H0 interval")
                diagnosis, calibration = self._diagnose_with_progress(
                    log, interval_s, settings, self.well_config(well_id), progress
                )
            # The per-sample arrays in a file of their own, mapped back (drilldiag.pipeline.stored): the
            # cache pickles the rest, and a process reading the run pages in only what it draws.
            diagnosis = attached(diagnosis, save_samples(diagnosis, self._samples_file(key)))
            result = RunResult(
                key,
                log_id,
                interval_s,
                settings,
                diagnosis,
                dict(calibration.h0_band),
                calibration,
                well_id=well_id,
                mapping_id=mapping_id,
            )
            self.cache.set(f"run:{key}", replace(result, diagnosis=detached(diagnosis)))
            self._memory.put(f"run:{key}", result)  # what this process makes of it next needs no unpickling
            self.remove_orphan_samples()
        self.record(key)
        return key

    def _diagnose_with_progress(self, log, interval_s, settings, well, progress):
        """The core's diagnosis in a worker thread while this one passes the core's latest report on,
        every PROGRESS_PERIOD_S: "Diagnosing: N % (stage)", N the core's fraction done, shown below 100
        until the result is there."""
        latest: list[tuple[float, str]] = []

        def told(fraction: float, stage: str) -> None:
            latest[:] = [(fraction, stage)]

        with ThreadPoolExecutor(max_workers=1) as pool:
            job = pool.submit(self.core.diagnose, log, interval_s, settings, well, told)
            while True:
                try:
                    return job.result(timeout=PROGRESS_PERIOD_S)
                except TimeoutError:
                    if latest:
                        fraction, stage = latest[0]
                        progress(f"Diagnosing: {min(99, int(100 * fraction))} % ({stage})")

    # -- the review log --------------------------------------------------------------------------------
    def _diagnosis_record(self, key: str) -> DiagnosisRecord:
        result = self.result(key)
        content, source, name = self._source(result.log_id)
        if content not in self._log_hashes:
            self._log_hashes[content] = content_hash(
                source if isinstance(source, bytes) else source.read_bytes()
            )
        return diagnosis_record(
            self.run_log(key),
            self._log_hashes[content],
            name,
            self.run_well(key),
            result.settings.to_dict(),
            result.interval_s,
            result.diagnosis,
        )

    def record(self, key: str) -> int:
        """Record the run in the review log (once: a re-run finds its row); returns its run id there."""
        return self.reviews.record(self._diagnosis_record(key))

    def reviews_for(self, key: str) -> list[dict]:
        """The run's reviews, ``[{event_index, label, note, by, at, inherited}]`` (for its report)."""
        return self.reviews.reviews_for(self._diagnosis_record(key))

    def event_reviews(self, key: str) -> list[EventReview]:
        """The run's events as recorded, in the diagnosis's order, with their reviews."""
        return self.reviews.events(self.record(key))

    def label_event(self, key: str, index: int, label: str, note: str, by: str) -> EventReview:
        """A person's review of the run's event number ``index``."""
        return self.reviews.label(self.event_reviews(key)[index].id, label, note=note, by=by)

    def warm(self, settings: DiagnoserSettings | None = None) -> list[str]:
        """Diagnose every bundled case with its default interval, so a demo's first click is instant.

        Returns the problems met, one line per case that could not be diagnosed (the others are cached).
        """
        problems = []
        for case in self.cases():
            interval = self.default_interval(case.name)
            if interval.start_s is None:
                problems.append(f"{case.name}: {interval.source}")
                continue
            try:
                self.run(case.name, (interval.start_s, interval.end_s), settings or DiagnoserSettings())
            except DrilldiagError as exc:
                problems.append(f"{case.name}: {exc}")
        return problems

    def result(self, key: str) -> RunResult:
        def load() -> RunResult:
            result = self.cache.get(f"run:{key}")
            if result is None:
                raise DrilldiagError("that diagnosis is no longer on the server; run it again")
            return replace(result, diagnosis=attached(result.diagnosis, self._samples_file(key)))

        return self._memory.get(f"run:{key}", load)

    def remove_orphan_samples(self, min_age_s: float = ORPHAN_SAMPLES_AGE_S) -> list[Path]:
        """Remove the per-sample results files of runs the disk cache has dropped (its size limit evicts
        the oldest entries, and the files beside it would otherwise pile up); return them. A file younger
        than ``min_age_s`` is kept: its run may be between writing it and storing its entry. A process
        that still has a removed file mapped keeps reading it (POSIX keeps an open file's data)."""
        removed = []
        now = time.time()
        for path in (self.cache_dir / "samples").glob(f"*{SUFFIX}"):
            key = path.name.removesuffix(SUFFIX)
            try:
                if f"run:{key}" not in self.cache and now - path.stat().st_mtime > min_age_s:
                    path.unlink()
                    removed.append(path)
            except FileNotFoundError:  # another process of the server removed it first
                continue
        return removed

    def _samples_file(self, key: str) -> Path:
        """Where the run ``key`` keeps its per-sample results (beside the cache, owner-only)."""
        folder = self.cache_dir / "samples"
        folder.mkdir(mode=0o700, exist_ok=True)
        return folder / f"{key}{SUFFIX}"

    def derived(self, kind: str, key: str, make: Callable[[], Any]) -> Any:
        """A value made from the run ``key`` (its review's first view), made once and kept on disk beside
        the run for every process of the server."""
        name = f"{kind}:{key}"
        value = self.cache.get(name)
        if value is None:
            value = make()
            self.cache.set(name, value)
        return value

    def keep(self, key: str, value: Any) -> None:
        """Keep a value in this process's few recent items (the review's recorded series of a run)."""
        self._memory.put(key, value)

    def kept(self, key: str) -> Any | None:
        """A value kept by :meth:`keep`, None when it is not (or no longer) in this process."""
        return self._memory.peek(key)

    def run_log(self, key: str) -> Log:
        """The log of a run, read with the run's well and mapping."""
        result = self.result(key)
        return self.log(result.log_id, result.well_id, result.mapping_id)

    def run_well(self, key: str) -> WellConfig:
        """The well a run was diagnosed with (its lengths, sensors and segments name the positions)."""
        return self.well_config(self.result(key).well_id)

    def weibull_fits(self, key: str, column: str, h1_interval_s: tuple[float, float] | None) -> WeibullFits:
        """Fits of g under H0 and H1, kept in memory so a slider move does not refit (eq. 23)."""

        def fit() -> WeibullFits:
            result = self.result(key)
            d = result.diagnosis
            g = d.statistics[column].to_numpy(float)

            def fit_in(interval: tuple[float, float] | None) -> Any:
                if interval is None:
                    return None
                inside = (d.time_s >= interval[0]) & (d.time_s < interval[1]) & np.isfinite(g) & (g > 0)
                return self.core.fit_weibull(g[inside]) if inside.sum() >= MIN_FIT_SAMPLES else None

            return WeibullFits(fit_in(result.interval_s), fit_in(h1_interval_s))

        return self._memory.get(f"weibull:{key}:{column}:{h1_interval_s}", fit)

    # -- threshold tuning (eq. 23-25): the core's helpers, for the tuning read-outs -------------------
    def probability_plot(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.core.probability_plot(g)

    def false_alarm_rates(
        self, p_fa: float, sample_rate_hz: float, window: int, g_h0: np.ndarray, h: float
    ) -> tuple[float, float | None]:
        return self.core.false_alarm_rates(p_fa, sample_rate_hz, window, g_h0, h)

    def empirical_exceedance(self, g: np.ndarray, h: float) -> float:
        return self.core.empirical_exceedance(g, h)

    # -- the shareable report (app/report/) ------------------------------------------------------------
    def report(self, key: str, reviews: list[dict] | None = None) -> tuple[str, str]:
        """(file name, HTML) of a run's self-contained report; ``reviews`` as :meth:`reviews_for` gives
        them ({"event_index", "label", "note", "by", "at"}), none: every event "not reviewed"."""
        # Imported here: the report reuses the views' pure helpers, and the views import this module.
        from .report import ReportInput, build_report, content_sha256, reviews_from_dicts

        result = self.result(key)
        if result.calibration is None:
            raise DrilldiagError("that diagnosis carries no calibration to report; run it again")
        _, source, name = self._source(result.log_id)
        data = source if isinstance(source, bytes) else source.read_bytes()
        page = build_report(
            ReportInput(
                log=self.run_log(key),
                log_name=name,
                log_sha256=content_sha256(data),
                well=self.run_well(key),
                calibration=result.calibration,
                diagnosis=result.diagnosis,
                reviews=reviews_from_dicts(reviews, len(result.diagnosis.events)),
            )
        )
        return f"{Path(name).stem}.report.html", page

    # -- live monitoring (drilldiag.live): replays through the incremental diagnosis -------------------
    def live_replay(self, log_id: str, settings: DiagnoserSettings | None = None) -> Any:
        """A live source replaying the log, calibrated on its default interval (calibration cached)."""
        settings = settings or DiagnoserSettings()
        interval = self.default_interval(log_id)
        if interval.start_s is None:
            raise CalibrationError(interval.describe())
        interval_s = (interval.start_s, interval.end_s)
        choice = self.choice(log_id)
        log, well = self.log(log_id), self.well_config(choice.well_id)
        check_calibration_interval(log, interval_s)
        key = f"calibration:{self.run_key(log_id, interval_s, settings, choice.well_id, choice.mapping_id)}"
        calibration = self.cache.get(key)
        if calibration is None:
            calibration = self.core.calibrate(log, interval_s, settings, well)
            self.cache.set(key, calibration)
        return self.core.replay(log, calibration, well)

    def live_follow(self, log_id: str) -> Any:
        """A live source following a library CSV log as it is written (like ``monitor --follow``), with
        the log's own well and mapping and its default calibration interval (on what is there so far)."""
        path = self.library.path(log_id)
        if path.suffix.lower() != ".csv":
            raise LogError(f"{path.name}: only a CSV log can be followed as it is written")
        interval = self.default_interval(log_id)
        if interval.start_s is None:
            raise CalibrationError(interval.describe())
        choice = self.choice(log_id)
        well, mapping = self.well_config(choice.well_id), self.mapping(choice.mapping_id)
        return self.core.follow(path, well, mapping, (interval.start_s, interval.end_s))

    def live_session(self, key: str, make: Callable[[], Any] | None = None) -> Any:
        """The live session ``key`` of this process, made by ``make`` when new. Sessions hold running
        streams, so they stay in the process that serves the page (one worker, or sticky sessions)."""
        if make is None and key not in self._live.items:
            raise DrilldiagError("that live session is no longer on the server; press Start again")
        return self._live.get(key, make)
