"""Friction characteristics: scaling, physics against Colebrook, and the H0 fit rules."""

from __future__ import annotations

import math

import numpy as np
import pytest
from model2 import Operation, simulate_model2

from drilldiag.errors import CalibrationError
from drilldiag.estimation.friction import fit_friction_model
from drilldiag.friction_laws import FrictionCharacteristic, FrictionModel, physics_friction_model
from drilldiag.hydraulics.model import Theta, nominal_theta
from drilldiag.vocabulary import REFERENCE_FLOW_LPM
from drilldiag.well import load_well


@pytest.fixture(scope="module")
def well():
    return load_well()


def colebrook(reynolds: float, relative_roughness: float) -> float:
    """Brute-force reference: Colebrook-White solved by fixed-point iteration."""
    x = 0.02**-0.5
    for _ in range(200):
        x = -2.0 * math.log10(relative_roughness / 3.7 + 2.51 * x / reynolds)
    return x**-2


def test_every_shape_is_one_at_the_reference_flow(well):
    model = physics_friction_model(well)
    shapes = [*model.all(), FrictionCharacteristic(shape="power", exponent=1.8)]
    for c in shapes:
        assert c.value(REFERENCE_FLOW_LPM) == pytest.approx(1.0, rel=1e-12)
        assert c.value(0.0) == 0.0
        assert c.value(-500.0) == pytest.approx(-c.value(500.0))  # odd: reversed flow, reversed loss


def test_orifice_and_power_closed_forms():
    q = np.array([100.0, 270.0, 1500.0])
    assert np.allclose(FrictionCharacteristic(shape="orifice")(q), (q / 1000) ** 2)
    assert np.allclose(FrictionCharacteristic(shape="power", exponent=1.8)(q), (q / 1000) ** 1.8)


def test_darcy_shape_matches_colebrook_ratio(well):
    """Swamee–Jain is within 1.5 % of Colebrook; the ratio f(q)/f(q_ref) the observer uses is closer."""
    f_d = physics_friction_model(well).drillstring
    eps = f_d.relative_roughness
    ref = colebrook(f_d.reynolds_per_lpm * REFERENCE_FLOW_LPM, eps)
    for q in (270.0, 500.0, 800.0, 1500.0, 3000.0):
        expected = colebrook(f_d.reynolds_per_lpm * q, eps) / ref * (q / 1000) ** 2
        assert f_d.value(q) == pytest.approx(expected, rel=5e-3)


def test_laminar_flow_is_linear(well):
    f_a = physics_friction_model(well).annulus
    q_laminar = 1000.0 / (f_a.reynolds_per_lpm)  # Re = 1000
    assert f_a.value(2 * q_laminar) / f_a.value(q_laminar) == pytest.approx(2.0, rel=1e-9)


def test_physics_exponents_are_turbulent_pipe_and_orifice(well):
    model = physics_friction_model(well)
    assert model.bit.local_exponent_at_reference == pytest.approx(2.0, abs=1e-6)
    for c in (model.drillstring, model.annulus):
        assert 1.75 < c.local_exponent_at_reference < 2.0


def test_nominal_theta_is_the_darcy_loss_at_the_reference_flow(well):
    """θ_d of the well file's physics, from a hand computation of Darcy–Weisbach with Colebrook."""
    rho, mu, d = well.fluid_density_kg_m3, well.fluid_viscosity_pa_s, well.drillstring.hydraulic_diameter_m
    v = (1000.0 / 60000.0) / well.drillstring.area_m2
    f = colebrook(rho * v * d / mu, well.drillstring.roughness_m / d)
    expected = f * well.drillstring.length_m / d * rho * v**2 / 2 / 1e5
    assert nominal_theta(well).d == pytest.approx(expected, rel=1.5e-2)


def _sweep_log(well, friction: FrictionModel, rates: list[float], hold_s: float = 60.0):
    theta = nominal_theta(well)

    def pump(t: float) -> float:
        return rates[min(int(t // hold_s), len(rates) - 1)]

    log = simulate_model2(
        well,
        friction,
        theta,
        Operation(pump_lpm=pump, choke_setpoint_bar=lambda t: 10.0),
        hold_s * len(rates),
    )
    return log, theta


def test_one_pump_rate_gives_the_physics_shapes(well):
    log, _ = _sweep_log(well, physics_friction_model(well), [800.0])
    fitted = fit_friction_model(log, well, 0.0, 40.0)
    assert fitted.all() == physics_friction_model(well).all()


def test_flow_sweep_recovers_exponent_and_offsets(well):
    """Truth: power law q^1.8 everywhere, a +0.05 bar zero offset on the p_d transmitter."""
    truth = FrictionCharacteristic(shape="power", exponent=1.8)
    model = FrictionModel(truth, truth, truth, (truth,) * well.n_annulus)
    log, _ = _sweep_log(well, model, [400.0, 700.0, 1000.0, 1300.0, 1500.0])
    log.frame["p_d_bar"] += 0.05
    # Skip each plateau's first 15 s of flow transient: H0 data are steady.
    keep = (log.time_s % 60.0) >= 30.0
    log.frame.loc[~keep, ["q_p_lpm"]] = np.nan
    fitted = fit_friction_model(log, well, 0.0, 300.0)
    assert "power law" in fitted.description
    assert fitted.drillstring.exponent == pytest.approx(1.8, abs=0.02)
    assert fitted.bit.exponent == pytest.approx(1.8, abs=0.02)
    assert fitted.drillstring.offset_bar == pytest.approx(-0.05, abs=0.01)
    assert fitted.bit.offset_bar == pytest.approx(0.05, abs=0.01)
    assert fitted.annulus.offset_bar == pytest.approx(0.0, abs=0.01)


def test_two_pump_rates_fit_offsets_on_the_physics_shape(well):
    physics = physics_friction_model(well)
    log, _ = _sweep_log(well, physics, [600.0, 1200.0])
    log.frame["p_p_bar"] += 0.1
    keep = (log.time_s % 60.0) >= 30.0
    log.frame.loc[~keep, ["q_p_lpm"]] = np.nan
    fitted = fit_friction_model(log, well, 0.0, 120.0)
    assert fitted.drillstring.shape == "darcy"
    assert fitted.drillstring.offset_bar == pytest.approx(0.1, abs=0.005)
    assert fitted.bit.offset_bar == pytest.approx(0.0, abs=0.005)


def test_unusable_interval_is_a_calibration_error(well):
    log, _ = _sweep_log(well, physics_friction_model(well), [800.0])
    with pytest.raises(CalibrationError, match="calibration interval"):
        fit_friction_model(log, well, 100.0, 200.0)
    log.frame["q_p_lpm"] = 50.0
    with pytest.raises(CalibrationError, match="q_p_lpm"):
        fit_friction_model(log, well, 0.0, 40.0)


def test_theta_scaling_reads_as_bar_at_reference_flow(well):
    """θ·f(1000 L/min) is the steady friction loss in bar the integrator produces at 1000 L/min."""
    theta = Theta(c=1.0, d=2.0, b=4.0, a_segments=(0.1, 0.2, 0.3, 0.4))
    log = simulate_model2(
        well,
        physics_friction_model(well),
        theta,
        Operation(pump_lpm=lambda t: 1000.0, choke_setpoint_bar=lambda t: 10.0),
        5.0,
    )
    f = log.frame.iloc[-1]
    assert f.p_p_bar - f.p_d_bar + well.G_d_bar == pytest.approx(2.0, abs=1e-6)
    assert f.p_d_bar - f.p_a1_bar == pytest.approx(4.0, abs=1e-6)


def test_a_friction_characteristic_pickles_and_computes_the_same_after():
    import pickle

    from drilldiag.friction_laws import physics_friction_model
    from drilldiag.well import load_well

    model = physics_friction_model(load_well())
    again = pickle.loads(pickle.dumps(model))
    assert again == model
    for a, b in zip(model.all(), again.all(), strict=True):
        assert [b.value(q) for q in (300.0, 1000.0, 1700.0)] == [a.value(q) for q in (300.0, 1000.0, 1700.0)]
