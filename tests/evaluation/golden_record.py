"""The evaluation's golden record: every trial result and every aggregated table of the golden spec.

``python tests/evaluation/golden_record.py`` rewrites ``golden/evaluation.json`` from the current
code: do that only for a change that is meant to alter the evaluation's figures, and say so in the
commit. The test (test_eval_golden.py beside it) recomputes both and compares every number
exactly (NaN equal to NaN). The record was first written at commit f82c439, before the evaluation's
data path was typed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from drilldiag.evaluation import aggregate, trial
from drilldiag.evaluation.records import StoredTrial
from drilldiag.evaluation.scenarios import all_runs, run_key
from drilldiag.evaluation.spec import load_spec

HERE = Path(__file__).parent / "golden"
SPEC = HERE / "golden.toml"
GOLDEN = HERE / "evaluation.json"


def trial_results() -> list[dict]:
    """Each run of the golden spec as its result file stores it (without the time it took)."""
    return [{"key": run_key(r), "run": r, "result": trial.execute(r)} for r in all_runs(load_spec(SPEC))]


def _plain(value):
    """numpy scalars as the JSON number or boolean they hold (json.dumps writes floats exactly)."""
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    raise TypeError(f"{value!r} is not JSON")


def tables(payloads: list[dict]) -> dict:
    """Every table of aggregate.summarize as records (the outcome tables too), floats exact."""
    trials = [StoredTrial.from_payload({**p, "seconds": 0.0}) for p in payloads]
    summary = aggregate.summarize(trials, load_spec(SPEC).detection_target)
    records = {stem: t.to_dict(orient="records") for stem, t in summary.items()}
    return json.loads(json.dumps(records, default=_plain, allow_nan=True))


def record() -> dict:
    payloads = json.loads(json.dumps(trial_results(), allow_nan=True))  # as read back from disk
    return {"trials": payloads, "tables": tables(payloads)}


if __name__ == "__main__":
    GOLDEN.write_text(json.dumps(record(), indent=1, allow_nan=True) + "\n", encoding="utf-8")
