"""docs/method.md's decision rules seen through the Diagnoser: isolation period, localization margin,
localization only while alarmed, the magnitude physics, the documented defaults, and no false alarm on
fresh incident-free data.

The magnitudes are checked on the observer's own model (simulate_model2 of tests/model2.py) with an incident
made by changing θ at a known time: the log is the loss-free head of the shared log (conftest.py) with
a tail simulated from steady state at the changed θ. The truth is derived from the change, not from
drilldiag's formulas: a plugging of area fraction a multiplies θ_b by 1/(1 − a)² (orifice, θ_b ∝ 1/A²);
a washout leaking L L/min at pump flow q_p leaves the bit q_p − L, which the observer reads as θ_b times
((q_p − L)/q_p)² (θ_b ∝ q_bit²); a pack-off adding Δ bar (at 1000 L/min) to one annulus segment adds
Δ·(q_p/1000)² bar at q_p (quadratic friction; the simulated Darcy factor's Reynolds dependence takes
under 1 % off that at 1200 L/min).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from model2 import Noise, Operation, simulate_model2

from drilldiag.detection import isolation
from drilldiag.detection.events import ReportingFloors
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.logs.log import Log
from drilldiag.pipeline.decision import Judge
from drilldiag.pipeline.settings import DiagnoserSettings

PUMP_LPM = 1200.0
ONSET_S = 700.0  # the shared log is loss-free before 700 s (conftest.py)
NOISE = Noise(0.03, 3.0)  # as the shared log
WATCH_FROM_S = 600.0  # the runs below diagnose from 600 s on: monitoring from 660 s (30 s + 30 s)


def _operation(loss_lpm: float = 0.0) -> Operation:
    return Operation(
        pump_lpm=lambda t: PUMP_LPM, choke_setpoint_bar=lambda t: 15.0, loss_lpm=lambda t: loss_lpm
    )


def _incident_log(well, loss_log, theta, seed: int, loss_lpm: float = 0.0) -> Log:
    """The shared log before ONSET_S, then 200 s simulated from steady state with θ (and a loss) changed."""
    head = loss_log.slice_time(WATCH_FROM_S, ONSET_S).frame
    tail = simulate_model2(
        well, physics_friction_model(well), theta, _operation(loss_lpm), 200.0, noise=NOISE, seed=seed
    ).frame.copy()
    tail["time_s"] += ONSET_S
    frame = pd.concat([head, tail], ignore_index=True)
    n = len(frame)
    return Log(frame=frame, source="spliced.csv", n_annulus=well.n_annulus, sample_period_s=0.1,
               segments=((0, n),), bridged=np.zeros(n, bool))  # fmt: skip


def _run(calibrated, log):
    diagnoser, calibration = calibrated
    return diagnoser.run(log, calibration)


def _alarm_runs(diagnosis) -> list[tuple[int, int]]:
    """[start, stop) runs where the t-GLRT is above its threshold (the samples decide() is asked about)."""
    g = diagnosis.statistics["g_det_t"].to_numpy()
    above = np.nan_to_num(g, nan=-np.inf) > diagnosis.thresholds["det_t"]
    edges = np.diff(np.r_[0, above.astype(int), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True))


@pytest.fixture(scope="module")
def watched(loss_log):
    """The shared log from 600 s: the loss at 700 s, monitoring from 660 s."""
    return loss_log.slice_time(WATCH_FROM_S, 1e9)


# ----------------------------------------------------------------------------- defaults of method.md


def test_the_documented_defaults():
    """method.md: N_D = 150 (stage 5), N_I = 400 (stage 8); the likelihood isolation and the physics
    signatures are the defaults (stage 7); P_FA of the detection is the paper's 1e-6."""
    s = DiagnoserSettings()
    assert (s.window_detection, s.window_localization) == (150, 400)
    assert (s.isolation, s.signature_set, s.detector, s.threshold_method) == (
        "likelihood",
        "physics",
        "t",
        "weibull",
    )
    assert s.p_fa_detection == 1e-6
    assert s.min_window == 0  # method.md, Known limits: "min_window (Ñ) defaults to 0 as in the paper"


# ---------------------------------------------------------------------------- isolation every 0.5 s


def test_types_are_re_decided_every_half_second_of_an_alarm(calibrated, watched, monkeypatch):
    """method.md: "Types are re-decided every 0.5 s of an alarm": one likelihood isolation per started
    5 samples (10 Hz) of each unbroken alarm, and the decision is held in between."""
    calls = []
    real = isolation.isolate_likelihood
    monkeypatch.setattr(isolation, "isolate_likelihood", lambda *a, **k: calls.append(1) or real(*a, **k))
    diagnosis = _run(calibrated, watched)
    runs = _alarm_runs(diagnosis)
    assert sum(b - a for a, b in runs) > 500  # the loss alarms for minutes
    assert len(calls) == sum(-(-(b - a) // 5) for a, b in runs)
    decided = list(zip(diagnosis.isolated_type, diagnosis.position, strict=True))
    for a, b in runs:
        for block in range(a, b, 5):
            shown = {d for d in decided[block : min(block + 5, b)] if d[0]}
            assert len(shown) <= 1  # held for the half second (or dropped under a reporting floor)


# ---------------------------------------------------------------------------- localization margin


@pytest.fixture(scope="module")
def with_margin(calibrated, watched):
    """Diagnoses of the loss where the localization rule's margin is forced to a value."""

    def run(margin: float):
        real = isolation.isolate_segments
        asked = []

        def forced(*args, **kwargs):
            choice = real(*args, **kwargs)
            asked.append(choice.position)
            return dataclasses.replace(choice, runner_up=choice.score - margin)

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(isolation, "isolate_segments", forced)
            return _run(calibrated, watched), asked

    return run


def test_a_position_within_3_nats_of_the_next_is_not_reported(with_margin):
    """method.md: "A position is reported only when it beats the next by 3 nats (likelihood ratio 20)"."""
    diagnosis, asked = with_margin(2.9)
    assert len(asked) > 20  # the rule was asked, and said no each time
    assert not (diagnosis.position > 0).any()
    assert all(e.position is None for e in diagnosis.events)


def test_a_position_more_than_3_nats_ahead_is_reported(with_margin):
    diagnosis, asked = with_margin(3.1)
    located = diagnosis.position[diagnosis.position > 0]
    assert len(located) > 0 and set(located) <= set(asked)
    (loss,) = [e for e in diagnosis.events if e.type == "lost_circulation"]
    assert loss.position == 1


# ---------------------------------------------------------------------- localization while alarmed


def test_localization_is_computed_only_while_alarmed(diagnosis):
    """method.md: the N_I GLRT "is computed exactly on alarmed stretches only ... and is NaN elsewhere"."""
    g_det = diagnosis.statistics["g_det_t"].to_numpy()
    alarmed = np.nan_to_num(g_det, nan=-np.inf) > diagnosis.thresholds["det_t"]
    g_loc = diagnosis.statistics["g_loc_t"].to_numpy()
    assert alarmed.sum() > 500
    assert np.isnan(g_loc[~alarmed]).all()
    assert np.isfinite(g_loc[alarmed]).mean() > 0.99


# ---------------------------------------------------------------------------------------- magnitudes


@pytest.fixture(scope="module")
def incident(well, loss_log, calibrated):
    base = nominal_theta(well)

    def diagnose(theta, seed: int, loss_lpm: float = 0.0):
        (event,) = _run(calibrated, _incident_log(well, loss_log, theta, seed, loss_lpm)).events
        return event

    return base, diagnose


@pytest.mark.parametrize("plugged", [0.3])
def test_a_plugging_is_sized_as_the_plugged_nozzle_area(incident, plugged):
    """method.md, Magnitudes: bit plugging "1 − (θ_b0/θ̂_b)^½, the plugged nozzle area" (θ_b ∝ 1/A²)."""
    base, diagnose = incident
    event = diagnose(dataclasses.replace(base, b=base.b / (1 - plugged) ** 2), seed=11)
    assert event.type == "bit_plugging" and event.magnitude_unit == "fraction"
    assert ONSET_S <= event.start_s <= ONSET_S + 2.0
    assert event.magnitude == pytest.approx(plugged, abs=0.01)


def test_a_washout_is_sized_as_the_leak(incident):
    """method.md, Magnitudes: washout "q_p (1 − sqrt(θ̂_b/θ_b0))": the bit passes q_p less the leak."""
    base, diagnose = incident
    leak = 100.0
    event = diagnose(dataclasses.replace(base, b=base.b * ((PUMP_LPM - leak) / PUMP_LPM) ** 2), seed=12)
    assert event.type == "washout" and event.magnitude_unit == "lpm"
    assert ONSET_S <= event.start_s <= ONSET_S + 2.0
    assert event.magnitude == pytest.approx(leak, abs=3.0)


def test_a_pack_off_is_sized_as_the_extra_annulus_loss_in_bar(incident):
    """method.md, Magnitudes: pack-off "Δθ̂_a·f_a(q_p), the extra annulus loss" in bar: 0.5 bar at
    1000 L/min in segment 2 is 0.5·1.2² = 0.72 bar at 1200 L/min."""
    base, diagnose = incident
    segments = list(base.a_segments)
    segments[1] += 0.5
    event = diagnose(dataclasses.replace(base, a_segments=tuple(segments)), seed=13)
    assert event.type == "pack_off" and event.magnitude_unit == "bar" and event.position == 2
    assert ONSET_S <= event.start_s <= ONSET_S + 2.0
    assert event.magnitude == pytest.approx(0.5 * (PUMP_LPM / 1000.0) ** 2, rel=0.02)


def test_a_gas_influx_is_sized_as_the_gain_in_flow(incident):
    """method.md, Magnitudes: gas influx "+Δq̂ change" in L/min (eq. 3): 80 L/min entering at the bit."""
    base, diagnose = incident
    event = diagnose(base, seed=14, loss_lpm=-80.0)
    assert event.type == "gas_influx" and event.magnitude_unit == "lpm" and event.position is None
    assert ONSET_S <= event.start_s <= ONSET_S + 2.0
    assert event.magnitude == pytest.approx(80.0, rel=0.03)


# ------------------------------------------------------------------- fresh incident-free data


@pytest.fixture(scope="module")
def fresh_h0(well, calibrated):
    """An incident-free log independent of the calibration data (another noise seed), diagnosed with the
    calibration made on the shared log's first 600 s."""
    log = simulate_model2(
        well, physics_friction_model(well), nominal_theta(well), _operation(), 1200.0, noise=NOISE, seed=2
    )
    return _run(calibrated, log)


def test_no_event_on_fresh_incident_free_data(fresh_h0):
    """method.md, Measured: 0 events in 20.7 monitored hours of incident-free logs. If the rate were the
    95 % upper bound of that measurement (3/20.7 ≈ 0.15 per hour), the 0.32 monitored hours here would
    hold an event with probability under 5 %."""
    monitored_h = fresh_h0.monitoring.sum() * 0.1 / 3600
    assert monitored_h > 0.3
    assert fresh_h0.events == ()


@pytest.mark.xfail(
    strict=True,
    reason="finding: on fresh H0 data the t-GLRT exceeds its P_FA = 1e-6 Weibull threshold on ~4 % of the "
    "samples (0 % on the calibration log itself); the floors and confirmation keep events at zero",
)
def test_the_detection_statistic_on_fresh_data_stays_below_threshold(fresh_h0):
    """The claim of tests/pipeline/test_diagnoser.py::test_before_the_loss_the_statistic_stays_mostly_below_
    threshold (exceedance below 1e-3 at P_FA = 1e-6), on data the calibration did not see. At the notes'
    actual per-sample rate of ~1e-4, 11 400 samples would hold about one exceeding sample."""
    g = fresh_h0.statistics["g_det_t"].to_numpy()[fresh_h0.monitoring]
    assert np.mean(g > fresh_h0.thresholds["det_t"]) < 1e-3


# ------------------------------------------------------------ the position's mean over the whole event


@pytest.mark.parametrize(("gap_s", "continued"), [(29.0, True), (31.0, False)])
def test_an_alarm_dip_within_the_merge_gap_keeps_the_events_mean(calibrated, monkeypatch, gap_s, continued):
    """method.md, "Localization over the whole event": the position's mean runs on through a dip of
    the alarm shorter than the merge gap (30 s: one event), and restarts after a longer one (a new
    event). Read from the covariance of the mean that localization is given: the long-run covariance
    over the number of rows averaged."""
    diagnoser, calibration = calibrated
    judge = Judge(diagnoser.well, calibration, ReportingFloors())
    loss = isolation.Choice("lost_circulation", None, 1.0, 1.0)
    monkeypatch.setattr(isolation, "isolate_likelihood", lambda *a, **k: loss)
    counts = []
    real = isolation.isolate_segments

    def counted(change, mean_cov, *rest, **kw):
        counts.append(round(judge.long_run_cov_i[0, 0] / mean_cov[0, 0]))
        return real(change, mean_cov, *rest, **kw)

    monkeypatch.setattr(isolation, "isolate_segments", counted)
    p = judge.n_d + calibration.sensor_layout.n_annulus
    rows = np.zeros((judge.tail_length, p))
    alarm = {judge.detection_name: np.inf}
    lengths = {judge.detection_name: 100}
    noise = np.ones(p)

    def alarmed(samples):
        for _ in range(samples):
            judge.decide(alarm, lengths, rows, rows, PUMP_LPM, noise, True)

    alarmed(20)  # the onset's 100 rows, then 19 more: decided at the 1st, 6th, ... sample
    assert counts[-1] == 100 + 15
    for _ in range(round(gap_s / calibration.sample_period_s)):
        judge.quiet()
    alarmed(1)  # the alarm's return is decided at once
    assert counts[-1] == (100 + 20 if continued else 100)
