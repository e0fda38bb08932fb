"""``drilldiag batch DIR --out OUT [--scheduler ADDRESS | --workers N]``: diagnose every log of a folder.

Every log under DIR with its sidecars (:mod:`drilldiag.library`), each on a Dask worker
(:mod:`drilldiag.fleet`): ``OUT/NAME.json`` per log, as ``drilldiag diagnose --json`` writes it, and
``OUT/summary.csv`` with one row per log (events, detections and false alarms where a truth file exists,
runtime, status and error). A log that fails is a ``failed`` row; the others go on. The exit status is
1 when any log failed.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from functools import partial
from pathlib import Path

from tqdm import tqdm

from drilldiag.commands.diagnose import add_settings_arguments, settings_from_args
from drilldiag.commands.output import write_text
from drilldiag.errors import ConfigError
from drilldiag.fleet.batch import FAILED, SUMMARY_COLUMNS, BatchSettings, diagnose_entry, output_names
from drilldiag.fleet.executor import ClusterChoice, FleetExecutor
from drilldiag.library import scan_library

SUMMARY = "summary.csv"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", metavar="DIR", help="folder of logs (sub-folders included) and sidecars")
    parser.add_argument("--out", required=True, type=Path, help="folder for NAME.json and summary.csv")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    where.add_argument(
        "--workers", type=int, metavar="N", help="local Dask cluster of N processes (default: the cores)"
    )
    parser.add_argument(
        "--settle-s", type=float, default=30.0, help="settle time of the scoring's grace period (s)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_settings_arguments(parser)


def _write_summary(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=SUMMARY_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def run(args: argparse.Namespace) -> int:
    root = Path(args.folder)
    entries = scan_library(root)
    if not entries:
        raise ConfigError(f"{root}: no log files (.csv, .parquet, .las, .xml) in this folder")
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out {out}: cannot create the folder ({exc.strerror})") from None
    choice = ClusterChoice(args.scheduler, args.workers)
    settings = BatchSettings(settings_from_args(args), args.settle_s)
    names = output_names(entries, root)
    rows: list[dict | None] = [None] * len(entries)
    print(f"batch: {len(entries)} logs on a {choice.describe()}", file=sys.stderr)
    with (
        FleetExecutor(choice) as executor,
        tqdm(total=len(entries), unit="log", disable=args.quiet, file=sys.stderr) as bar,
    ):
        for i, result in executor.map(partial(diagnose_entry, settings=settings), entries):
            row = result.row
            if result.payload is not None:
                target = out / f"{names[i]}.json"
                write_text(target, json.dumps(result.payload, indent=2), "--out")
                row["json"] = target.name
            rows[i] = row
            bar.update()
    done = [r for r in rows if r is not None]
    _write_summary(out / SUMMARY, done)
    failed = [r for r in done if r["status"] == FAILED]
    for r in failed:
        print(f"failed: {r['log']}: {r['error']}", file=sys.stderr)
    diagnosed = len(done) - len(failed)
    print(f"wrote {out / SUMMARY} ({diagnosed} logs diagnosed, {len(failed)} failed)", file=sys.stderr)
    return 1 if failed else 0
