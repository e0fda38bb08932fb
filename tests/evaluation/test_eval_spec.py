"""Evaluation specs: bundled files parse, errors name the key, runs are stable and resumable."""

import io
import json
from importlib import resources

import numpy as np
import pytest

from drilldiag.errors import ConfigError
from drilldiag.evaluation import runner
from drilldiag.evaluation.scenarios import (
    all_runs,
    h0_runs,
    incident_runs,
    operational_changes,
    run_key,
    transient_incident_runs,
)
from drilldiag.evaluation.spec import OperatingPoint, load_spec
from drilldiag.evaluation.trial import scenario_for


def test_bundled_specs_load_and_the_full_one_has_100_h0_hours():
    small, full = load_spec("small"), load_spec("full")
    assert small.name == "small" and full.name == "full"
    runs = h0_runs(full)
    hours = sum(r["duration_s"] - r["calibration"][1] for r in runs) / 3600.0
    assert sum(r["duration_s"] for r in runs) / 3600.0 >= 100.0
    assert hours > 80.0  # test time after calibration; pump stops and settling take some of the rest
    assert ("t", "likelihood") in full.runs and set(full.detectors) == {"t", "gaussian", "univariate"}
    assert len(full.windows) * len(full.p_fas) == 9


def test_incident_grid_is_the_full_product():
    spec = load_spec("full")
    runs = incident_runs(spec)
    per_config = len(spec.seeds) * len(spec.noise_scales) * len(spec.operating_points)
    assert len(runs) == per_config * sum(len(g.positions) * len(g.magnitudes) for g in spec.incidents)
    assert len({run_key(r) for r in runs}) == len(runs)


def test_h0_runs_diagnose_every_full_run_at_the_base_window_with_their_own_localization_window():
    spec = load_spec("full")
    run = h0_runs(spec)[0]
    assert run["runs"] == [list(r) for r in spec.runs] and run["windows"] == [spec.settings.window_detection]
    assert {d for d, _ in spec.runs} == {"t", "gaussian", "univariate"}
    assert {i for _, i in spec.runs} == {"likelihood", "paper"} and spec.runs[0] == ("t", "likelihood")
    assert run["settings"]["window_localization"] == spec.detection_only_window_localization
    assert run["p_fas"] == list(spec.p_fas)
    incident = incident_runs(spec)[0]
    assert incident["runs"] == [list(r) for r in spec.runs] and incident["windows"] == list(spec.windows)


def test_interleaving_spreads_h0_logs_and_takes_types_in_turn():
    spec = load_spec("full")
    runs = all_runs(spec)
    both = h0_runs(spec) + incident_runs(spec) + transient_incident_runs(spec)
    assert sorted(map(run_key, runs)) == sorted(map(run_key, both))
    first = [r["incident"]["type"] for r in runs[:12] if r["incident"] is not None]
    assert len(set(first)) == len(spec.incidents)
    kinds = [r["kind"] for r in runs]
    assert kinds[:3] == ["h0", "incident", "incident"]


def test_operational_changes_are_seeded_ordered_and_inside_the_log():
    op = OperatingPoint("x", 1000.0, 20.0)
    a = operational_changes(op, 7, 900.0, 7000.0, 3, 3, 1)
    assert a == operational_changes(op, 7, 900.0, 7000.0, 3, 3, 1)
    assert a != operational_changes(op, 8, 900.0, 7000.0, 3, 3, 1)
    pump, choke = a
    times = [c["time_s"] for c in pump]
    assert times == sorted(times) and times[0] >= 900.0 and times[-1] < 7000.0
    assert sum(c["flow_lpm"] == 0.0 for c in pump) == 1 and len(pump) == 5 and len(choke) == 3
    assert all(12.0 <= c["set_point_bar"] <= 28.0 for c in choke)


def test_spec_errors_name_the_key(tmp_path):
    bad = tmp_path / "bad.toml"
    small = resources.files("drilldiag.evaluation") / "specs" / "small.toml"
    text = small.read_text()
    bad.write_text(text.replace('type = "lost_circulation"', 'type = "stuck_pipe"'))
    with pytest.raises(ConfigError, match=r"\[\[incidents\]\] #1.*'type'.*stuck_pipe"):
        load_spec(bad)
    bad.write_text(text.replace("window_detection = 150", "window_detection = 1"))
    with pytest.raises(ConfigError, match="window_detection"):
        load_spec(bad)
    bad.write_text(text.replace('runs = ["t/likelihood"]', 'runs = ["t/bayes"]'))
    with pytest.raises(ConfigError, match=r"runs.*t/bayes"):
        load_spec(bad)
    bad.write_text(text.replace('runs = ["t/likelihood"]', "runs = []"))
    with pytest.raises(ConfigError, match=r"runs.*at least one"):
        load_spec(bad)
    bad.write_text(text.replace("windows = [150]", "windows = [50]"))
    with pytest.raises(ConfigError, match=r"\[detectability\].*'windows'.*150"):
        load_spec(bad)
    bad.write_text(text.replace("p_fa = [1e-4, 1e-6]", "p_fa = [1e-4]"))
    with pytest.raises(ConfigError, match=r"\[detectability\].*'p_fa'.*1e-06"):
        load_spec(bad)
    with pytest.raises(ConfigError, match="no such file"):
        load_spec(tmp_path / "missing.toml")


def square(run):
    return {"value": run["x"] ** 2}


def test_runner_resumes_without_redoing_finished_runs(tmp_path):
    runs = [{"x": i} for i in range(5)]
    first = runner.run_all(runs[:3], tmp_path, square, workers=2, progress=io.StringIO())
    assert [p["result"]["value"] for p in first] == [0, 1, 4]
    stamps = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "runs").iterdir()}
    line = io.StringIO()
    second = runner.run_all(runs, tmp_path, square, workers=1, progress=line)
    assert [p["result"]["value"] for p in second] == [0, 1, 4, 9, 16]
    assert "3 reused" in line.getvalue() and "5/5 runs" in line.getvalue()
    for path in (tmp_path / "runs").iterdir():
        if path.name in stamps:
            assert path.stat().st_mtime_ns == stamps[path.name]
    assert json.loads(runner.result_path(tmp_path, runs[4]).read_text())["run"] == {"x": 4}
    assert not list((tmp_path / "runs").glob("*.tmp*"))


def test_report_only_without_finished_runs_is_a_plain_error(tmp_path, capsys):
    from drilldiag.cli import main

    assert main(["evaluate", "small", "--results", str(tmp_path), "--report-only"]) == 2
    assert "no finished runs of spec 'small'" in capsys.readouterr().err


def fail_on_three(run):
    if run["x"] == 3:
        raise ValueError("run 3 broke")
    return {"value": run["x"]}


def test_a_failing_run_stops_the_evaluation_and_leaves_the_others_stored(tmp_path):
    runs = [{"x": i} for i in range(5)]
    with pytest.raises(ValueError, match="run 3 broke"):
        runner.run_all(runs, tmp_path, fail_on_three, workers=2, progress=None)
    assert not runner.result_path(tmp_path, runs[3]).exists()
    assert len(runner.finished(runs, tmp_path)) >= 1


def _at(points):
    """The schedule's value at a time (linear between breakpoints, as the simulator reads it)."""
    times, values = zip(*points, strict=True)
    return lambda t: float(np.interp(t, times, values))


def test_transient_incident_runs_put_the_onset_inside_the_transient():
    """scenarios.transient_changes: mid-way along a 20 s ramp to 1.25 (0.75) times the flow, 15 s after a
    40 s restart ramp, mid-way along a 10 s set-point move to 1.4 times the set-point."""
    spec = load_spec("full")
    runs = transient_incident_runs(spec)
    assert {r["onset_context"] for r in runs} == {"ramp_up", "ramp_down", "restart", "setpoint"}
    assert len(runs) == 4 * len(spec.incidents) * len(spec.noise_scales) * len(spec.operating_points)
    assert {r["kind"] for r in runs} == {"transient"}
    for run in runs:
        scenario = scenario_for(run)
        onset = run["incident"]["start_s"]
        assert onset == spec.incident_log.calibration_s + 240.0
        q = run["operating_point"]["pump_flow_lpm"]
        p = run["operating_point"]["choke_pressure_bar"]
        pump_at = _at(scenario.pump_lpm)
        choke_at = _at(scenario.choke_setpoint_bar)
        curve, value = {
            "ramp_up": (pump_at, 1.125 * q),
            "ramp_down": (pump_at, 0.875 * q),
            "restart": (pump_at, q * 15.0 / 40.0),
            "setpoint": (choke_at, 1.2 * p),
        }[run["onset_context"]]
        assert curve(onset) == pytest.approx(value)
        start = spec.incident_log.calibration_s
        assert pump_at(start) == q and choke_at(start) == p
        if run["onset_context"] == "restart":
            assert pump_at(onset - 16.0) == 0.0
    # The steady incident logs are what they were: no context, no operating change.
    assert all("onset_context" not in r and not r["pump_changes"] for r in incident_runs(spec))


def test_the_steps_context_puts_the_onset_mid_way_along_the_third_of_five_steps_90_s_apart():
    """transients.toml's "steps" logs: 20 s steps between the flow and 1.25 times it every 90 s (up, down,
    up, down, up), the onset mid-way along the third, the first after calibration, the last before the
    log ends."""
    spec = load_spec(str(resources.files("drilldiag.evaluation") / "specs" / "transients.toml"))
    runs = [r for r in transient_incident_runs(spec) if r["onset_context"] == "steps"]
    assert len(runs) == len(spec.incidents)
    for run in runs:
        scenario = scenario_for(run)
        onset, q = run["incident"]["start_s"], run["operating_point"]["pump_flow_lpm"]
        pump_at = _at(scenario.pump_lpm)
        assert [c["time_s"] for c in run["pump_changes"]] == [onset - 10.0 + 90.0 * k for k in range(-2, 3)]
        for k in range(-2, 3):  # mid-way along every step, and at its level 10 s after it
            assert pump_at(onset + 90.0 * k) == pytest.approx(1.125 * q)
            assert pump_at(onset + 90.0 * k + 10.0) == pytest.approx(1.25 * q if k % 2 == 0 else q)
        assert run["pump_changes"][0]["time_s"] > spec.incident_log.calibration_s
        assert run["pump_changes"][-1]["time_s"] + 20.0 < scenario.duration_s
