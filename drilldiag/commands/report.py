"""`drilldiag report LOG --calibration START:END [--well W] [--mapping M] -o REPORT.html`: diagnose a log and
write the shareable report (one self-contained HTML file, app/report/; needs the `app` extra)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from drilldiag.commands.diagnose import (
    add_diagnosis_arguments,
    diagnose_from_args,
    parse_interval,
    settings_from_args,
)
from drilldiag.commands.extras import needs_extra
from drilldiag.commands.output import output_path, write_text
from drilldiag.errors import LogError
from drilldiag.pipeline.report import events_table


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_diagnosis_arguments(parser)
    parser.add_argument(
        "-o", "--output", required=True, metavar="REPORT.html", help="the report file to write (HTML)"
    )


def load_report_builder():
    """``drilldiag_app.report``; without the `app` extra, a DrilldiagError saying what to install."""
    with needs_extra("report"):
        from drilldiag_app import report
    return report


def run(args: argparse.Namespace) -> int:
    interval = parse_interval(args.calibration)
    settings = settings_from_args(args)
    out = output_path(args.output, "-o")
    report = load_report_builder()
    done = diagnose_from_args(args, interval, settings)
    print(events_table(done.diagnosis.events))
    try:
        data = Path(args.log).read_bytes()  # the log's identity in the report: its bytes as read
    except OSError as exc:
        raise LogError(
            f"{args.log}: cannot be read again for its content hash ({exc.strerror or exc})"
        ) from None
    page = report.build_report(
        report.ReportInput(
            log=done.log,
            log_name=Path(args.log).name,
            log_sha256=report.content_sha256(data),
            well=done.well,
            calibration=done.calibration,
            diagnosis=done.diagnosis,
        )
    )
    write_text(out, page, "-o")
    print(f"wrote {out} ({len(page.encode()) / 1e6:.1f} MB)", file=sys.stderr)
    return 0
