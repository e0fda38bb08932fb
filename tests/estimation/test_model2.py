"""The eq.-2 integrator and the scaled-unit conversion: closed forms and conservation checks."""

from __future__ import annotations

import numpy as np
import pytest
from model2 import Noise, Operation, simulate_model2

from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import ScalarChoke, nominal_theta, scaled_well
from drilldiag.well import load_well


@pytest.fixture(scope="module")
def well():
    return load_well()


def test_scaled_constants_of_the_flow_loop(well):
    """V_d ≈ 16.9 m³, β_d = 1.9e4 bar → C_d = 16.9·6e4/1.9e4 ≈ 53 (L/min)/(bar/s); M/6e9 bar·s/(L/min)."""
    sw = scaled_well(well)
    assert well.drillstring.volume_m3 == pytest.approx(16.9, rel=0.01)
    assert well.annulus.volume_m3 == pytest.approx(26.4, rel=0.01)
    assert sw.compliance_d == pytest.approx(well.drillstring.volume_m3 * 6e4 / 19000.0, rel=1e-12)
    assert sw.compliance_a == pytest.approx(well.annulus.volume_m3 * 6e4 / 18500.0, rel=1e-12)
    assert sw.inertia == pytest.approx(well.inertia_kg_m4 / 6e9, rel=1e-12)
    assert sw.inertia == pytest.approx(0.032, rel=0.05)
    assert sum(sw.G_ai) == pytest.approx(sw.G_a, rel=1e-12)  # segments add up to the annulus


def test_scalar_choke_equals_the_table(well):
    fast = ScalarChoke(well.choke)
    for p in (0.0, 2.0, 17.3, 40.0, -1.0):
        for u in (-5.0, 0.0, 3.0, 27.5, 60.0, 100.0, 120.0):
            assert fast.flow_lpm(p, u) == pytest.approx(
                float(well.choke.flow_lpm(p, u)), rel=1e-12, abs=1e-12
            )


def _steady(well, q=800.0, pc=10.0, **kw):
    return simulate_model2(
        well,
        physics_friction_model(well),
        nominal_theta(well),
        Operation(pump_lpm=lambda t: q, choke_setpoint_bar=lambda t: pc),
        20.0,
        **kw,
    )


def test_steady_state_satisfies_eq_2e_to_2i(well):
    fm, th = physics_friction_model(well), nominal_theta(well)
    f = _steady(well).frame
    last = f.iloc[-1]
    q = 800.0
    assert last.q_c_lpm == pytest.approx(q, rel=1e-9)
    assert last.p_c_bar == pytest.approx(10.0, abs=1e-6)
    assert last.p_p_bar - last.p_d_bar + well.G_d_bar == pytest.approx(
        th.d * fm.drillstring.value(q), rel=1e-9
    )
    assert last.p_d_bar - last.p_a1_bar == pytest.approx(th.b * fm.bit.value(q), rel=1e-9)
    assert last.p_a1_bar - last.p_c_bar - well.G_a_bar == pytest.approx(th.a * fm.annulus.value(q), rel=1e-9)
    assert last.p_a4_bar - last.p_c_bar - well.G_ai_bar[3] == pytest.approx(
        th.a_segments[3] * fm.annulus.value(q), rel=1e-9
    )


def test_pump_step_conserves_drillstring_volume(well):
    """∫(q_p − q_bit) dt = C_d Δp_p (eq. 2a) across a pump step, for both integrator variants."""
    sw = scaled_well(well)
    for distributed in (False, True):
        log = simulate_model2(
            well,
            physics_friction_model(well),
            nominal_theta(well),
            Operation(pump_lpm=lambda t: 500.0 if t < 5 else 1200.0, choke_setpoint_bar=lambda t: 10.0),
            60.0,
            sample_period_s=0.02,
            substeps=2,
            distributed=distributed,
        )
        f = log.frame
        stored = np.trapezoid(f.q_p_lpm - f.ref_q_bit_lpm, f.time_s)
        # The pump input is a step inside one sample: the trapezoid misses at most half a sample of it.
        assert stored == pytest.approx(
            sw.compliance_d * (f.p_p_bar.iloc[-1] - f.p_p_bar.iloc[0]), abs=700 * 0.01
        )
        assert f.ref_q_bit_lpm.iloc[-1] == pytest.approx(1200.0, abs=0.5)


def test_loss_leaves_the_choke_flow_short(well):
    log = simulate_model2(
        well,
        physics_friction_model(well),
        nominal_theta(well),
        Operation(
            pump_lpm=lambda t: 800.0, choke_setpoint_bar=lambda t: 10.0, loss_lpm=lambda t: 60.0 * (t > 5)
        ),
        80.0,
    )
    last = log.frame.iloc[-1]
    assert last.q_c_lpm == pytest.approx(740.0, abs=0.1)
    assert last.ref_q_loss_lpm == 60.0


def test_noise_is_added_to_measurements_only(well):
    clean, noisy = _steady(well), _steady(well, noise=Noise(pressure_bar=0.01, flow_lpm=2.0), seed=3)
    diff = noisy.frame.p_d_bar - clean.frame.p_d_bar
    assert diff.std() == pytest.approx(0.01, rel=0.2)
    assert np.array_equal(noisy.frame.ref_q_bit_lpm, clean.frame.ref_q_bit_lpm)
