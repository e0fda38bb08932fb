"""``drilldiag validate LOG [--mapping M] [--well W]``: read a log as the diagnosis would, and report.

Prints every notice of the reader (resampling, bridged gaps, segments, defaults) and a summary: rows,
sampling period, duration, segments, channels. Exit 0 when the log is usable; a log that fails
validation prints ``error: ...`` naming file, column and row, and exits 2.
"""

from __future__ import annotations

import argparse

from drilldiag.logs import columns, read_log


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", help="log file (.csv, .parquet or .las)")
    parser.add_argument("--mapping", help="mapping TOML that renames channels and states units")
    parser.add_argument("--well", help="well TOML (default: the bundled flow loop)")


def run(args: argparse.Namespace) -> int:
    log = read_log(args.log, mapping=args.mapping, well=args.well)
    for notice in log.notices:
        print(f"notice: {notice}")
    t = log.time_s
    canonical = [c for c in columns.canonical(log.n_annulus) if c in log.frame]
    others = [c for c in log.frame.columns if c not in canonical]
    print(f"{log.source}: usable")
    print(f"  rows      {len(log)} at {log.sample_period_s:g} s ({1 / log.sample_period_s:g} Hz)")
    print(f"  time      {t[0]:g} s to {t[-1]:g} s ({(t[-1] - t[0]) / 60:.1f} min)")
    spans = ", ".join(f"{t[a]:g}-{t[b - 1]:g} s" for a, b in log.segments)
    print(f"  segments  {len(log.segments)}: {spans}")
    print(f"  bridged   {int(log.bridged.sum())} rows")
    print(f"  channels  {', '.join(canonical)}")
    print(f"  layout    {log.layout.describe()}")
    if log.pulsed:
        print(f"  pulsed    {', '.join(log.pulsed)} (mud pulse: own samples only)")
    print(f"  kept      {', '.join(others) or '(none)'}")
    return 0
