"""The evaluation's figures are what they were at commit f82c439: every trial result and every table of
the golden spec (golden/golden.toml), recomputed with the simulator and the Diagnoser and compared with
the record golden/evaluation.json (written by golden_record.py) exactly: floats bit for bit, NaN equal
to NaN, 0 not equal to False."""

import json
import math

import pytest
from golden_record import GOLDEN, record

from drilldiag.evaluation.records import StoredTrial

pytestmark = pytest.mark.slow


def same(a, b, where: str = "") -> list[str]:
    """Where ``a`` and ``b`` differ: floats must be equal (NaN equals NaN), bool is not a number."""
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{where}: keys {sorted(a)} != {sorted(b)}"]
        return [d for k in a for d in same(a[k], b[k], f"{where}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b, strict=True)) for d in same(x, y, f"{where}[{i}]")]
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return []
    if type(a) is not type(b) or a != b:
        return [f"{where}: {a!r} != {b!r}"]
    return []


@pytest.fixture(scope="module")
def recomputed():
    return record()


@pytest.fixture(scope="module")
def golden():
    return json.loads(GOLDEN.read_text())


def test_the_golden_spec_takes_every_path(golden):
    trials = golden["trials"]
    kinds = {(p["run"]["kind"], (p["run"]["incident"] or {}).get("position") is None) for p in trials}
    assert kinds == {("h0", True), ("incident", False), ("incident", True)}
    assert all(p["result"]["notices"] for p in golden["trials"])  # the rate calibration fails: a notice
    assert all(len(p["result"]["runs"]) == 2 for p in golden["trials"])
    assert {len(p["result"]["detection"]) for p in golden["trials"]} == {6, 12}  # the H0 log: base N_D only


def test_every_trial_result_is_the_golden_one(recomputed, golden):
    assert same(recomputed["trials"], golden["trials"], "trials") == []


def test_every_table_is_the_golden_one(recomputed, golden):
    assert same(recomputed["tables"], golden["tables"], "tables") == []


def test_result_files_written_before_the_records_read_back_unchanged(golden):
    # golden/evaluation.json holds the results as f82c439 stored them in runs/<key>.json
    for stored in golden["trials"]:
        trial = StoredTrial.from_payload({**stored, "seconds": 1.0})
        assert same(trial.result.to_dict(), stored["result"]) == []
        names = {d.variant.name for d in trial.result.detection} | {r.run.name for r in trial.result.runs}
        assert names == set(stored["result"]["detection"]) | set(stored["result"]["runs"])
