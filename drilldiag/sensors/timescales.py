"""The hydraulics' time scales that the sensor rules' windows are built from (docs/method.md,
"Sensor validation"); the tolerances come from each channel's measured noise (:mod:`.noise`)."""

from __future__ import annotations

import math

#: The flow loop's hydraulic time constants (compressibility against the choke and the annulus) are about
#: a second (rigstate.py): nothing downhole moves a reading from one level to another faster.
HYDRAULIC_TIME_S = 1.0
#: The choke controller and the observer's adaptation settle within 10-20 s (rigstate.py); a reading
#: averaged over this long has lost its white noise but still follows every incident.
SMOOTHING_S = 10.0
#: Changes are compared over a minute, longer than every loop of the well answering an incident, so a
#: pressure that moved while its neighbours did not has moved alone.
DRIFT_WINDOW_S = 60.0


def samples(seconds: float, sample_period_s: float, at_least: int = 1) -> int:
    """A time span as a whole number of samples (rounded up), at least ``at_least``."""
    return max(at_least, math.ceil(seconds / sample_period_s - 1e-9))
