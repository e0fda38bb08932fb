"""The calibration's data requirement at logging rates of 0.1-10 s: 120 s of steady circulation, at least
200 samples, at least two localization windows (N_I stays in samples)."""

import pytest

from drilldiag.pipeline.calibration import samples_needed
from drilldiag.pipeline.settings import DiagnoserSettings


@pytest.mark.parametrize(
    ("period_s", "window_localization", "samples"),
    [
        (0.1, 400, 1200),  # the flow loop: 120 s, unchanged
        (0.1, 50, 1200),
        (1.0, 40, 200),  # 200 s: the sample minimum binds
        (1.0, 400, 800),  # two N_I windows bind
        (10.0, 40, 200),  # 2000 s, not the 3.3 h that 1200 samples would take
    ],
)
def test_calibration_needs_seconds_samples_and_two_windows(period_s, window_localization, samples):
    settings = DiagnoserSettings(window_localization=window_localization)
    assert samples_needed(settings, period_s) == samples
