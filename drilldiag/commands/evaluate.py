"""``drilldiag evaluate [SPEC]``: Monte Carlo evaluation of the detectors on simulated scenarios.

SPEC is a bundled spec name (``small``, ``full``; default ``full``) or a TOML file. Results go to
``results/evaluation/<spec name>/`` (one JSON per finished run, so an interrupted evaluation resumes;
aggregated tables as CSV and ``summary.json``); the report goes to ``docs/evaluation.md`` with plots in
``docs/img/`` for the full spec, beside the results otherwise.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from drilldiag.errors import DrilldiagError
from drilldiag.evaluation import aggregate, runner, trial
from drilldiag.evaluation.records import StoredTrial
from drilldiag.evaluation.report import ReportMeta, write_report
from drilldiag.evaluation.scenarios import h0_runs, incident_runs, interleave, transient_incident_runs
from drilldiag.evaluation.spec import load_spec
from drilldiag.fleet.executor import ClusterChoice, FleetExecutor

#: The cost of the last invocation that executed runs, in the results folder.
LAST_INVOCATION = "last_invocation.json"


class EvaluationError(DrilldiagError):
    """Nothing to evaluate or report on."""


def _code_version() -> str:
    """The git commit the evaluation ran on (with "+changes" for a dirty tree), or "unknown"."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        )
        dirty = subprocess.run(["git", "status", "--porcelain", "drilldiag"], capture_output=True, text=True)
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head.stdout.strip() + ("+changes" if dirty.stdout.strip() else "")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "spec", nargs="?", default="full", help="bundled spec name (small, full) or a TOML file"
    )
    parser.add_argument(
        "--results", type=Path, help="results folder (default results/evaluation/<spec name>)"
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2: both cores)")
    parser.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on this Dask cluster (tcp://host:port) instead"
    )
    parser.add_argument("--report", type=Path, help="markdown report path (default: see above)")
    parser.add_argument("--only", choices=("h0", "incident"), help="run only incident-free or incident logs")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="run nothing: tables and report from the runs already finished (a partial evaluation says so)",
    )


def _run_or_reuse(args: argparse.Namespace, runs: list[dict], results: Path, started: float) -> list[dict]:
    """The stored payloads of every run: the finished ones only with ``--report-only``; otherwise the
    missing ones are executed first and what that cost goes to ``last_invocation.json``."""
    if args.report_only:
        return runner.finished(runs, results)
    reused = sum(runner.result_path(results, r).exists() for r in runs)
    progress = None if args.quiet else sys.stderr
    if args.scheduler:
        with FleetExecutor(ClusterChoice(scheduler=args.scheduler)) as executor:
            payloads = runner.run_all(runs, results, trial.execute, progress=progress, mapper=executor.map)
    else:
        payloads = runner.run_all(runs, results, trial.execute, workers=args.workers, progress=progress)
    # What `make evaluate` costs is read from here by later --report-only reports too.
    timing = {
        "executed_runs": len(payloads) - reused,
        "reused_runs": reused,
        "wall_minutes": (time.monotonic() - started) / 60.0,
        "workers": args.workers,
        "scheduler": args.scheduler,
        "code": _code_version(),
        "finished": time.strftime("%Y-%m-%d %H:%M %Z"),
    }
    if timing["executed_runs"]:
        (results / LAST_INVOCATION).write_text(json.dumps(timing, indent=1), encoding="utf-8")
    return payloads


def _report_path(args: argparse.Namespace, spec_name: str, results: Path) -> Path:
    if args.report is not None:
        return args.report
    if spec_name == "full":
        return Path("docs") / "evaluation.md"
    return results / "evaluation.md"


def _meta(
    args: argparse.Namespace, trials: list[StoredTrial], planned: int, results: Path, started: float
) -> ReportMeta:
    last = results / LAST_INVOCATION
    return ReportMeta(
        runs=len(trials),
        planned_runs=planned,
        incident_runs=sum(t.kind == "incident" for t in trials),
        h0_runs=sum(t.kind == "h0" for t in trials),
        transient_runs=sum(t.kind == "transient" for t in trials),
        simulated_hours=sum(t.run["duration_s"] for t in trials) / 3600.0,
        wall_minutes=(time.monotonic() - started) / 60.0,
        compute_minutes=sum(t.seconds for t in trials) / 60.0,
        workers=args.workers,
        results=str(results),
        code=_code_version(),
        report_only=args.report_only,
        last_invocation=json.loads(last.read_text(encoding="utf-8")) if last.exists() else None,
    )


def run(args: argparse.Namespace) -> int:
    spec = load_spec(args.spec)
    results = args.results or Path("results") / "evaluation" / spec.name
    h0, incidents = h0_runs(spec), incident_runs(spec) + transient_incident_runs(spec)
    runs = interleave(h0 if args.only != "incident" else [], incidents if args.only != "h0" else [])
    started = time.monotonic()
    payloads = _run_or_reuse(args, runs, results, started)
    if not payloads:
        raise EvaluationError(f"{results}: no finished runs of spec '{spec.name}' to report on")
    trials = [StoredTrial.from_payload(p) for p in payloads]
    tables = aggregate.summarize(trials, spec.detection_target)
    aggregate.write_tables(tables, results / "tables")
    report = _report_path(args, spec.name, results)
    meta = _meta(args, trials, len(runs), results, started)
    images = write_report(tables, spec, meta, report, report.parent / "img")
    print(
        f"evaluate: {len(payloads)} runs; tables in {results / 'tables'}; "
        f"report {report} ({len(images)} plots)"
    )
    return 0
