"""``drilldiag convert LOG -o OUT.csv|OUT.parquet [--mapping M]``: what drilldiag reads from a file.

Writes the canonical table (docs/contracts.md §1) of whatever channels the file has — WITSML 1.4.1, LAS,
CSV or Parquet, units converted from what the file or the mapping declares — and prints the reader's
notices and the channels found. None of the diagnosis requirements apply (required columns, the well's
annulus sensors, a regular grid): the quickest way to see what a field file gives before diagnosing it.
"""

from __future__ import annotations

import argparse

from drilldiag.commands.output import output_path
from drilldiag.errors import ConfigError
from drilldiag.logs import columns
from drilldiag.logs.reader import read_channels, write_log


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", help="log file (.csv, .parquet, .las or WITSML 1.4.1 .xml)")
    parser.add_argument("-o", "--output", required=True, help="OUT.csv or OUT.parquet")
    parser.add_argument("--mapping", help="mapping TOML that renames channels and states units")


def run(args: argparse.Namespace) -> int:
    out = output_path(args.output, "-o")
    if out.suffix.lower() not in (".csv", ".parquet"):
        raise ConfigError(f"-o {out}: drilldiag convert writes .csv or .parquet")
    frame, notices = read_channels(args.log, mapping=args.mapping)
    for notice in notices:
        print(f"notice: {notice}")
    known = set(columns.canonical(99))
    canonical = [c for c in frame.columns if c in known]
    others = [c for c in frame.columns if c not in known]
    missing = [c for c in columns.REQUIRED if c not in frame]
    write_log(frame, out)
    print(f"{args.log}: {len(frame)} rows written to {out}")
    print(f"  canonical {', '.join(canonical) or '(none)'}")
    print(f"  kept      {', '.join(others) or '(none)'}")
    if missing:
        print(f"  a diagnosis would still need {', '.join(missing)} (a mapping file renames channels)")
    return 0
