"""Fingerprints of the bundled samples' diagnoses, to hold the pipeline bit-identical across refactors.

``python tests/pipeline/golden_fingerprint.py`` rewrites ``golden/samples.json`` from the current code:
do that only for a change that is meant to alter the diagnosis, and say so in the commit. The test
(test_bundled_cases.py beside it) compares every number exactly: events, thresholds, and the sum,
sum of squares and NaN count of every per-sample column (estimates and statistics), for the default run
and for the other detectors and rules a run may choose without recalibrating.
"""

from __future__ import annotations

import functools
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from drilldiag import Calibration, Diagnoser, DiagnoserSettings, load_well, read_log

HERE = Path(__file__).parent
SAMPLES = HERE.parents[1] / "sample_data"
GOLDEN = HERE / "golden" / "samples.json"
#: Run-time variants (no recalibration): the default first.
VARIANTS = (
    {},
    {"detector": "gaussian"},
    {"detector": "univariate"},
    {"isolation": "paper"},
    {"signature_set": "paper"},
)


def _column_digest(values: np.ndarray) -> list:
    v = np.asarray(values, dtype=float)
    finite = v[np.isfinite(v)]
    return [float(finite.sum()), float((finite**2).sum()), int(np.isnan(v).sum())]


def case_names() -> list[str]:
    return [entry["name"] for entry in json.loads((SAMPLES / "index.json").read_text())]


def fingerprint(name: str) -> dict:
    """Events, thresholds and per-column digests of every variant's diagnosis of one bundled case."""
    return calibrated_fingerprint(name)[1]


@functools.cache
def calibrated_fingerprint(name: str) -> tuple[Calibration, dict]:
    """(the case's default calibration on its truth file's interval, :func:`fingerprint`), made once per
    process: tests of other files that need the same calibration share it (in the case's xdist group)."""
    entry = next(e for e in json.loads((SAMPLES / "index.json").read_text()) if e["name"] == name)
    path = SAMPLES / entry["file"]
    truth = json.loads(path.with_name(path.stem + ".truth.json").read_text())
    well = load_well()
    log = read_log(path, well=well)
    base = DiagnoserSettings()
    diagnoser = Diagnoser(well, base)
    calibration = diagnoser.calibrate(log, tuple(truth["calibration"]))
    runs = [(calibration, replace(base, **v)) for v in VARIANTS]
    out = {}
    for variant, diagnosis in zip(VARIANTS, diagnoser.run_many(log, runs), strict=True):
        key = ",".join(f"{k}={v}" for k, v in variant.items()) or "default"
        out[key] = {
            "events": [e.to_dict() for e in diagnosis.events],
            "thresholds": {k: float(v) for k, v in sorted(diagnosis.thresholds.items())},
            "estimates": {c: _column_digest(diagnosis.estimates[c]) for c in diagnosis.estimates.columns},
            "statistics": {c: _column_digest(diagnosis.statistics[c]) for c in diagnosis.statistics.columns},
            "alarms": int(np.sum(diagnosis.alarm)),
            "monitoring": int(np.sum(diagnosis.monitoring)),
            "positions": int(np.sum(diagnosis.position)),
        }
    return calibration, out


if __name__ == "__main__":
    names = sys.argv[1:] or case_names()
    GOLDEN.write_text(json.dumps({n: fingerprint(n) for n in names}, indent=1, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN} ({len(names)} cases)")
