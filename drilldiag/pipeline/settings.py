"""Settings of the Diagnoser: window lengths, false-alarm probabilities, detector and isolation rule."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Literal

from drilldiag.errors import ConfigError
from drilldiag.vocabulary import DETECTORS, ISOLATION_RULES, SIGNATURE_SETS, THRESHOLD_METHODS

#: Longest GLRT window. The exact statistic (eq. 14) evaluates N(N+1)/2 window terms per sample: at
#: N = 2000 that is 25 times the cost of the paper's N_I = 400, about 40 minutes per hour of 10 Hz log
#: on one core here; a longer window would not finish in a working session.
MAX_WINDOW_SAMPLES = 2000

Detector = Literal["t", "gaussian", "univariate"]
IsolationRule = Literal["likelihood", "paper"]
ThresholdMethod = Literal["weibull", "rate"]
SignatureSet = Literal["physics", "paper"]


@dataclass(frozen=True)
class DiagnoserSettings:
    """Choices a drilling engineer makes; defaults are the paper's (eq. 26-27).

    window_detection, window_localization: N_D and N_I of eq. 27 (samples).
    min_window: Ñ of eq. 11 (shortest window considered, samples).
    p_fa_detection, p_fa_localization: P_FA,D and P_FA,I of eq. 26 (per sample, Weibull method).
    detector: "t" (multivariate-t GLRT on whitened estimates, eq. 14), "gaussian" (multivariate Gaussian
        GLRT on raw estimates, the paper's comparison) or "univariate" (one Gaussian GLRT per parameter).
    isolation: "likelihood" (best t log-likelihood along each signature) or "paper" (eq. 19).
    threshold_method: "weibull" (eq. 23-25 at P_FA) or "rate" (calibrated to a target number of false
        alarms per hour).
    target_false_alarms_per_hour: used by threshold_method="rate".
    signature_set: "physics" (directions from a flow split, drilldiag.detection.signatures) or "paper"
        (Table 1 / eq. 17 and 22 as printed).
    """

    window_detection: int = 150
    window_localization: int = 400
    min_window: int = 0
    p_fa_detection: float = 1e-6
    p_fa_localization: float = 1e-4
    detector: Detector = "t"
    isolation: IsolationRule = "likelihood"
    threshold_method: ThresholdMethod = "weibull"
    target_false_alarms_per_hour: float = 0.1
    signature_set: SignatureSet = "physics"

    def __post_init__(self) -> None:
        for name in ("window_detection", "window_localization"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or not 2 <= value <= MAX_WINDOW_SAMPLES:
                raise ConfigError(
                    f"setting '{name}' must be a whole number of samples from 2 to {MAX_WINDOW_SAMPLES}, "
                    f"got {value!r}"
                )
        if not 0 <= self.min_window < min(self.window_detection, self.window_localization):
            raise ConfigError(
                f"setting 'min_window' must be >= 0 and below both windows, got {self.min_window!r}"
            )
        for name in ("p_fa_detection", "p_fa_localization"):
            value = getattr(self, name)
            if not 0 < value < 1:
                raise ConfigError(f"setting '{name}' must lie strictly between 0 and 1, got {value!r}")
        for name, choices in (
            ("detector", DETECTORS),
            ("isolation", ISOLATION_RULES),
            ("threshold_method", THRESHOLD_METHODS),
            ("signature_set", SIGNATURE_SETS),
        ):
            if getattr(self, name) not in choices:
                raise ConfigError(
                    f"setting '{name}' must be one of {', '.join(choices)}, got {getattr(self, name)!r}"
                )
        if not self.target_false_alarms_per_hour > 0:
            raise ConfigError(
                "setting 'target_false_alarms_per_hour' must be positive, "
                f"got {self.target_false_alarms_per_hour!r}"
            )

    def to_dict(self) -> dict:
        return asdict(self)
