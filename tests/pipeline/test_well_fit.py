"""The well-fit check (drilldiag/pipeline/well_fit.py, docs/method.md "Does the well fit the log?").

Logs are simulated on two wells (the bundled 1400 m loop and a 700 m loop with other sensor positions),
then diagnosed with the right file and with wrong ones (other lengths, another bit, another choke, a
narrower drillstring): the wrong files warn and name what does not fit, the right ones do not.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from well_variants import write_well_file

from drilldiag.logs import read_log
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.well_fit import WellFitSettings, check_well_fit
from drilldiag.simulate import Scenario, simulate, write_log
from drilldiag.well import load_well


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """{true well name: (log path, well path)}: 12 minutes at 1300 L/min and 15 bar, no incident."""
    root = tmp_path_factory.mktemp("well_fit")
    scenario = Scenario(
        duration_s=720.0, pump_lpm=((0.0, 1300.0),), choke_setpoint_bar=((0.0, 15.0),), seed=5
    )
    out = {}
    for name in ("bundled", "loop_700m"):
        well_path = write_well_file(root, name)
        log_path = write_log(simulate(scenario, well=load_well(well_path)), root / f"{name}.csv")
        out[name] = (log_path, well_path)
    return out


def _warnings(log_path, well_path) -> tuple[str, ...]:
    well = load_well(well_path)
    log = read_log(log_path, well=well)
    diagnoser = Diagnoser(well)
    return diagnoser.run(log, diagnoser.calibrate(log, (0.0, 600.0))).warnings


# The bundled log with its own file and with the smaller bit's is diagnosed by the CLI test below.
@pytest.mark.slow
def test_the_right_well_file_gives_no_warning(logs):
    assert _warnings(*logs["loop_700m"]) == ()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("true_well", "wrong_well", "named"),
    [
        ("bundled", "loop_700m", ["drillstring friction θ_d", "annulus friction θ_a"]),
        ("loop_700m", "bundled", ["drillstring friction θ_d", "annulus friction θ_a"]),
        ("bundled", "wider_choke", ["choke coefficient θ_c"]),
        ("bundled", "narrow_drillstring", ["drillstring friction θ_d"]),
    ],
)
def test_a_wrong_well_file_warns_naming_the_file_and_what_does_not_fit(
    logs, tmp_path, true_well, wrong_well, named
):
    log_path, _ = logs[true_well]
    wrong = write_well_file(tmp_path, wrong_well)
    _assert_names(_warnings(log_path, wrong), wrong, wrong_well, named)


def _assert_names(warnings, wrong, wrong_well: str, named: list[str]) -> None:
    assert warnings, f"{wrong_well} file gave no warning"
    assert all(str(wrong) in w and f"({wrong_well})" in w and "does not fit this log" in w for w in warnings)
    for what in named:
        assert any(what in w for w in warnings), (what, warnings)


# --- the rule itself, on made-up observer estimates ---------------------------------------------------
def _estimates(well, **scale: float) -> pd.DataFrame:
    from drilldiag.estimation.observer import theta_names
    from drilldiag.hydraulics.model import nominal_theta

    names = theta_names(well.n_annulus)
    values = dict(zip(names, nominal_theta(well).vector(), strict=True))
    return pd.DataFrame({n: np.full(50, values[n] * scale.get(n, 1.0)) for n in names})


def _check(estimates, well, q_lpm=1000.0):
    flows = (np.full(len(estimates), q_lpm), np.zeros(len(estimates)))
    return check_well_fit(well, estimates, flows, np.ones(len(estimates), bool), 1e-4)


def test_the_tolerance_is_30_percent_plus_two_transmitters_zero_allowance_at_the_flow():
    well = load_well()
    theta_d = _estimates(well)["theta_d"][0]
    # At 1000 L/min f(q) = 1, so the allowance is 0.3 θ_d + 2·√2·0.05 bar (documented values, literal).
    allowed = 0.3 * theta_d + 2 * np.sqrt(2) * 0.05
    inside = _estimates(well, theta_d=1 + 0.99 * allowed / theta_d)
    outside = _estimates(well, theta_d=1 + 1.01 * allowed / theta_d)
    assert _check(inside, well).fits
    (misfit,) = _check(outside, well).misfits
    assert misfit.parameter == "theta_d"
    assert misfit.allowed == pytest.approx(allowed, rel=1e-9)
    assert WellFitSettings() == WellFitSettings(0.3, 0.2, 0.05, 2.0)


def test_the_choke_may_be_20_percent_off_and_no_more():
    well = load_well()
    assert _check(_estimates(well, theta_c=1.19), well).fits
    (misfit,) = _check(_estimates(well, theta_c=1.21), well).misfits
    assert misfit.parameter == "theta_c"


def test_a_segment_is_judged_on_its_share_of_the_annulus_not_on_the_annulus_scale():
    well = load_well()
    everywhere = {f"theta_a{i}": 1.6 for i in range(1, well.n_annulus + 1)}
    scaled = _check(_estimates(well, theta_a=1.6, **everywhere), well)
    assert [m.parameter for m in scaled.misfits] == ["theta_a"]  # the scale: rule 1 only
    moved = _check(_estimates(well, theta_a1=3.0, theta_a4=0.2), well)  # friction moved between segments
    # a1 is off by 2 θ_a1 = 0.33 bar at 1000 L/min; a4's 0.8 θ_a4 = 0.19 bar is within 30 % of θ_a4 plus
    # the two transmitters' zero allowance (0.07 + 0.14 bar).
    assert {m.parameter for m in moved.misfits} == {"theta_a1"}


def test_a_parameter_at_the_observer_floor_points_at_the_heights():
    well = load_well()
    theta_a = _estimates(well)["theta_a"][0]
    fit = _check(_estimates(well, theta_a=1e-4 / theta_a), well)
    (misfit,) = [m for m in fit.misfits if m.parameter == "theta_a"]
    assert misfit.at_floor
    assert any("hydrostatic head" in w and "sensor heights" in w for w in fit.warnings())


def test_a_layout_without_some_parameters_checks_the_others_and_no_h0_sample_checks_nothing():
    well = load_well()
    estimates = _estimates(well, theta_d=3.0).drop(columns=["theta_b"])
    assert [m.parameter for m in _check(estimates, well).misfits] == ["theta_d"]
    none = check_well_fit(well, estimates, (np.ones(50), np.zeros(50)), np.zeros(50, bool), 1e-4)
    assert none.fits


@pytest.mark.slow
def test_the_cli_prints_the_warning_and_the_json_carries_it_in_its_notices(logs, tmp_path, capsys):
    """The bundled log with the smaller bit's file warns on θ_b alone; with its own file, not at all (the
    two cases of the tests above that this one's diagnoses stand for)."""
    from drilldiag.cli import main

    log_path, _ = logs["bundled"]
    wrong = write_well_file(tmp_path, "smaller_bit")
    out = tmp_path / "out.json"
    args = ["diagnose", str(log_path), "--calibration", "0:600", "--json", str(out)]
    assert main([*args, "--well", str(wrong)]) == 0
    warned = [line for line in capsys.readouterr().err.splitlines() if line.startswith("warning:")]
    assert len(warned) == 1 and "θ_b" in warned[0]
    _assert_names(
        [w.removeprefix("warning: ") for w in warned], wrong, "smaller_bit", ["bit pressure loss θ_b"]
    )
    assert [n for n in json.loads(out.read_text())["notices"] if n.startswith("warning:")] == warned
    assert main(args) == 0  # the bundled well is this log's well
    assert "warning:" not in capsys.readouterr().err
