"""`drilldiag monitor LOG --calibration START:END | --calibration-file FILE [--follow] [--jsonl OUT|-]`:
diagnose a log as it grows and report every change of an event (docs/contracts.md §5).

Without ``--follow`` the log is read to its end, as a replay. With it the command follows the file like
``tail -f`` until Ctrl-C (exit 130) or SIGTERM (exit 0), and ends with one line saying what it saw.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO

from drilldiag.commands.diagnose import AUTO, parse_interval
from drilldiag.commands.output import output_path
from drilldiag.errors import ConfigError, DrilldiagError, LogError
from drilldiag.live.changes import EventChange
from drilldiag.live.follower import FileFollower
from drilldiag.live.incremental import LogMonitor
from drilldiag.logs import load_mapping
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.serialize import load_calibration, save_calibration
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.vocabulary import format_clock, format_magnitude, type_label
from drilldiag.well import load_well

#: Seconds between two looks at a followed file: a tenth of the 0.5 s latency budget from a confirming
#: row to its "start" line (benchmarks/bench_monitor.py).
POLL_S = 0.05


class TerminatedError(Exception):
    """SIGTERM arrived: stop like Ctrl-C, but as a requested end (exit 0)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", help="log file; with --follow a CSV that is being written")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "--calibration", metavar="START:END", help="incident-free (H0) interval of the log in seconds"
    )
    source.add_argument(
        "--calibration-file",
        metavar="FILE",
        help="a saved calibration (diagnose/monitor --save-calibration): monitor without recalibrating",
    )
    parser.add_argument("--well", help="well TOML (default: the bundled flow loop)")
    parser.add_argument("--mapping", help="channel mapping TOML for non-canonical logs")
    parser.add_argument("--follow", action="store_true", help="keep reading the file as it grows (tail -f)")
    parser.add_argument(
        "--jsonl", metavar="OUT", help="write one JSON object per event change to OUT ('-': standard output)"
    )
    parser.add_argument("--save-calibration", metavar="FILE", help="save the calibration once it is made")


def describe(change: EventChange) -> str:
    """The human-readable line of a change."""
    e = change.event
    where = f" at position {e.position}" if e.position is not None else ""
    text = (
        f"{format_clock(change.at_s)}  {change.kind:<6} #{change.id} {type_label(e.type)}{where}, "
        f"{format_magnitude(e.magnitude, e.magnitude_unit)}, since {format_clock(e.start_s)}"
    )
    if change.kind == "end":
        text += f", ended {format_clock(e.end_s)} ({e.duration_s:.0f} s)"
    return text


def run(args: argparse.Namespace) -> int:
    monitor, save_to = _monitor(args)
    if args.follow and Path(args.log).suffix.lower() != ".csv":
        raise ConfigError(f"--follow reads a CSV log as it is written; {args.log} is not a .csv file")
    if not Path(args.log).is_file():
        raise LogError(f"{args.log}: cannot read the file (no such file)")
    jsonl = _jsonl(args.jsonl)
    human = None if args.jsonl == "-" else sys.stdout
    reported: list[EventChange] = []

    def emit(changes: tuple[EventChange, ...]) -> None:
        for change in changes:
            reported.append(change)
            if jsonl is not None:
                print(json.dumps(change.to_dict()), file=jsonl, flush=True)
            if human is not None:
                print(describe(change), file=human, flush=True)

    how, code = "end of the log", 0
    try:
        with _sigterm_stops():
            _read(args.log, monitor, args.follow, emit, save_to)
            emit(monitor.finish())
    except KeyboardInterrupt:
        how, code = "interrupted", 130
    except TerminatedError:
        how, code = "terminated", 0
    finally:
        if jsonl not in (None, sys.stdout):
            jsonl.close()
    events = {c.id for c in reported}
    ended = {c.id for c in reported if c.kind == "end"}
    print(
        f"monitor stopped ({how}) after {monitor.rows} rows of {args.log}: {len(events)} events, "
        f"{len(events - ended)} still open",
        file=sys.stderr,
        flush=True,
    )
    return code


def _monitor(args: argparse.Namespace) -> tuple[LogMonitor, Path | None]:
    well = load_well(args.well)
    mapping = load_mapping(args.mapping) if args.mapping else None
    save_to = output_path(args.save_calibration, "--save-calibration") if args.save_calibration else None
    if args.calibration_file:
        calibration = load_calibration(args.calibration_file)
        diagnoser = Diagnoser(well, calibration.settings)
        return LogMonitor(diagnoser, Path(args.log).name, mapping, calibration=calibration), save_to
    interval = parse_interval(args.calibration)
    if interval is None:
        raise ConfigError(
            f"--calibration {AUTO} needs the whole log; monitor needs START:END in seconds, "
            "or --calibration-file"
        )
    return LogMonitor(Diagnoser(well, DiagnoserSettings()), Path(args.log).name, mapping, interval), save_to


def _read(
    path: str,
    monitor: LogMonitor,
    follow: bool,
    emit: Callable[[tuple[EventChange, ...]], None],
    save_to: Path | None,
) -> None:
    """Feed the file's new lines to the monitor until its end (or, following, until stopped)."""
    follower = FileFollower(path)
    was_calibrated, caught_up = monitor.calibrated, False
    if follow:
        print(f"note: following {path} (Ctrl-C to stop)", file=sys.stderr, flush=True)
    while True:
        got = follower.read()
        if got.restarted:
            print(f"note: {got.restarted}; reading it again from its start", file=sys.stderr, flush=True)
            emit(monitor.restart())
            was_calibrated = monitor.calibrated
        update = monitor.push_lines(got.lines) if got.lines else None
        changes = update.changes if update is not None else ()
        for note in update.sensor_notes if update is not None else ():
            print(f"note: {note}", file=sys.stderr, flush=True)
        if monitor.calibrated and not was_calibrated:
            was_calibrated = True
            _calibrated(monitor, save_to)
        emit(changes)
        if not got.lines:
            if not follow:
                return
            if not caught_up:
                caught_up = True
                note = f"note: read the {monitor.rows} rows there were; waiting for new ones"
                print(note, file=sys.stderr, flush=True)
            time.sleep(POLL_S)


def _calibrated(monitor: LogMonitor, save_to: Path | None) -> None:
    start, end = monitor.calibration.interval
    made = "calibrated on" if monitor.interval is not None else "the saved calibration, made on"
    print(f"note: {made} {start:g}:{end:g} s; monitoring", file=sys.stderr, flush=True)
    if save_to is not None:
        try:
            save_calibration(monitor.calibration, save_to)
        except OSError as exc:
            message = f"--save-calibration {save_to}: cannot write ({exc.strerror or exc})"
            raise DrilldiagError(message) from None
        print(f"wrote {save_to}", file=sys.stderr, flush=True)


def _jsonl(option: str | None) -> TextIO | None:
    if option is None:
        return None
    if option == "-":
        return sys.stdout
    path = output_path(option, "--jsonl")
    try:
        return open(path, "w", encoding="utf-8")
    except OSError as exc:
        raise DrilldiagError(f"--jsonl {path}: cannot write ({exc.strerror or exc})") from None


@contextmanager
def _sigterm_stops() -> Iterator[None]:
    def stop(signum, frame) -> None:
        raise TerminatedError

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
