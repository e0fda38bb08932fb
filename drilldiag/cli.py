"""The ``drilldiag`` command: one subcommand per module in :mod:`drilldiag.commands`.

Each module ``drilldiag/commands/<name>.py`` exposes ``add_arguments(parser)`` and ``run(args) -> int``.
Only the chosen subcommand's module is imported (the dashboard's imports are heavy), so ``--help`` lists
every subcommand from the table below. A :class:`~drilldiag.errors.DrilldiagError` is printed as
``error: <message>`` (exit 2), never as a traceback; Ctrl-C exits 130.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from types import ModuleType

from drilldiag.commands.extras import needs_extra
from drilldiag.errors import DrilldiagError

SUBCOMMANDS = {
    "simulate": "simulate the flow loop with incidents and write a log (+ ground truth)",
    "diagnose": "diagnose incidents in a log (adaptive observer + t-GLRT), write events as JSON",
    "evaluate": "Monte Carlo evaluation: detection delay, false alarms, isolation accuracy",
    "app": "serve the dashboard (default http://127.0.0.1:8050)",
    "validate": "read and check a log file: notices, rows, duration, segments, channels",
    "review": "the incident review log: list recorded events, label them (confirmed, false alarm, unsure)",
    "report": "diagnose a log and write a self-contained HTML report (opens offline, prints to PDF)",
    "monitor": "diagnose a log as it grows (--follow, like tail -f) and report every change of an event",
    "convert": "write the canonical table of whatever channels a log file has (.csv or .parquet)",
    "batch": "diagnose every log of a folder (with its sidecars) on a Dask cluster; summary CSV",
}


def _command_module(name: str) -> ModuleType:
    """The subcommand's module (imported only when chosen; a missing extra is a plain error)."""
    with needs_extra(name):
        return importlib.import_module(f"drilldiag.commands.{name}")


def _package_version() -> str:
    try:
        return version("drilldiag")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser(chosen: str | None = None) -> tuple[argparse.ArgumentParser, ModuleType | None]:
    """The parser; only ``chosen``'s module is imported to add its arguments."""
    parser = argparse.ArgumentParser(
        prog="drilldiag",
        description="Diagnosis of downhole drilling incidents from managed-pressure-drilling logs.",
    )
    parser.add_argument("--version", action="version", version=f"drilldiag {_package_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    module = None
    for name, summary in SUBCOMMANDS.items():
        subparser = sub.add_parser(name, help=summary, description=summary)
        if name == chosen:
            module = _command_module(name)
            module.add_arguments(subparser)
    return parser, module


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    chosen = next((a for a in argv if not a.startswith("-")), None)
    try:
        parser, module = build_parser(chosen if chosen in SUBCOMMANDS else None)
        args = parser.parse_args(argv)
        assert module is not None  # parse_args exits unless a subcommand was chosen
        return int(module.run(args) or 0)
    except DrilldiagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
