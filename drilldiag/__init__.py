"""drilldiag: diagnosis of downhole drilling incidents from MPD logs (Willersrud et al.).

The public entry points (docs/contracts.md §4 and the pipeline), imported on first use so that
``import drilldiag.logs`` stays light:

- ``glrt_t``, ``glrt_gaussian``: windowed GLRT statistics (eq. 14-15, Gaussian baseline);
- ``fit_multivariate_t``: ECME maximum-likelihood fit of a multivariate t-distribution;
- ``read_log``, ``load_well``: validated logs and well configurations;
- ``Diagnoser``, ``DiagnoserSettings``, ``Calibration``, ``Diagnosis``, ``Event``: the pipeline.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "glrt_t": "drilldiag.detection.glrt",
    "glrt_gaussian": "drilldiag.detection.glrt",
    "fit_multivariate_t": "drilldiag.estimation.tdist",
    "read_log": "drilldiag.logs",
    "load_well": "drilldiag.well",
    "Diagnoser": "drilldiag.pipeline.diagnoser",
    "Calibration": "drilldiag.pipeline.calibration",
    "DiagnoserSettings": "drilldiag.pipeline.settings",
    "Diagnosis": "drilldiag.pipeline.results",
    "Event": "drilldiag.detection.events",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'drilldiag' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
