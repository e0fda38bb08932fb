"""Stages 6-7 of the diagnosis: alarm, incident type, position and magnitude at each sample.

The :class:`Judge` reads the calibration's thresholds (stage 6) and, where the chosen detector alarms,
isolates the type among the signature directions (eq. 16-19, or the likelihood rule of
:mod:`drilldiag.detection.isolation`), locates it (eq. 20-22, with LOCALIZATION_MARGIN_NATS for the
likelihood rule) and turns the window's mean change into the event's magnitude (the physics is in
:meth:`Judge._magnitude`). :func:`decide_samples` runs it over a log; the stream calls
:meth:`Judge.decide` per sample.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from drilldiag.detection import identifiability, isolation, signatures
from drilldiag.detection.events import ReportingFloors
from drilldiag.estimation.whitening import WhiteningFilter
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.pipeline.calibration import Calibration
from drilldiag.pipeline.front_end import FrontEndTrace
from drilldiag.pipeline.statistics import window_lengths
from drilldiag.vocabulary import DETECTION_STATISTICS, LOCALIZED_TYPES, REFERENCE_FLOW_LPM
from drilldiag.well import WellConfig

STEP_RESPONSE_LENGTH = 8
ISOLATION_PERIOD_S = 0.5
#: The likelihood rule reports a position only when it beats the next one by this log-likelihood
#: (a likelihood ratio of e³ ≈ 20): a wrong position sends a crew to the wrong place, null does not.
LOCALIZATION_MARGIN_NATS = 3.0


@dataclass(frozen=True)
class Decision:
    """One sample's outcome: alarm, isolated incident type ("" none), position (0 none), magnitude in
    the type's unit (NaN without alarm), and the other types the sensor layout cannot exclude, most
    likely first (empty with the full layout)."""

    alarm: bool
    incident: str
    position: int
    magnitude: float
    alternatives: tuple[str, ...] = ()


NO_ALARM = Decision(False, "", 0, np.nan)


@dataclass(frozen=True)
class DecisionTrace:
    """:class:`Decision` of every sample of a log, as arrays."""

    alarm: np.ndarray
    incident: np.ndarray
    position: np.ndarray
    magnitude: np.ndarray
    alternatives: tuple[tuple[str, ...], ...]  # per sample


class Judge:
    """Stages 6-7 per sample: is the chosen detector above its threshold, which incident (eq. 16-19, or
    the likelihood rule), where (eq. 20-22) and how large; shared by batch and stream.

    Stateful: type and position are re-decided every ISOLATION_PERIOD_S of an alarm and held between,
    so samples go through :meth:`decide` (or :meth:`quiet`) in time order.
    """

    def __init__(self, well: WellConfig, cal: Calibration, floors: ReportingFloors) -> None:
        self.cal = cal
        self.s = cal.settings
        ref = cal.reference
        self.layout = layout = cal.sensor_layout
        n_d = len(layout.detection_channels)
        # Segment shares of the H0 friction (one stretch, share 1, without annulus sensors).
        segments = ref.theta_bar[n_d:] if well.n_annulus else (1.0,)
        shares = signatures.FrictionShares(segments, ref.friction_exponent)
        # Each friction part's share of its group's H0 friction at the calibration flow, as the
        # observer weighs them (nominal θ times its characteristic; 1 for a part measured alone).
        theta0 = nominal_theta(well).vector()[1:4]
        chars = (cal.friction.drillstring, cal.friction.bit, cal.friction.annulus)
        at_q_bar = [float(t * c.value(ref.q_bar)) for t, c in zip(theta0, chars, strict=True)]
        self.part_shares = identifiability.part_shares(layout, at_q_bar)
        self.part_channel = {j: g for g, group in enumerate(layout.friction_groups) for j in group}
        self.physics = identifiability.project(
            signatures.physics_signatures(well, shares), layout, self.part_shares
        )
        self.paper = identifiability.project(
            signatures.paper_signatures(well.n_annulus), layout, self.part_shares
        )
        self.confusable = {
            "physics": identifiability.confusable(self.physics),
            "paper": identifiability.confusable(self.paper),
        }
        self.n_d = n_d
        self.l_d = linalg.cholesky(linalg.inv(cal.t_detection.S), lower=True)
        self.step_d = _step_response(cal.whitening_detection, n_d)
        # Long-run covariance of the Θ_I residuals: per-channel AR filters with innovation covariance
        # Σ_e (the t law's covariance, S·ν/(ν−2)) give G⁻¹ Σ_e G⁻¹ with G = diag(1 − Σaᵢ).
        t_i = cal.t_localization
        innovations = t_i.S * (t_i.nu / (t_i.nu - 2.0) if t_i.nu > 2.0 else 1.0)
        gain = np.clip(cal.whitening_localization.mean_step_gain, 1e-3, None)
        self.long_run_cov_i = cal.localization_inflation * innovations / np.outer(gain, gain)
        # Type and position are re-decided every ISOLATION_PERIOD_S of an alarm and held between
        # (a decision costs a likelihood fit per candidate; an operator needs it at most twice a second).
        self._every = max(1, round(ISOLATION_PERIOD_S / cal.sample_period_s))
        self.floors = floors
        self._age = -1
        self._last: tuple[str, int, tuple[str, ...]] = ("", 0, ())

    @property
    def tail_length(self) -> int:
        """Rows of history a decision reads: the longest window."""
        return max(self.s.window_detection, self.s.window_localization)

    @property
    def detection_name(self) -> str:
        """The statistic the chosen detector alarms on: det_t, det_gauss or det_uni (one per channel)."""
        return DETECTION_STATISTICS[self.s.detector]

    @property
    def localization_name(self) -> str:
        """The localization statistic read with the chosen detector (t, else the Gaussian one)."""
        return "loc_t" if self.s.detector == "t" else "loc_gauss"

    def _limits(self) -> float | np.ndarray:
        h = self.cal.thresholds
        if self.s.detector == "univariate":
            return np.array([h[f"det_uni_{c}"] for c in self.layout.detection_channels])
        return h[self.detection_name]

    def detector_alarm(self, stats: dict[str, np.ndarray]) -> np.ndarray:
        """Samples where the chosen detector exceeds its threshold (NaN counts as not)."""
        above = np.nan_to_num(stats[self.detection_name], nan=-np.inf) > self._limits()
        return np.any(above, axis=1) if above.ndim == 2 else above

    def alarmed_at(self, at_k: dict) -> bool:
        """:meth:`detector_alarm` for one sample's statistics (scalars, or one row per channel)."""
        name = self.detection_name
        return bool(self.detector_alarm({name: np.atleast_1d(at_k[name])[None]})[0])

    def _detector(self, at_k: dict, lengths: dict) -> tuple[bool, int]:
        """Is the chosen detector above its threshold, and over how many samples is its best window?"""
        name = self.detection_name
        if not self.alarmed_at(at_k):
            return False, 0
        if self.s.detector != "univariate":
            return True, int(lengths[name])
        c = int(np.nanargmax(at_k[name] / self._limits()))  # the channel furthest above its threshold
        return True, int(lengths[name][c])

    def quiet(self) -> None:
        """A sample without alarm: the next alarm decides type and position afresh."""
        self._age = -1

    def decide(
        self,
        at_k: dict,
        lengths: dict,
        residual: np.ndarray,
        whitened: np.ndarray,
        q_p: float,
        noise: np.ndarray,
        valid: bool,
    ) -> Decision:
        """Alarm, type, position (0 = none) and magnitude at sample k.

        at_k: each statistic's value at k; lengths: each statistic's best window length at k;
        residual, whitened: the latest rows up to and including k (at least the longest window);
        noise: the reference tracker's noise ratios at k (residual = deviation / (scale · noise)).
        """
        on, m = self._detector(at_k, lengths)
        if not (on and valid and m > 0):
            self.quiet()
            return NO_ALARM
        n_d = self.n_d
        mean_change = residual[-m:, :n_d].mean(axis=0)
        if self._age < 0 or self._age >= self._every:
            candidates = self._candidates(q_p, noise[:n_d])
            if self.s.isolation == "paper":
                choice = isolation.isolate_paper(mean_change, candidates)
            else:
                w_win = whitened[-m:, :n_d]
                profile = isolation.step_profile(self.step_d, m)
                t = self.cal.t_detection
                choice = isolation.isolate_likelihood(w_win, t.mu, self.l_d, t.nu, profile, candidates)
            located = self._locate(choice.incident, at_k, lengths, residual, whitened, noise[n_d:])
            open_types = self.confusable[self.s.signature_set][choice.incident]
            alternatives = tuple(t for t in choice.ranked if t in open_types)
            self._last = (choice.incident, located, alternatives)
            self._age = 0
        self._age += 1
        kind, position, alternatives = self._last
        change = mean_change * noise[:n_d]
        magnitude = self._magnitude(kind, change, q_p)
        if not self.floors.reached(kind, magnitude, q_p, self._bit_rise_bar(change, q_p)):
            return NO_ALARM
        return Decision(True, kind, position, magnitude, alternatives)

    def _candidates(self, q_p: float, noise: np.ndarray) -> list[isolation.Candidate]:
        ref = self.cal.reference
        phi = (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent
        to_residual = np.array([phi] * self.layout.flow_channel + [q_p / ref.q_bar]) / noise
        out = []
        for kind, rows in self._signatures().detection.items():
            for r, d in enumerate(rows):
                pos = r + 1 if rows.shape[0] > 1 else None
                out.append(isolation.Candidate(kind, pos, d * to_residual))
        return out

    def _locate(
        self,
        kind: str,
        at_k: dict,
        lengths: dict,
        residual: np.ndarray,
        whitened: np.ndarray,
        noise: np.ndarray,
    ) -> int:
        """Position 1..N when the localization GLRT exceeds its threshold (eq. 20-22), else 0 (always
        0 for a layout without segments)."""
        if kind not in LOCALIZED_TYPES or not self.layout.has_positions:
            return 0
        name = self.localization_name
        m = int(lengths[name])
        if not (at_k[name] > self.cal.thresholds[name] and m > 0):
            return 0
        n_d = self.n_d
        directions = self._signatures().localization[kind]
        candidates = [
            isolation.Candidate(kind, p + 1, directions[:, p] / noise) for p in range(directions.shape[1])
        ]
        if self.s.isolation == "paper":
            choice = isolation.isolate_paper(residual[-m:, n_d:].mean(axis=0), candidates)
        else:
            choice = isolation.isolate_window_mean(
                residual[-m:, n_d:].mean(axis=0), self.long_run_cov_i / m, candidates
            )
            if choice.margin < LOCALIZATION_MARGIN_NATS:
                return 0
        return int(choice.position or 0)

    def _signatures(self) -> signatures.Signatures:
        return self.physics if self.s.signature_set == "physics" else self.paper

    def _relative(self, mean_change: np.ndarray, part: int, phi: float) -> float:
        """Relative change of friction part ``part`` (0 θ_d, 1 θ_b, 2 θ_a) read from its group's channel,
        as if the whole group change were that part's (Δθ_j/θ_j = (Δκ/κ) / w_j)."""
        return mean_change[self.part_channel[part]] / phi / self.part_shares[part]

    def _part_theta_bar(self, part: int) -> float:
        """H0 friction of a part (bar at 1000 L/min): its share of its group's H0 value."""
        return self.part_shares[part] * self.cal.reference.theta_bar[self.part_channel[part]]

    def _bit_rise_bar(self, mean_change: np.ndarray, q_p: float) -> float:
        """Extra bit pressure loss at q_p that the θ_b change means (bar)."""
        ref = self.cal.reference
        relative_b = self._relative(mean_change, 1, (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent)
        return float(
            relative_b * self._part_theta_bar(1) * (q_p / REFERENCE_FLOW_LPM) ** ref.friction_exponent
        )

    def _magnitude(self, kind: str, mean_change: np.ndarray, q_p: float) -> float:
        """Per-sample size in the event's unit (L/min, plugged area fraction, bar)."""
        ref = self.cal.reference
        phi = (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent
        flow = self.layout.flow_channel
        if kind == "lost_circulation":
            return float(-mean_change[flow] * ref.q_bar)
        if kind == "gas_influx":
            return float(mean_change[flow] * ref.q_bar)
        relative_b = self._relative(mean_change, 1, phi)
        if kind == "washout":
            # The bit passes q_p minus the leak, and θ_b ∝ q_bit² reads the bit flow: q_bit = q_p·sqrt(1+ρ_b).
            return float(q_p * (1.0 - np.sqrt(max(1.0 + relative_b, 0.0))))
        if kind == "bit_plugging":
            # θ_b ∝ 1/A²: the open area fell to A·(1+ρ_b)^(-1/2); report the plugged fraction.
            return float(1.0 - 1.0 / np.sqrt(max(1.0 + relative_b, 1e-9)))
        # pack-off: the extra annulus pressure loss at the current flow, in bar.
        theta_a = self._part_theta_bar(2)
        relative_a = self._relative(mean_change, 2, phi)
        return float(relative_a * theta_a * (q_p / REFERENCE_FLOW_LPM) ** ref.friction_exponent)


def decide_samples(
    judge: Judge,
    fe: FrontEndTrace,
    stats: Mapping[str, np.ndarray],
    starts: Mapping[str, np.ndarray],
    alarmed: np.ndarray,
) -> DecisionTrace:
    """:meth:`Judge.decide` over the samples of a log; ``alarmed``: where the detector alarms."""
    n = len(alarmed)
    alarm = np.zeros(n, dtype=bool)
    kinds = np.full(n, "", dtype=object)
    where = np.zeros(n, dtype=int)
    magnitude = np.full(n, np.nan)
    alternatives: list[tuple[str, ...]] = [()] * n
    tail = judge.tail_length
    for k in range(n):
        if not alarmed[k]:  # what decide() would conclude at once; skip building its inputs
            judge.quiet()
            continue
        at_k = {name: g[k] for name, g in stats.items()}
        lengths = window_lengths({name: st[k] for name, st in starts.items()}, k)
        lo = max(0, k - tail + 1)
        d = judge.decide(
            at_k,
            lengths,
            fe.residual[lo : k + 1],
            fe.whitened[lo : k + 1],
            fe.q_p[k],
            fe.noise[k],
            fe.valid[k],
        )
        alarm[k], kinds[k], where[k], magnitude[k] = d.alarm, d.incident, d.position, d.magnitude
        alternatives[k] = d.alternatives
    return DecisionTrace(alarm, kinds, where, magnitude, tuple(alternatives))


def _step_response(white: WhiteningFilter, p: int) -> np.ndarray:
    """(STEP_RESPONSE_LENGTH, p): the filter's output after a unit step in every channel."""
    lead = 8
    x = np.zeros((lead + STEP_RESPONSE_LENGTH, p))
    x[lead:] = 1.0
    out = white.apply(x) - white.apply(np.zeros_like(x))
    return out[lead:]
