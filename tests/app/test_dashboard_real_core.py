"""The dashboard over the real core (read_log, Diagnoser, thresholds) on the first 20 minutes of the
bundled washout log: the seam hands the figure builders what they expect."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from drilldiag_app.engine import Engine
from drilldiag_app.figures import review
from drilldiag_app.views.tuning.readouts import readouts, samples_in

from drilldiag.pipeline.settings import DiagnoserSettings

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data" / "washout.csv"
pytestmark = [pytest.mark.slow, pytest.mark.skipif(not SAMPLE.exists(), reason="bundled washout log missing")]


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    folder = tmp_path_factory.mktemp("real_samples")
    frame = pd.read_csv(SAMPLE)
    frame[frame["time_s"] < 1200.0].to_csv(folder / "washout20.csv", index=False)
    (folder / "index.json").write_text(json.dumps([{"name": "w", "file": "washout20.csv", "title": "W"}]))
    engine = Engine(folder, tmp_path_factory.mktemp("real_cache"))
    key = engine.run("w", (0.0, 600.0), DiagnoserSettings())
    return engine, engine.result(key), engine.log("w")


def test_real_diagnosis_feeds_every_review_figure(real):
    _engine, result, log = real
    d = result.diagnosis
    stats = review.statistics_figure(d)
    drawn = {t.name: t.y[0] for t in stats.data if (t.name or "").startswith("Threshold") and t.yaxis == "y"}
    assert drawn["Threshold h (t-GLRT)"] == pytest.approx(review.threshold_for(d.thresholds, "g_det_t"))
    params = review.parameters_figure(log, d, result.h0_band)
    assert any((t.name or "").startswith("Actual") for t in params.data), "ref_q_washout_lpm is drawn"
    values = d.estimates["theta_d"].to_numpy(float)[(d.time_s >= 0) & (d.time_s < 600)]
    mean, sd = result.h0_band["theta_d"]
    lo, hi = mean - 3 * sd, mean + 3 * sd
    # The core's H0 mean and spread (mean ± 3σ) leave out the samples it does not monitor (settling).
    assert lo < np.nanmedian(values) < hi and hi - lo < 6 * np.nanstd(values) * 1.5
    assert len(review.measured_figure(log, d).data) >= 8


def test_real_thresholds_give_consistent_readouts(real):
    engine, result, _ = real
    d = result.diagnosis
    fits = engine.weibull_fits(result.key, "g_det_t", (900.0, 1200.0))
    g = d.statistics["g_det_t"].to_numpy(float)
    g_h0 = samples_in(d.time_s, g, result.interval_s)
    r = readouts(engine, fits.h0, fits.h1, g_h0, 3000, 10.0, 150, p_fa=1e-6)
    assert r.h == pytest.approx(fits.h0.threshold(1e-6))
    assert 0.0 <= r.p_d <= 1.0 and 0.0 <= r.empirical_exceedance <= 1.0
    g_sorted, weibull_y = engine.probability_plot(g_h0)
    F = -np.expm1(-np.exp(weibull_y))  # the plotting positions, back from the Weibull scale
    assert np.all(np.diff(g_sorted) >= 0) and 0 < F[0] < F[-1] < 1
