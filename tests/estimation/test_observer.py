"""Adaptive observer (eq. 5-7) against known truth from the eq.-2 integrator."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from model2 import Noise, Operation, simulate_model2

from drilldiag.errors import ConfigError
from drilldiag.estimation import observer as observer_module
from drilldiag.estimation.friction import fit_friction_model
from drilldiag.estimation.observer import (
    AdaptiveObserver,
    ObserverSettings,
    _state_transition,
    estimate_columns,
)
from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta, scaled_well
from drilldiag.well import load_well

THETA_COLUMNS = ["theta_c", "theta_d", "theta_b", "theta_a", "theta_a1", "theta_a2", "theta_a3", "theta_a4"]


@pytest.fixture(scope="module")
def well():
    return load_well()


@pytest.fixture(scope="module")
def friction(well):
    return physics_friction_model(well)


def _steady_log(well, friction, q, pc=10.0, duration=90.0, noise=None, seed=0, loss=None):
    op = Operation(pump_lpm=lambda t: q, choke_setpoint_bar=lambda t: pc, loss_lpm=loss or (lambda t: 0.0))
    return simulate_model2(well, friction, nominal_theta(well), op, duration, noise=noise, seed=seed)


def _theta(frame):
    return frame[THETA_COLUMNS].to_numpy()


# -- convergence against truth ---------------------------------------------------------------------
@pytest.mark.parametrize("q", [300.0, 800.0, 1500.0])
@pytest.mark.parametrize("start", [0.5, 1.5])
def test_converges_within_60_s_from_50_percent_off(well, friction, q, start):
    """Noise-free model-2 data: every θ̂ within 0.5 % of θ at every sample after 60 s."""
    truth = nominal_theta(well).vector()
    log = _steady_log(well, friction, q)
    f = AdaptiveObserver(well, None, friction, initial_theta=truth * start).run(log).frame
    err = np.abs(_theta(f) / truth - 1)
    assert err[f.time_s.to_numpy() >= 60.0].max() < 0.005
    assert f.adapting[f.time_s >= 60.0].all()


@pytest.mark.parametrize("q", [300.0, 800.0, 1500.0])
def test_converges_with_noise(well, friction, q):
    """0.5 mbar pressure and 1 L/min flow noise: the 60-120 s mean of every θ̂ within 0.5 % of θ.

    The noise on θ̂_a,i is σ_p √2 / (θ_a,i f(q)) per sample, averaged over about 2τ_θ/dt = 60 samples:
    at 300 L/min one annulus segment loses only 15 mbar, so 0.5 mbar noise already gives ~0.2 % on
    a 60 s mean (and 1 mbar ~0.4 %, the scale at which this bound starts to fail by chance).
    """
    truth = nominal_theta(well).vector()
    log = _steady_log(
        well, friction, q, duration=120.0, noise=Noise(pressure_bar=0.0005, flow_lpm=1.0), seed=11
    )
    f = AdaptiveObserver(well, None, friction, initial_theta=truth * 0.5).run(log).frame
    mean = _theta(f[f.time_s >= 60.0]).mean(axis=0)
    assert np.abs(mean / truth - 1).max() < 0.005


def test_default_initial_guess_is_the_algebraic_solve(well, friction):
    """Without initial_theta the first second of data gives θ̂ directly (no start-up transient)."""
    truth = nominal_theta(well).vector()
    f = AdaptiveObserver(well, None, friction).run(_steady_log(well, friction, 800.0, duration=5.0)).frame
    assert np.abs(_theta(f) / truth - 1).max() < 1e-6


# -- flow change ---------------------------------------------------------------------------------
@pytest.mark.parametrize("distributed", [False, True])
def test_flow_change_tracks_a_known_loss(well, friction, distributed):
    """A 100 L/min loss from t = 60 s: Δq̂ within 5 % of −100 L/min in steady state; q̂_c tracks q_c."""
    op = Operation(
        pump_lpm=lambda t: 800.0,
        choke_setpoint_bar=lambda t: 10.0,
        loss_lpm=lambda t: 100.0 if t >= 60.0 else 0.0,
    )
    clean = simulate_model2(well, friction, nominal_theta(well), op, 150.0, distributed=distributed)
    noisy = simulate_model2(
        well,
        friction,
        nominal_theta(well),
        op,
        150.0,
        distributed=distributed,
        noise=Noise(pressure_bar=0.01, flow_lpm=2.0),
        seed=5,
    )
    f = AdaptiveObserver(well, None, friction).run(noisy).frame
    t = f.time_s.to_numpy()
    before, after = f.dq_hat[(t > 20) & (t < 60)], f.dq_hat[t > 100]
    assert abs(before.mean()) < 1.0
    assert after.mean() == pytest.approx(-100.0, rel=0.05)
    assert np.abs(f.q_c_hat - clean.frame.q_c_lpm)[t > 100].mean() < 2.0


# -- pump stop and restart -----------------------------------------------------------------------
def test_pump_stop_freezes_and_recovers(well, friction):
    def pump(t: float) -> float:
        if t < 60:
            return 800.0
        if t < 70:
            return 800.0 * (70 - t) / 10
        if t < 130:
            return 0.0
        return 800.0 * min((t - 130) / 10, 1.0)

    op = Operation(pump_lpm=pump, choke_setpoint_bar=lambda t: 10.0)
    log = simulate_model2(
        well,
        friction,
        nominal_theta(well),
        op,
        260.0,
        distributed=True,
        noise=Noise(pressure_bar=0.003, flow_lpm=2.0),
        seed=2,
    )
    observer = AdaptiveObserver(well, None, friction)
    f = observer.run(log).frame
    t, theta = f.time_s.to_numpy(), _theta(f)
    assert not f.drop(columns="adapting").isna().any().any()
    low = log.frame.q_p_lpm.to_numpy() < observer.settings.flow_floor_lpm
    assert not f.adapting[low].any()
    stopped = (t >= 75) & (t < 130)
    assert np.ptp(theta[stopped], axis=0).max() == 0.0  # frozen exactly
    restart = np.flatnonzero(~low & (t > 130))[0]
    held = (t >= t[restart]) & (t < t[restart] + observer.settings.settling_time_s - 1e-9)
    assert not f.adapting[held].any()
    # The loop rings for ~20 s after the restart (flow ±40 L/min): the transient guard holds until then.
    recovered = t > 180.0
    assert f.adapting[recovered].all()
    # No jump beyond the H0 spread: the frozen values, and everything after recovery, stay inside the
    # H0 band widened by half its width (the H0 window is shorter than the recovery window, so its
    # range underestimates the noise's).
    h0 = theta[(t > 10) & (t < 60)]
    lo, hi = h0.min(axis=0), h0.max(axis=0)
    margin = 0.5 * (hi - lo)
    for window in (stopped, recovered):
        assert ((theta[window] >= lo - margin) & (theta[window] <= hi + margin)).all()
    assert np.abs(theta[recovered].mean(axis=0) - h0.mean(axis=0)).max() <= (0.5 * (hi - lo)).max()


# -- batch and streaming, segments, missing values -------------------------------------------------
def test_batch_equals_streaming(well, friction):
    log = _steady_log(well, friction, 700.0, duration=40.0, noise=Noise(0.01, 2.0), seed=4)
    log.frame.loc[150, "p_a2_bar"] = np.nan  # a missing value is held in both forms
    batch = AdaptiveObserver(well, None, friction).run(log).frame
    observer = AdaptiveObserver(well, None, friction)
    rows = [observer.step(r) for r in log.frame.to_dict("records")]
    names = list(estimate_columns(well.n_annulus))
    streamed = np.array([[float(r[c]) for c in names] for r in rows])
    assert np.abs(streamed - batch[names].to_numpy(dtype=float)).max() <= 1e-12
    assert not batch.isna().any().any()


def test_rows_in_chunks_give_the_same_numbers(well, friction, monkeypatch):
    """run() converts rows to Python floats a chunk at a time (memory of a day's log): chunk edges,
    also inside a segment, change nothing, bit for bit."""
    log = _steady_log(well, friction, 700.0, duration=40.0, noise=Noise(0.01, 2.0), seed=4)
    log = replace(log, segments=((0, 150), (150, len(log))))
    whole = AdaptiveObserver(well, None, friction).run(log).frame
    monkeypatch.setattr(observer_module, "_ROWS_PER_CHUNK", 7)
    chunked = AdaptiveObserver(well, None, friction).run(log).frame
    assert chunked.equals(whole)


def test_each_segment_restarts(well, friction):
    log = _steady_log(well, friction, 700.0, duration=40.0, noise=Noise(0.01, 2.0), seed=4)
    split = replace(log, segments=((0, 200), (200, len(log))))
    whole = AdaptiveObserver(well, None, friction).run(split).frame
    second = AdaptiveObserver(well, None, friction).run(log.slice_time(20.0, 1e9)).frame
    assert np.allclose(
        whole.iloc[200:].drop(columns="time_s").to_numpy(float),
        second.drop(columns="time_s").to_numpy(float),
        rtol=0,
        atol=1e-12,
    )


def theta_D(est) -> np.ndarray:
    """(n, 4) Θ_D of eq. 4: [θ̂_d, θ̂_b, θ̂_a, Δq̂]."""
    return est.frame[["theta_d", "theta_b", "theta_a", "dq_hat"]].to_numpy(dtype=float)


def theta_I(est) -> np.ndarray:
    """(n, N) Θ_I of eq. 4: [θ̂_a,1 … θ̂_a,N]."""
    return est.frame[[f"theta_a{i}" for i in range(1, est.n_annulus + 1)]].to_numpy(dtype=float)


def test_estimates_columns_and_vectors(well, friction):
    est = AdaptiveObserver(well, None, friction).run(_steady_log(well, friction, 800.0, duration=3.0))
    assert list(est.frame.columns) == [
        "time_s",
        "p_p_hat",
        "p_c_hat",
        "q_bit_hat",
        "q_c_hat",
        *THETA_COLUMNS,
        "dq_hat",
        "adapting",
    ]
    assert theta_D(est).shape == (len(est.frame), 4)
    assert np.array_equal(theta_D(est)[:, 3], est.frame.dq_hat)
    assert theta_I(est).shape == (len(est.frame), 4)
    assert est.frame.adapting.dtype == bool


# -- stability -------------------------------------------------------------------------------------
def test_state_discretisation_is_exact_and_stable(well):
    """Φ of the linear state filter has the 5-fold eigenvalue exp(−dt/τ_x): stable for any dt.

    The pole is defective, so its numerical eigenvalues split; the characteristic polynomial is
    well conditioned and is compared instead.
    """
    settings = ObserverSettings()
    for dt in (0.01, 0.1, 1.0, 10.0):
        Phi, _ = _state_transition(scaled_well(well), settings, dt)
        pole = math.exp(-dt / settings.state_time_s)
        assert np.allclose(np.poly(np.array(Phi)), np.poly([pole] * 5), atol=1e-9)
        assert np.abs(np.linalg.eigvals(np.array(Phi))).max() < 1.0


@pytest.mark.parametrize("q", [270.0, 1500.0])
@pytest.mark.parametrize("pc", [2.0, 40.0])
def test_stable_across_the_operating_range(well, friction, q, pc):
    """At the corners of 270-1500 L/min × 2-40 bar, from 50 % off, with noise: bounded and converged."""
    truth = nominal_theta(well).vector()
    log = _steady_log(well, friction, q, pc=pc, noise=Noise(0.001, 2.0), seed=7)
    f = AdaptiveObserver(well, None, friction, initial_theta=truth * 1.5).run(log).frame
    assert np.isfinite(f.drop(columns="adapting").to_numpy(float)).all()
    assert np.abs(_theta(f[f.time_s >= 60.0]).mean(axis=0) / truth - 1).max() < 0.01
    assert np.abs(f.q_bit_hat - q)[f.time_s >= 60.0].max() < 0.01 * q


# -- operational changes: the reason for the mass-balance bit flow and the physics shapes ------------
# Against the independent flow-loop simulator (drilldiag.simulate: 14-cell distributed hydraulics,
# Churchill friction, triplex pump ripple, choke actuator lag and rate limit, PI choke control).
PUMP_STEPS = ((0.0, 800.0), (200.0, 400.0), (320.0, 1500.0), (440.0, 600.0), (560.0, 1200.0))
CHOKE_SETPOINT = (
    (0, 10),
    (260, 10),
    (310, 20),
    (380, 20),
    (420, 12),
    (500, 12),
    (575, 27),
    (640, 27),
    (700, 15),
)
PUMP_SETTLING_S = 30.0  # measured: ≤ 25 s (ringing of the loop after a 1 s pump-rate step)
RAMP_SETTLING_S = 20.0  # measured: ≤ 15 s after a set-point ramp starts or stops (0.2 bar/s)
AVERAGE_SAMPLES = 50  # θ̂ and Δq̂ compared as causal 5 s means (the pump ripple moves single samples)


def _simulator_log(well):
    simulate = pytest.importorskip("drilldiag.simulate")
    from drilldiag.logs.log import Log

    pump = [PUMP_STEPS[0]]
    for t0, q in PUMP_STEPS[1:]:
        pump += [(t0, pump[-1][1]), (t0 + 1.0, q)]  # 1 s pump-rate steps
    scenario = simulate.Scenario(
        duration_s=720.0,
        pump_lpm=tuple(pump),
        choke_setpoint_bar=tuple((float(a), float(b)) for a, b in CHOKE_SETPOINT),
        # Sensor noise and offsets off, transmitter resolution fine, temperature constant: this test
        # measures what pump and choke moves do to the estimates, not noise (pump ripple stays in).
        noise=simulate.NoiseSettings(
            scale=0.0,
            pressure_resolution_bar=1e-5,
            flow_resolution_lpm=1e-3,
            choke_opening_resolution_pct=1e-4,
        ),
        plant=simulate.PlantSettings(temperature_swing_c=0.0),
        calibration_s=200.0,
    )
    frame = simulate.simulate(scenario, well).frame
    n = len(frame)
    return Log(
        frame=frame,
        source="<simulate>",
        n_annulus=well.n_annulus,
        sample_period_s=0.1,
        segments=((0, n),),
        bridged=np.zeros(n, dtype=bool),
    )


def test_pump_steps_and_choke_ramps_do_not_move_the_estimates(well):
    """Calibrated at one pump rate (800 L/min), incident-free: θ̂ within 2 % and Δq̂ within 10 L/min of
    their calibration values at 400-1500 L/min and 10-27 bar, except within 30 s of a pump-rate step
    and 20 s of the start or end of a 0.2 bar/s choke set-point ramp (measured: 25 s and 15 s)."""
    log = _simulator_log(well)
    calibrated = fit_friction_model(log, well, 20.0, 200.0)
    assert calibrated.all() == physics_friction_model(well).all()  # one pump rate: the physics shapes
    f = AdaptiveObserver(well, None, calibrated).run(log).frame
    t = f.time_s.to_numpy()
    theta = f[THETA_COLUMNS].rolling(AVERAGE_SAMPLES, min_periods=1).mean().to_numpy()
    dq = f.dq_hat.rolling(AVERAGE_SAMPLES, min_periods=1).mean().to_numpy()
    h0 = (t > 100) & (t < 200)
    theta_ref, dq_ref = f[THETA_COLUMNS][h0].mean().to_numpy(), f.dq_hat[h0].mean()
    settled = t > 20.0
    for t0, _ in PUMP_STEPS[1:]:
        settled &= ~((t >= t0) & (t < t0 + PUMP_SETTLING_S))
    for t0, _ in CHOKE_SETPOINT[1:]:
        settled &= ~((t >= t0) & (t < t0 + RAMP_SETTLING_S))
    assert settled.mean() > 0.5
    assert np.abs(theta / theta_ref - 1)[settled].max() < 0.02
    assert np.abs(dq - dq_ref)[settled].max() < 10.0
    assert abs(dq_ref) < 1.0


def test_settings_and_inputs_are_validated(well, friction):
    with pytest.raises(ConfigError, match="parameter_time_s"):
        ObserverSettings(parameter_time_s=0.0)
    with pytest.raises(ConfigError, match="choke_band"):
        ObserverSettings(choke_band=(1.2, 2.0))
    with pytest.raises(ConfigError, match="initial_theta"):
        AdaptiveObserver(well, None, friction, initial_theta=[1.0, 2.0])
    with pytest.raises(ConfigError, match="annulus segments"):
        AdaptiveObserver(well, None, replace(friction, annulus_segments=friction.annulus_segments[:2]))


def test_flow_change_tracks_the_simulator_loss(well):
    """Independent simulator, default sensor noise: a 100 L/min loss in segment 2 from t = 150 s; the
    steady-state Δq̂ (less its H0 mean, which holds the flow meters' offsets) is within 5 % of the
    simulator's ref_q_loss_lpm, and q̂_c tracks the true choke flow."""
    simulate = pytest.importorskip("drilldiag.simulate")
    from drilldiag.logs.log import Log

    scenario = simulate.Scenario(
        duration_s=400.0,
        pump_lpm=((0.0, 800.0),),
        choke_setpoint_bar=((0.0, 10.0),),
        incidents=(simulate.Incident("lost_circulation", 150.0, 390.0, 100.0, position=2, ramp_s=20.0),),
        calibration_s=150.0,
    )
    frame = simulate.simulate(scenario, well).frame
    log = Log(
        frame=frame,
        source="<simulate>",
        n_annulus=well.n_annulus,
        sample_period_s=0.1,
        segments=((0, len(frame)),),
        bridged=np.zeros(len(frame), dtype=bool),
    )
    f = AdaptiveObserver(well, None, physics_friction_model(well)).run(log).frame
    t = f.time_s.to_numpy()
    base = f.dq_hat[(t > 50) & (t < 150)].mean()
    steady = (t > 250) & (t < 390)
    loss = frame.ref_q_loss_lpm[steady].mean()
    assert loss > 80.0
    assert -(f.dq_hat[steady] - base).mean() == pytest.approx(loss, rel=0.05)
    assert np.abs(f.q_c_hat - frame.ref_q_c_true_lpm)[steady].mean() < 3.0
