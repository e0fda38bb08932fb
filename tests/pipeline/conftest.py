"""A short log of the observer's own model (2) with a known loss, shared by the pipeline tests."""

import pytest
from model2 import Noise, Operation, simulate_model2

from drilldiag.friction_laws import physics_friction_model
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.pipeline.diagnoser import Diagnoser
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.well import load_well

LOSS_START_S = 700.0
LOSS_LPM = 150.0
SETTINGS = DiagnoserSettings(window_localization=200)


def _loss(t: float) -> float:
    return 0.0 if t < LOSS_START_S else min(1.0, (t - LOSS_START_S) / 20.0) * LOSS_LPM


@pytest.fixture(scope="session")
def loss_case():
    """(loss start s, loss L/min, settings) of the shared log."""
    return LOSS_START_S, LOSS_LPM, SETTINGS


@pytest.fixture(scope="session")
def well():
    return load_well()


@pytest.fixture(scope="session")
def loss_log(well):
    op = Operation(pump_lpm=lambda t: 1200.0, choke_setpoint_bar=lambda t: 15.0, loss_lpm=_loss)
    return simulate_model2(
        well, physics_friction_model(well), nominal_theta(well), op, 820.0, noise=Noise(0.03, 3.0), seed=1
    )


@pytest.fixture(scope="session")
def calibrated(well, loss_log):
    diagnoser = Diagnoser(well, SETTINGS)
    calibration = diagnoser.calibrate(loss_log, (0.0, 600.0))
    return diagnoser, calibration


@pytest.fixture(scope="session")
def diagnosis(calibrated, loss_log):
    diagnoser, calibration = calibrated
    return diagnoser.run(loss_log, calibration)
