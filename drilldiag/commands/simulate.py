"""`drilldiag simulate SCENARIO -o LOG.csv|LOG.parquet`: run a scenario file, write the log and its truth."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from drilldiag.commands.output import output_path
from drilldiag.simulate import load_scenario, simulate, write_log
from drilldiag.well import load_well


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", type=Path, help="scenario TOML file (schedule, incidents, noise, seed)")
    parser.add_argument(
        "-o",
        "--output",
        type=Path,
        required=True,
        help="log to write, .csv or .parquet; NAME.truth.json is written beside it",
    )
    parser.add_argument(
        "--well", type=Path, default=None, help="well TOML file (default: the bundled flow loop)"
    )
    parser.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    output_path(args.output, "--output")
    scenario = load_scenario(args.scenario)
    if args.seed is not None:
        scenario = replace(scenario, seed=args.seed)
    well = load_well(args.well)
    result = simulate(scenario, well=well, progress=not args.quiet)
    path = write_log(result, args.output)
    truth = path.with_name(path.name[: -len(path.suffix)] + ".truth.json")
    print(f"wrote {path} ({len(result.frame)} samples) and {truth}")
    return 0
