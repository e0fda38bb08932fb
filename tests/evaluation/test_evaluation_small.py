"""The bundled small spec end to end: simulator, Diagnoser, scoring, tables, report, resume."""

import io
import json

import pytest

from drilldiag.cli import main
from drilldiag.evaluation import runner, trial
from drilldiag.evaluation.scenarios import all_runs
from drilldiag.evaluation.spec import load_spec

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory):
    folder = tmp_path_factory.mktemp("small")
    code = main(["evaluate", "small", "--results", str(folder), "--quiet"])
    return folder, code


def test_small_spec_runs_and_writes_tables_and_report(evaluated):
    folder, code = evaluated
    assert code == 0
    summary = json.loads((folder / "tables" / "summary.json").read_text())
    detection = {(r["variant"], r["magnitude"]): r["p_d"] for r in summary["detection"]}
    # a 300 L/min loss at 1200 L/min circulation is a quarter of the flow: every detector sees it
    for detector in ("t", "gaussian", "univariate"):
        assert detection[(f"{detector}/weibull/N150/1e-06", 300.0)] == 1.0
    fa = {r["variant"]: r for r in summary["false_alarms"]}
    assert fa["t/weibull/N150/1e-06"]["monitored_hours"] > 0.05
    assert fa["t/weibull/N150/1e-06"]["predicted_paper_per_hour"] == pytest.approx(2.4e-4)
    # both counts of the same incident-free log are reported side by side
    check = {r["variant"]: r for r in summary["consistency"]}["t/likelihood"]
    assert check["statistic_false_alarms"] >= 0 and check["diagnoser_false_alarms"] >= 0
    assert "t/likelihood (Diagnoser events)" in fa
    full_run = {(r["variant"], r["magnitude"]): r["p_d"] for r in summary["run_detection"]}
    assert ("t/likelihood", 300.0) in full_run
    report = (folder / "evaluation.md").read_text()
    assert "## The paper's claims on our data" in report
    for name in ("eval_detection.png", "eval_roc.png", "eval_false_alarms.png"):
        assert (folder / "img" / name).stat().st_size > 5000


def test_second_invocation_reuses_every_run(evaluated):
    folder, _ = evaluated
    runs = all_runs(load_spec("small"))
    line = io.StringIO()
    payloads = runner.run_all(runs, folder, trial.execute, workers=2, progress=line)
    assert len(payloads) == len(runs) and f"{len(runs)} reused" in line.getvalue()
