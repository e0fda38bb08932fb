"""`drilldiag diagnose LOG --calibration START:END [--well WELL.toml] [--json OUT]` (docs/contracts.md §3)."""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from drilldiag.commands.output import output_path, write_text
from drilldiag.commands.review import add_db_argument
from drilldiag.errors import ConfigError
from drilldiag.logs import read_log
from drilldiag.logs.log import Log
from drilldiag.memory import keep_large_arrays_mapped
from drilldiag.pipeline.auto_interval import ChosenInterval, choose_calibration_interval
from drilldiag.pipeline.calibration import Calibration
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.report import diagnosis_json, events_table, sensor_faults_table
from drilldiag.pipeline.results import Diagnosis
from drilldiag.pipeline.serialize import save_calibration
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.stored import SUFFIX
from drilldiag.reviews import ReviewStore, content_hash, diagnosis_record
from drilldiag.vocabulary import DETECTORS, ISOLATION_RULES, SIGNATURE_SETS, THRESHOLD_METHODS
from drilldiag.well import WellConfig, load_well

#: The --calibration value that asks for the automatic choice (drilldiag.pipeline.auto_interval).
AUTO = "auto"


def parse_interval(text: str) -> tuple[float, float] | None:
    """'START:END' in seconds → (start, end); 'auto' → None (chosen from the log)."""
    if text.strip().lower() == AUTO:
        return None
    start, sep, end = text.partition(":")
    try:
        if not sep:
            raise ValueError
        a, b = float(start), float(end)
    except ValueError:
        raise ConfigError(
            f"--calibration must be START:END in seconds (e.g. 0:600) or {AUTO}, got {text!r}"
        ) from None
    if not b > a:
        raise ConfigError(f"--calibration END must be after START, got {text!r}")
    return a, b


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_diagnosis_arguments(parser)
    parser.add_argument(
        "--json",
        metavar="OUT",
        help="write events, settings and thresholds as JSON, and the per-sample results (estimates, "
        f"GLRT traces, decisions) beside it as OUT without its suffix + {SUFFIX} (an Arrow IPC file; "
        "without --json they go to a temporary folder removed at exit)",
    )
    add_db_argument(parser, "also record the diagnosis in this review log")
    parser.add_argument(
        "--save-calibration", metavar="FILE", help="save the calibration (for monitor --calibration-file)"
    )


def add_diagnosis_arguments(parser: argparse.ArgumentParser) -> None:
    """The log, its calibration interval, well, mapping and the settings (shared with `drilldiag report`)."""
    parser.add_argument("log", help="log file (.csv, .parquet, .las)")
    parser.add_argument(
        "--calibration",
        required=True,
        metavar="START:END|auto",
        help="incident-free (H0) interval in seconds, e.g. 0:600; auto: the first 10 minutes of steady "
        "circulation (the choice is printed)",
    )
    parser.add_argument("--well", help="well TOML (default: the bundled flow loop)")
    parser.add_argument("--mapping", help="channel mapping TOML for non-canonical logs")
    add_settings_arguments(parser)


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    """The Diagnoser's settings as options (shared with ``drilldiag batch``)."""
    d = DiagnoserSettings()
    parser.add_argument("--window-detection", type=int, default=d.window_detection, metavar="N_D")
    parser.add_argument("--window-localization", type=int, default=d.window_localization, metavar="N_I")
    parser.add_argument("--min-window", type=int, default=d.min_window, metavar="N_TILDE")
    parser.add_argument("--p-fa-detection", type=float, default=d.p_fa_detection)
    parser.add_argument("--p-fa-localization", type=float, default=d.p_fa_localization)
    parser.add_argument("--detector", choices=DETECTORS, default=d.detector)
    parser.add_argument("--isolation", choices=ISOLATION_RULES, default=d.isolation)
    parser.add_argument("--signatures", choices=SIGNATURE_SETS, default=d.signature_set)
    parser.add_argument("--threshold-method", choices=THRESHOLD_METHODS, default=d.threshold_method)
    parser.add_argument("--target-false-alarms-per-hour", type=float, default=d.target_false_alarms_per_hour)


def settings_from_args(args: argparse.Namespace) -> DiagnoserSettings:
    return DiagnoserSettings(
        window_detection=args.window_detection,
        window_localization=args.window_localization,
        min_window=args.min_window,
        p_fa_detection=args.p_fa_detection,
        p_fa_localization=args.p_fa_localization,
        detector=args.detector,
        isolation=args.isolation,
        threshold_method=args.threshold_method,
        target_false_alarms_per_hour=args.target_false_alarms_per_hour,
        signature_set=args.signatures,
    )


@dataclass(frozen=True)
class Diagnosed:
    """A log diagnosed from the command line, with what was read and learned on the way."""

    log: Log
    well: WellConfig
    calibration: Calibration
    diagnosis: Diagnosis
    #: The automatic choice of the calibration interval (None when it was given).
    chosen: ChosenInterval | None


def run(args: argparse.Namespace) -> int:
    interval = parse_interval(args.calibration)
    settings = settings_from_args(args)
    json_path = output_path(args.json, "--json") if args.json else None
    save_to = output_path(args.save_calibration, "--save-calibration") if args.save_calibration else None
    store = ReviewStore(args.db) if args.db else None
    with tempfile.TemporaryDirectory(prefix="drilldiag-", ignore_cleanup_errors=True) as folder:
        samples = json_path.with_suffix(SUFFIX) if json_path else Path(folder) / f"diagnosis{SUFFIX}"
        return _diagnose_and_write(args, interval, settings, json_path, save_to, store, samples)


def _diagnose_and_write(
    args: argparse.Namespace,
    interval: tuple[float, float] | None,
    settings: DiagnoserSettings,
    json_path: Path | None,
    save_to: Path | None,
    store: ReviewStore | None,
    samples: Path,
) -> int:
    done = diagnose_from_args(args, interval, settings, keep_references=False, samples_file=samples)
    if save_to is not None:
        save_calibration(done.calibration, save_to)
        print(f"wrote {save_to}", file=sys.stderr)
    print(events_table(done.diagnosis.events))
    if done.diagnosis.sensor_faults:
        print(sensor_faults_table(done.diagnosis.sensor_faults))
    if store is not None:
        record = diagnosis_record(
            done.log,
            content_hash(Path(args.log).read_bytes()),
            Path(args.log).name,
            done.well,
            settings.to_dict(),
            done.calibration.interval,
            done.diagnosis,
        )
        print(f"recorded in {store.where} (run {store.record(record)})", file=sys.stderr)
    if json_path is not None:
        payload = diagnosis_json(done.diagnosis, done.calibration, done.log)
        if done.chosen is not None:
            payload["settings"]["calibration_chosen"] = f"{AUTO}: {done.chosen.reason}"
        write_text(json_path, json.dumps(payload, indent=2), "--json")
        print(f"wrote {json_path} and {samples}", file=sys.stderr)
    return 0


def diagnose_from_args(
    args: argparse.Namespace,
    interval: tuple[float, float] | None,
    settings: DiagnoserSettings,
    keep_references: bool = True,
    samples_file: Path | None = None,
) -> Diagnosed:
    """Read the log (its notices to standard error), choose the interval if asked, calibrate and run;
    the diagnosis's notes and warnings go to standard error too. ``keep_references``: keep the log's
    ``ref_`` columns (a report plots them). ``samples_file``: where the run keeps its per-sample
    results (:meth:`Diagnoser.run`; in memory when None)."""
    keep_large_arrays_mapped()  # a long log's freed arrays go back whole (drilldiag.memory)
    well = load_well(args.well)
    # The ref_ columns are ground truth for plots, never read by the diagnosis: not held through a day.
    log = read_log(args.log, mapping=args.mapping, well=well, references=keep_references)
    for notice in log.notices:
        print(f"note: {notice}", file=sys.stderr)
    diagnoser = Diagnoser(well, settings)
    chosen = None
    if interval is None:
        chosen = choose_calibration_interval(log, settings, diagnoser.rig_settings)
        interval = (chosen.start_s, chosen.end_s)
        print(
            f"note: calibration interval {chosen.start_s:g}:{chosen.end_s:g} s, {chosen.reason}",
            file=sys.stderr,
        )
    calibration = diagnoser.calibrate(log, interval)
    diagnosis = diagnoser.run(log, calibration, samples_file=samples_file)
    for note in diagnosis.notes:
        print(f"note: {note}", file=sys.stderr)
    for warning in diagnosis.warnings:
        print(f"warning: {warning}", file=sys.stderr)
    return Diagnosed(log, well, calibration, diagnosis, chosen)
