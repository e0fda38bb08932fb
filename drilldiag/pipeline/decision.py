"""Stages 6-7 of the diagnosis: alarm, incident type, position and magnitude at each sample.

The :class:`Judge` reads the calibration's thresholds (stage 6) and, where the chosen detector alarms,
isolates the type among the signature directions (eq. 16-19, or the likelihood rule of
:mod:`drilldiag.detection.isolation`), locates it (eq. 20-22; the likelihood rule compares positions at
the size Θ_D gives over the window since the onset, and reports one LOCALIZATION_MARGIN_NATS ahead of
the next) and turns the window's mean change into the event's magnitude (the physics is in
:meth:`Judge._magnitude`). :func:`decide_samples` runs it over a log; the stream calls
:meth:`Judge.decide` per sample.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy import linalg

from drilldiag.detection import identifiability, isolation, signatures
from drilldiag.detection.arrivals import TOLD_APART, excluded_types
from drilldiag.detection.events import EventRules, ReportingFloors
from drilldiag.estimation.tdist import MultivariateT
from drilldiag.estimation.whitening import WhiteningFilter
from drilldiag.friction_laws import FrictionCharacteristic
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
#: Relative standard deviation of the size Θ_D gives, as the localization rule reads it: the segment
#: friction characteristics' local exponent is known to about ±0.1 of 1.75-2 (±5 % of a flow split's
#: friction change), the window's Θ_D mean carries its own noise, and θ̄_a,i its calibration error.
LOCALIZATION_SIZE_SD = 0.05
#: Relative standard deviation of each coordinate's predicted change (θ_d, θ_a,1..θ_a,N) about the flow
#: split's: how closely the observer's per-segment estimates follow the physics, segment by segment
#: (the observer's coupling between neighbouring segments and θ_d/θ_b is not in the signature). Measured
#: on independent simulations, docs/method.md "Localization: the signature's own error", and against
#: the true share, "Localization: where the evidence went" (0.09-0.13 with θ̄_i's transmitter offsets,
#: 0-0.07 without; kept for the geometry's own split error in a real well).
LOCALIZATION_MODEL_SD = 0.1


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
    position_margin: float = np.nan  # nats the best position led the next by (NaN: not located)


NO_ALARM = Decision(False, "", 0, np.nan)


@dataclass(frozen=True)
class DecisionTrace:
    """:class:`Decision` of every sample of a log, as arrays."""

    alarm: np.ndarray
    incident: np.ndarray
    position: np.ndarray
    magnitude: np.ndarray
    alternatives: tuple[tuple[str, ...], ...]  # per sample
    position_margin: np.ndarray  # nats, NaN where localization did not run

    @classmethod
    def unplaced(cls, alarm: np.ndarray, incident: np.ndarray, magnitude: np.ndarray) -> DecisionTrace:
        """The trace of a check that names no position and no alternatives (the flow balance, the
        connection check): position 0 and no margin at every sample."""
        n = len(alarm)
        return cls(alarm, incident, np.zeros(n, dtype=int), magnitude, ((),) * n, np.full(n, np.nan))


class Judge:
    """Stages 6-7 per sample: is the chosen detector above its threshold, which incident (eq. 16-19, or
    the likelihood rule), where (eq. 20-22) and how large; shared by batch and stream.

    Stateful: type and position are re-decided every ISOLATION_PERIOD_S of an alarm and held between,
    so samples go through :meth:`decide` (or :meth:`quiet`) in time order.
    """

    def __init__(
        self,
        well: WellConfig,
        cal: Calibration,
        floors: ReportingFloors,
        merge_gap_s: float = EventRules.merge_gap_s,
    ) -> None:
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
        # θ̄_i also holds transmitter offsets; a flow split changes the true friction (signatures.py).
        nominal = nominal_theta(well).a_segments
        self.true_over_calibrated = (
            signatures.true_over_calibrated(nominal, segments)
            if layout.has_positions and len(nominal) == len(segments)
            else np.ones(len(segments))
        )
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
        self.flow_channel = layout.flow_channel  # read every decided sample: not rebuilt each time
        self.l_d = linalg.cholesky(linalg.inv(cal.t_detection.S), lower=True)
        self.step_d = _step_response(cal.whitening_detection, n_d)
        # Long-run covariance of the Θ_I residuals, and of θ_d's, for means over a window.
        self.long_run_cov_i = cal.localization_inflation * _long_run_cov(
            cal.t_localization, cal.whitening_localization
        )
        # θ_d, where measured alone, also places a washout (signatures' module docstring).
        drill = self.part_channel[0]
        self.drillstring_channel = drill if len(layout.friction_groups[drill]) == 1 else None
        long_run_d = _long_run_cov(cal.t_detection, cal.whitening_detection)
        self.long_run_var_d = cal.localization_inflation * float(long_run_d[drill, drill])
        # Type and position are re-decided every ISOLATION_PERIOD_S of an alarm and held between
        # (a decision costs a likelihood fit per candidate; an operator needs it at most twice a second).
        self._every = max(1, round(ISOLATION_PERIOD_S / cal.sample_period_s))
        self.floors = floors
        self._age = -1
        # Sum and count of the residual rows since the estimated onset of the current event: alarms
        # less than ``merge_gap_s`` apart are one event (events.py), and its position is decided from
        # all of its alarmed rows, not restarted at each return of the alarm.
        self._onset_sum = np.zeros(0)
        self._onset_count = 0
        self._gap_samples = round(merge_gap_s / cal.sample_period_s)
        self._quiet_samples = self._gap_samples + 1  # samples since the last alarm
        # A mud-pulse p_a1's residuals (drilldiag.detection.arrivals) since the same onset: sum and count.
        self.arrivals = cal.arrivals
        self._arrival_sum, self._arrival_count = 0.0, 0
        self._last: tuple[str, int, tuple[str, ...], float] = ("", 0, (), np.nan)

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
        if not self.alarmed_at(at_k):
            return False, 0
        return True, int(self.best_windows(at_k, lengths)[0])

    def best_windows(self, stats: Mapping[str, np.ndarray], lengths: Mapping[str, np.ndarray]) -> np.ndarray:
        """(m,) samples in the chosen detector's best window at m alarmed samples, from the statistics
        and their window lengths (:func:`~drilldiag.pipeline.statistics.window_lengths`) at them."""
        name = self.detection_name
        if self.s.detector != "univariate":
            return np.reshape(lengths[name], -1)
        # The channel furthest above its threshold.
        c = np.nanargmax(np.reshape(stats[name], (-1, self.n_d)) / self._limits(), axis=1)
        return np.reshape(lengths[name], (-1, self.n_d))[np.arange(len(c)), c]

    def quiet(self, samples: int = 1) -> None:
        """``samples`` samples without alarm: the next alarm decides type and position afresh (from the
        same onset when it comes within the merge gap, as the same event)."""
        if samples > 0:
            self._age = -1
            self._quiet_samples += samples

    def decide(
        self,
        at_k: dict,
        lengths: dict,
        residual: np.ndarray,
        whitened: np.ndarray,
        q_p: float,
        noise: np.ndarray,
        valid: bool,
        pwd_residual: np.ndarray | None = None,
        best_window: int | None = None,
    ) -> Decision:
        """Alarm, type, position (0 = none) and magnitude at sample k.

        at_k: each statistic's value at k; lengths: each statistic's best window length at k;
        residual, whitened: the latest rows up to and including k (at least the longest window);
        noise: the reference tracker's noise ratios at k (residual = deviation / (scale · noise));
        pwd_residual: with a mud-pulse p_a1 (``cal.arrivals``), its residuals on the same rows as
        ``residual`` (NaN where no value arrived); ``best_window``: where the caller knows that the chosen
        detector alarms, the samples in its best window (:meth:`best_windows`: a batch run knows both
        for every sample at once), else None and decide() reads them from ``at_k`` and ``lengths``.
        """
        if best_window is None:
            on, m = self._detector(at_k, lengths)
        else:
            on, m = True, best_window
        if not (on and valid and m > 0):
            self.quiet()
            return NO_ALARM
        n_d = self.n_d
        # The first alarmed sample of an event dates the onset by the detector's best window;
        # localization then averages every alarmed row from there (transport delays between segments
        # average out, the incident's change keeps one direction whatever its ramp, and the position
        # firms up as the event lasts).
        onset = self._age < 0 and self._quiet_samples > self._gap_samples
        self._quiet_samples = 0
        if onset:
            self._onset_sum, self._onset_count = residual[-m:].sum(axis=0), len(residual[-m:])
        else:
            self._onset_sum, self._onset_count = self._onset_sum + residual[-1], self._onset_count + 1
        if self.arrivals is not None and pwd_residual is not None:
            came = pwd_residual[-m:] if onset else pwd_residual[-1:]
            came = came[np.isfinite(came)]
            if onset:
                self._arrival_sum, self._arrival_count = 0.0, 0
            self._arrival_sum += float(came.sum())
            self._arrival_count += len(came)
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
            located, lead = self._locate(choice.incident, at_k, lengths, residual, q_p, noise)
            open_types = self.confusable[self.s.signature_set][choice.incident]
            kind, alternatives = self._by_arrivals(
                choice.incident, tuple(t for t in choice.ranked if t in open_types), q_p, noise[:n_d]
            )
            self._last = (kind, located, alternatives, lead)
            self._age = 0
        self._age += 1
        kind, position, alternatives, lead = self._last
        change = mean_change * noise[:n_d]
        magnitude = self._magnitude(kind, change, q_p)
        if not self.floors.reached(kind, magnitude, q_p, self._bit_rise_bar(change, q_p)):
            return NO_ALARM
        return Decision(True, kind, position, magnitude, alternatives, lead)

    def _by_arrivals(
        self, kind: str, alternatives: tuple[str, ...], q_p: float, noise: np.ndarray
    ) -> tuple[str, tuple[str, ...]]:
        """The type and alternatives less those the mud-pulse arrivals since the onset exclude
        (:func:`~drilldiag.detection.arrivals.excluded_types`; the pack-off's size from the Θ_D change
        over the same rows); unchanged without arrivals, or when they would exclude every type."""
        ranked = (kind, *alternatives)
        if self.arrivals is None or not set(TOLD_APART) <= set(ranked):
            return kind, alternatives
        change = self._onset_sum[: self.n_d] / self._onset_count * noise
        size = self._magnitude("pack_off", change, q_p)
        out = excluded_types(self.arrivals, self._arrival_sum, self._arrival_count, size)
        kept = tuple(t for t in ranked if t not in out)
        return (kept[0], kept[1:]) if kept else (kind, alternatives)

    def _candidates(self, q_p: float, noise: np.ndarray) -> list[isolation.Candidate]:
        ref = self.cal.reference
        phi = self._phi(q_p)
        to_residual = np.array([phi] * self.flow_channel + [q_p / ref.q_bar]) / noise
        out = []
        for kind, rows in self._signatures().detection.items():
            for r, d in enumerate(rows):
                pos = r + 1 if rows.shape[0] > 1 else None
                out.append(isolation.Candidate(kind, pos, d * to_residual))
        return out

    def _locate(
        self, kind: str, at_k: dict, lengths: dict, residual: np.ndarray, q_p: float, noise: np.ndarray
    ) -> tuple[int, float]:
        """(position 1..N or 0, the nats it led the next position by or NaN): eq. 20-22.

        ``paper`` isolation: eq. 21 when the localization GLRT exceeds its threshold (eq. 20), over its
        best window (no likelihood, so NaN for the margin). Likelihood isolation:
        :func:`~drilldiag.detection.isolation.isolate_segments` on the mean of every row since the
        estimated onset (θ_d's too for a washout), at the size Θ_D gives over the same rows, a position
        reported when it leads the next by LOCALIZATION_MARGIN_NATS. It does not wait for the GLRT on
        Θ_I: with the size known, a segment change that is absent is evidence too (module docstring of
        :mod:`drilldiag.detection.signatures`). Always (0, NaN) for a layout without segments.
        """
        if kind not in LOCALIZED_TYPES or not self.layout.has_positions:
            return 0, np.nan
        n_d = self.n_d
        sig = self._signatures()
        if self.s.isolation == "paper":
            name = self.localization_name
            m = int(lengths[name])
            if not (at_k[name] > self.cal.thresholds[name] and m > 0):
                return 0, np.nan
            directions = sig.localization[kind]
            candidates = [
                isolation.Candidate(kind, p + 1, directions[:, p] / noise[n_d:])
                for p in range(directions.shape[1])
            ]
            choice = isolation.isolate_paper(residual[-m:, n_d:].mean(axis=0), candidates)
            return int(choice.position or 0), np.nan
        mean = self._onset_sum / self._onset_count  # residual coordinates
        change_d = mean[:n_d] * noise[:n_d]  # what the size is read from
        segments = sig.segments[kind]
        phi = self._phi(q_p)
        to_residual = self._segment_sizes(kind, change_d, q_p) * phi / noise[n_d:]
        fixed, own = segments.fixed * to_residual[:, None], segments.own * to_residual[:, None]
        change, cov = mean[n_d:], self.long_run_cov_i
        d = self.drillstring_channel
        if segments.drillstring_fixed is not None and d is not None:
            to_d = (
                self._flow_split_change(kind, change_d, q_p, self.cal.friction.drillstring) * phi / noise[d]
            )
            fixed = np.vstack([segments.drillstring_fixed * to_d, fixed])
            own = np.vstack([segments.drillstring_own * to_d, own])
            change = np.r_[mean[d], change]
            cov = linalg.block_diag(self.long_run_var_d, cov)
        choice = isolation.isolate_segments(
            change,
            cov / self._onset_count,
            fixed,
            own,
            LOCALIZATION_SIZE_SD,
            kind,
            LOCALIZATION_MODEL_SD,
        )
        located = int(choice.position) if choice.margin >= LOCALIZATION_MARGIN_NATS else 0
        return located, choice.margin

    def _segment_sizes(self, kind: str, change: np.ndarray, q_p: float) -> np.ndarray:
        """Per segment, the relative friction change (of its H0 value θ̄_i) the incident of the size that
        the Θ_D change means makes where it acts (signatures' module docstring): a flow split's
        |f_i((1 − ε) q_p)/f_i(q_p) − 1| with the observer's own segment characteristics f_i, times the
        segment's true friction over θ̄_i (``true_over_calibrated``: θ̄_i also holds transmitter
        offsets); a pack-off's extra pressure loss over each segment's θ̄_i (a pressure, so no offset
        enters it)."""
        theta_bar = np.asarray(self.cal.reference.theta_bar[self.n_d :])
        if kind == "pack_off":
            relative_a = self._relative(change, 2, self._phi(q_p))
            return np.full(len(theta_bar), max(relative_a, 0.0)) * self._part_theta_bar(2) / theta_bar
        chars = self.cal.friction.annulus_segments
        split = np.array([self._flow_split_change(kind, change, q_p, c) for c in chars])
        return split * self.true_over_calibrated

    def _flow_split_change(
        self, kind: str, change: np.ndarray, q_p: float, char: FrictionCharacteristic
    ) -> float:
        """|f((1 − ε) q_p)/f(q_p) − 1|: the relative friction change of a conduit part whose flow the
        incident (of the size the Θ_D change means) lowers by the fraction ε, read with the observer's
        characteristic f of that part."""
        q = max(q_p, 1e-9)
        fraction = min(max(self._magnitude(kind, change, q_p) / q, 0.0), 0.95)
        return 1.0 - char.value(q * (1.0 - fraction)) / char.value(q)

    def _phi(self, q_p: float) -> float:
        """(q_p / q̄)^e: what turns a relative friction change into the residual's pressure terms."""
        ref = self.cal.reference
        return (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent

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
        relative_b = self._relative(mean_change, 1, self._phi(q_p))
        return float(
            relative_b * self._part_theta_bar(1) * (q_p / REFERENCE_FLOW_LPM) ** ref.friction_exponent
        )

    def _magnitude(self, kind: str, mean_change: np.ndarray, q_p: float) -> float:
        """Per-sample size in the event's unit (L/min, plugged area fraction, bar)."""
        ref = self.cal.reference
        phi = self._phi(q_p)
        flow = self.flow_channel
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
    pwd_residual: np.ndarray | None = None,
    rows: tuple[int, int] | None = None,
) -> DecisionTrace:
    """:meth:`Judge.decide` over the samples of a log; ``alarmed``: where the detector alarms;
    ``pwd_residual``: a mud-pulse p_a1's residuals per row (see :meth:`Judge.decide`). ``rows=(a, b)``:
    only rows a..b−1, the trace of those rows; consecutive ranges with the same judge give the whole
    log's trace in pieces (the quiet samples are counted up to b, the next range counts on from b)."""
    first, last = (0, len(alarmed)) if rows is None else rows
    n = last - first
    alarm = np.zeros(n, dtype=bool)
    kinds = np.full(n, "", dtype=object)
    where = np.zeros(n, dtype=int)
    magnitude = np.full(n, np.nan)
    margin = np.full(n, np.nan)
    alternatives: list[tuple[str, ...]] = [()] * n
    tail = judge.tail_length
    # Only the alarmed samples reach decide() (elsewhere it would conclude NO_ALARM at once): their
    # inputs are gathered for all of them at once, the samples between count as quiet ones.
    decided = np.flatnonzero(alarmed[first:last]) + first
    at = {name: g[decided] for name, g in stats.items()}
    lengths = window_lengths({name: st[decided] for name, st in starts.items()}, decided)
    best = judge.best_windows(at, lengths).tolist()
    noise = fe.noise.values[np.searchsorted(fe.noise.starts, decided, side="right") - 1]
    quiet_before = (np.diff(decided, prepend=first - 1) - 1).tolist()
    for i, k in enumerate(decided.tolist()):
        judge.quiet(quiet_before[i])
        lo = max(0, k - tail + 1)
        d = judge.decide(
            {name: a[i] for name, a in at.items()},
            {name: a[i] for name, a in lengths.items()},
            fe.residual[lo : k + 1],
            fe.whitened[lo : k + 1],
            fe.q_p[k],
            noise[i],
            fe.valid[k],
            None if pwd_residual is None else pwd_residual[lo : k + 1],
            best[i],
        )
        r = k - first
        alarm[r], kinds[r], where[r], magnitude[r] = d.alarm, d.incident, d.position, d.magnitude
        alternatives[r], margin[r] = d.alternatives, d.position_margin
    judge.quiet(last - 1 - int(decided[-1]) if len(decided) else n)
    return DecisionTrace(alarm, kinds, where, magnitude, tuple(alternatives), margin)


def _long_run_cov(t: MultivariateT, white: WhiteningFilter) -> np.ndarray:
    """Long-run covariance of residuals the per-channel AR filters whiten to the t law ``t``: innovation
    covariance Σ_e (the t law's covariance, S·ν/(ν−2)) through G⁻¹ Σ_e G⁻¹, G = diag(1 − Σaᵢ)."""
    innovations = t.S * (t.nu / (t.nu - 2.0) if t.nu > 2.0 else 1.0)
    gain = np.clip(white.mean_step_gain, 1e-3, None)
    return innovations / np.outer(gain, gain)


def _step_response(white: WhiteningFilter, p: int) -> np.ndarray:
    """(STEP_RESPONSE_LENGTH, p): the filter's output after a unit step in every channel."""
    lead = 8
    x = np.zeros((lead + STEP_RESPONSE_LENGTH, p))
    x[lead:] = 1.0
    out = white.apply(x) - white.apply(np.zeros_like(x))
    return out[lead:]
