"""Scoring, aggregation and the report on a fake Diagnoser with known statistics (no simulator)."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from drilldiag.detection.events import EventRules, build_events
from drilldiag.detection.thresholds import WeibullFit
from drilldiag.errors import CalibrationError
from drilldiag.evaluation import aggregate, metrics, trial
from drilldiag.evaluation.records import StoredTrial, TrialResult
from drilldiag.evaluation.report import ReportMeta, write_report
from drilldiag.evaluation.scenarios import all_runs, run_key
from drilldiag.evaluation.spec import load_spec
from drilldiag.pipeline.results import Diagnosis
from drilldiag.vocabulary import DETECTION_STATISTICS

RATE_HZ = 10.0
CHANNELS = ("theta_d", "theta_b", "theta_a", "dq_hat")
NOISE = {"det_t": 1.0, "det_gauss": 1.6}  # the fake Gaussian statistic is noisier under H0


class FakeDiagnoser:
    """g under H0: smoothed chi-square noise; an incident adds a step proportional to its magnitude."""

    def __init__(self, run: dict, settings) -> None:
        self.run_, self.settings = run, settings

    def calibrate(self, log, interval):
        weibull = {k: WeibullFit(5.0, 2.0, 1, 0, 1) for k in (*NOISE, *(f"det_uni_{c}" for c in CHANNELS))}
        p_fa = self.settings.p_fa_detection
        return SimpleNamespace(
            weibull=weibull,
            thresholds={k: w.threshold(p_fa) for k, w in weibull.items()},
            settings=self.settings,
        )

    def calibrate_windows(self, log, interval, windows):
        return tuple(
            type(self)(self.run_, replace(self.settings, window_detection=w)).calibrate(log, interval)
            for w in windows
        )

    def run_many(self, log, runs):
        return [FakeDiagnoser(self.run_, settings).run(log, cal) for cal, settings in runs]

    def run(self, log, calibration) -> Diagnosis:
        t = log.time_s
        rng = np.random.default_rng(int(run_key(self.run_)[:8], 16))
        step = np.zeros(t.size)
        incident = self.run_["incident"]
        if incident is not None:
            on = (t >= incident["start_s"] + 5.0) & (t <= incident["end_s"])
            step[on] = 30.0 * incident["magnitude"] / (100.0 if incident["type"] != "bit_plugging" else 0.3)

        def trace(noise: float) -> np.ndarray:
            return np.convolve(noise * rng.chisquare(3, t.size) / 3, np.ones(10) / 10 * 4, mode="same") + step

        stats = {f"g_{k}": trace(n) for k, n in NOISE.items()}
        stats.update({f"g_det_uni_{c}": trace(1.3) for c in CHANNELS})
        detector = self.settings.detector
        key = "det_t" if detector == "univariate" else DETECTION_STATISTICS[detector]
        alarm = stats[f"g_{key}"] > calibration.thresholds[key]
        kind = incident["type"] if incident else "washout"
        types = np.where(alarm, kind, "")
        position = np.where(alarm, (incident or {}).get("position") or 0, 0)
        magnitude = np.full(t.size, (incident or {}).get("magnitude", np.nan) * 1.1)
        return Diagnosis(
            time_s=t,
            estimates=pd.DataFrame(),
            statistics=pd.DataFrame(stats),
            thresholds=calibration.thresholds,
            alarm=alarm,
            isolated_type=types,
            position=position,
            monitoring=np.ones(t.size, dtype=bool),
            rig_state=np.full(t.size, "circulating"),
            events=build_events(alarm, t, types, position, magnitude, EventRules()),
        )


def fake_execute(run: dict) -> TrialResult:
    log = SimpleNamespace(time_s=np.arange(0.0, run["duration_s"], 1 / RATE_HZ), sample_period_s=1 / RATE_HZ)
    truth = []
    if run["incident"] is not None:
        i = run["incident"]
        unit = "fraction" if i["type"] == "bit_plugging" else "lpm"
        truth = [metrics.Incident(i["type"], i["position"], i["start_s"], i["end_s"], i["magnitude"], unit)]
    return trial.diagnose_and_score(run, log, truth, lambda settings: FakeDiagnoser(run, settings))


@pytest.fixture(scope="module")
def summary():
    spec = load_spec("small")
    payloads = [StoredTrial(run_key(r), r, fake_execute(r), 1.0) for r in all_runs(spec)]
    return spec, payloads, aggregate.summarize(payloads, spec.detection_target)


def test_full_runs_and_detection_variants_follow_the_synthetic_truth(summary):
    _, _, tables = summary
    det = tables["detection"].set_index(["variant", "type", "magnitude"])["p_d"]
    assert det[("t/weibull/N150/1e-06", "lost_circulation", 300.0)] == 1.0
    assert det[("t/weibull/N150/1e-06", "lost_circulation", 30.0)] == 0.0  # +9 stays under h = 18.6
    runs = tables["run_outcomes"]
    assert set(runs["variant"]) == {"t/likelihood"}
    hit = runs[runs["detected"]]
    assert hit["type_correct"].all() and hit["magnitude_rel_error"].to_numpy() == pytest.approx(0.1)


def test_false_alarms_pool_h0_logs_and_predictions_use_the_papers_formula(summary):
    _, payloads, tables = summary
    fa = tables["false_alarms"].set_index("variant")
    h0 = [p for p in payloads if p.kind == "h0"]
    for name in ("t/weibull/N150/1e-06", "gaussian/weibull/N150/1e-04"):
        counts = [d.false_alarms for p in h0 for d in p.result.detection if d.variant.name == name]
        assert len(counts) == len(h0)
        assert fa.loc[name, "false_alarms"] == sum(c.false_alarms for c in counts)
        assert fa.loc[name, "monitored_hours"] == pytest.approx(sum(c.monitored_s for c in counts) / 3600)
    assert fa.loc["t/weibull/N150/1e-06", "predicted_paper_per_hour"] == pytest.approx(1e-6 * 36000 / 150)
    assert (
        fa.loc["gaussian/weibull/N150/1e-06", "false_alarms"]
        >= fa.loc["t/weibull/N150/1e-06", "false_alarms"]
    )
    # the statistic-based count equals the fake Diagnoser's own events (same threshold, same merge rule)
    check = tables["consistency"].set_index("variant")
    assert (
        check.loc["t/likelihood", "diagnoser_false_alarms"]
        == check.loc["t/likelihood", "statistic_false_alarms"]
    )


def test_product_table_splits_the_diagnosers_own_false_alarms_by_noise_and_pools_them(summary):
    _, _, tables = summary
    product = tables["product"].set_index(["variant", "noise_scale"])
    fa = tables["false_alarms"].set_index("variant")
    pooled = product.loc[("t/likelihood", "all")]
    assert pooled["false_alarms"] == fa.loc["t/likelihood (Diagnoser events)", "false_alarms"]
    assert pooled["monitored_hours"] == pytest.approx(
        fa.loc["t/likelihood (Diagnoser events)", "monitored_hours"]
    )
    per_noise = product.drop(index=("t/likelihood", "all"))
    assert per_noise["false_alarms"].sum() == pooled["false_alarms"]
    runs = tables["run_outcomes"]
    assert pooled["p_d"] == pytest.approx(runs[runs["variant"] == "t/likelihood"]["detected"].mean())


def test_a_window_whose_thresholds_fail_is_noted_and_the_others_are_scored():
    class Failing(FakeDiagnoser):
        def calibrate(self, log, interval):
            if self.settings.window_detection == 50:
                raise CalibrationError("no H0 value of g above zero")
            return super().calibrate(log, interval)

    run = {**all_runs(load_spec("small"))[0], "windows": [50, 150]}
    log = SimpleNamespace(time_s=np.arange(0.0, run["duration_s"], 1 / RATE_HZ), sample_period_s=1 / RATE_HZ)
    out = trial.diagnose_and_score(run, log, [], lambda settings: Failing(run, settings))
    assert [n for n in out.notices if "N_D=50" in n and "above zero" in n]
    names = [d.variant.name for d in out.detection]
    assert any("/N150/" in k for k in names) and not any("/N50/" in k for k in names)
    assert {r.run.name for r in out.runs} == {"t/likelihood"}


def test_roc_at_factor_one_is_the_operating_point(summary):
    _, _, tables = summary
    roc, fa = tables["roc"], tables["false_alarms"].set_index("variant")
    for name, curve in roc.groupby("variant"):
        at_one = curve.iloc[(curve["factor"] - 1.0).abs().argmin()]
        assert at_one["factor"] == pytest.approx(1.0)
        assert at_one["false_alarms_per_hour"] == pytest.approx(fa.loc[name, "measured_per_hour"])
        # not monotone in general: a higher level can split one event into two; the ends are ordered
        assert curve["false_alarms_per_hour"].iloc[0] >= curve["false_alarms_per_hour"].iloc[-1]


def test_report_writes_markdown_and_pngs(summary, tmp_path):
    spec, payloads, tables = summary
    meta = ReportMeta(
        runs=len(payloads),
        planned_runs=len(payloads) + 1,
        incident_runs=3,
        h0_runs=1,
        simulated_hours=1.0,
        wall_minutes=0.1,
        compute_minutes=0.2,
        workers=2,
        results="x",
    )
    images = write_report(tables, spec, meta, tmp_path / "evaluation.md", tmp_path / "img")
    text = (tmp_path / "evaluation.md").read_text()
    assert "## The paper's claims on our data" in text and "Partial evaluation" in text
    assert len(images) >= 5
    for image in images:
        assert image.stat().st_size > 5000 and f"img/{image.name}" in text
    aggregate.write_tables(tables, tmp_path / "tables")
    assert (tmp_path / "tables" / "summary.json").exists() and (
        tmp_path / "tables" / "detection.csv"
    ).exists()


def test_localization_accuracy_counts_right_wrong_and_not_located_per_size_and_segment():
    """Brute force on a hand-made outcome table: per run × type × size (or segment) the three shares
    are the counts over the detected, position-scored incidents, and they sum to one."""
    rows = [
        # detected, position_scored, true position, located position, size
        (True, True, 1, 1, 100.0),
        (True, True, 1, 2, 100.0),
        (True, True, 1, None, 100.0),
        (True, True, 2, 2, 250.0),
        (False, True, 2, None, 250.0),  # missed: not scored
        (True, False, None, None, 250.0),  # no true position: not scored
    ]
    outcomes = pd.DataFrame(
        [
            {
                "variant": "t/likelihood",
                "type": "lost_circulation",
                "detected": d,
                "position_scored": s,
                "position": p,
                "located_position": loc,
                "position_correct": (loc == p) if s and d else None,
                "magnitude": size,
            }
            for d, s, p, loc, size in rows
        ]
    )
    by_size = aggregate.localization_accuracy(outcomes, "magnitude").set_index("magnitude")
    assert by_size.loc[100.0, ["detected", "right", "wrong", "not_located"]].tolist() == pytest.approx(
        [3, 1 / 3, 1 / 3, 1 / 3]
    )
    assert by_size.loc[250.0, ["detected", "right", "wrong", "not_located"]].tolist() == [1, 1.0, 0.0, 0.0]
    by_segment = aggregate.localization_accuracy(outcomes, "position").set_index("position")
    assert by_segment.loc[2.0, "detected"] == 1 and by_segment.loc[1.0, "wrong"] == pytest.approx(1 / 3)


def test_the_report_has_the_localization_accuracy_section(summary, tmp_path):
    spec, _, tables = summary
    meta = ReportMeta(1, 1, 1, 0, 1.0, 0.1, 0.1, 1, "x")
    images = write_report(tables, spec, meta, tmp_path / "evaluation.md", tmp_path / "img")
    text = (tmp_path / "evaluation.md").read_text()
    assert "## Localization accuracy per type, size and segment" in text
    assert any(i.name.startswith("eval_localization_") for i in images)
