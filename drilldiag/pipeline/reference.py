"""The H0 reference μ₀ that follows the operating point, and the residuals the detectors read.

The paper compares the estimates with one fixed H0 mean. On a rig that raises false alarms on every
long plateau at a pump rate far from the calibration point (transmitter zero offsets do not scale with
flow, meter errors do) and tilts isolation under slow temperature drift of friction. drilldiag instead:

1. **Scales** each estimate so that its H0 noise does not depend on the pump rate. The friction estimates
   θ̂ carry transmitter noise divided by the friction characteristic, so the residual of a friction
   parameter is taken in pressure terms at the current flow, relative to its H0 friction at the
   calibration flow: x = (θ̂ − μ)/θ̄ · (q_p/q̄)^e. The flow change is taken as a fraction of the
   calibration flow: x = (Δq̂ − μ_Δq)/q̄. Friction coordinates are then relative changes (the common scale
   of the isolation), and the H0 spread is the same at every pump rate.
2. **Predicts** μ at a new pump rate: friction parameters are flow-invariant by construction of the
   observer's friction model; the flow change has a part proportional to the flow (pump volumetric
   efficiency, meter span error), μ_Δq = c·q_p, with c from the calibration.
3. **Re-references** after each pump-rate change, once the rig state machine has let the transients
   settle: the mean deviation from the calibrated prediction over ``reference_s`` becomes the plateau's
   offset — but only when it is no larger than an operating change can explain (a transmitter zero
   error ``guard_pressure_bar`` on a friction parameter, in pressure at the new flow, for transmitters
   whose white noise is ``guard_noise_bar``; noisier ones, as measured on the calibration interval
   (``ReferenceModel.pressure_noise_bar``), are allowed a zero error larger in proportion; ``guard_flow_lpm``
   plus ``guard_flow_fraction`` of the flow's distance from the calibration flow on Δq) plus what the
   reference window's own noise can explain (``guard_sigmas`` standard deviations of an H0 mean over
   that window, at the plateau's noise ratio: the test is on a short mean, and on a noisy rig a
   re-reference rejected for its noise leaves the whole plateau biased by it — measured on simulated
   logs at twice the default noise: a 0.101 bar rejection against a 0.1 bar guard gave fourteen 0.10-0.12 bar
   pack-off events in 25 minutes). The zero-error allowance grows with the transmitters' noise because a
   zero error cannot be seen at one flow (the calibration absorbs it into θ̄) but appears as
   b·(1 − f(q)/f(q̄)) at every other flow: measured at twice the default noise (zero errors of 0.04 bar
   per transmitter), a 0.158 bar θ_d offset at 500 L/min, calibrated at 1300, was rejected against
   0.13 bar and its 400 s plateau raised four 11-20 L/min washouts; at the default noise the same draws
   gave 0.076 bar, accepted (``tools/transient_trials.py h0 2 noisy``). A larger shift is an incident
   that began during the ramp: the plateau keeps the calibrated prediction, so that it is detected. The
   guard is measured from the calibration, never from the previous plateau, so that offsets do not
   accumulate over a sequence of rate changes.
4. **Re-scales the noise** at each re-reference: how noisy an estimate is depends on the operating point
   (transmitter noise divided by friction, pump pulsation growing with flow, the choke loop's activity),
   and a GLRT calibrated at one point and fed noisier residuals at another raises false alarms. The
   reference window's mean absolute sample-to-sample change of each residual (robust to heavy tails,
   blind to slow mean changes, so an incident's onset does not inflate it), against the same figure
   under H0, gives the channel's noise ratio, clipped to ``noise_ratio_bounds``; residuals are divided
   by it until the next re-reference. Isolation and magnitudes undo it (``noise`` below).
5. **Tracks drift** with an exponential average of time constant ``drift_time_s`` that halts while a
   change is pending (a 30 s average of the residual beyond ``pending_sigmas`` of its H0 spread), so a
   slow temperature-like drift is followed and an incident is not. On a re-referenced plateau that spread
   includes the plateau offset's own error (a mean over the short reference window): otherwise a
   reference that happened to land ~3 H0 spreads off halts drift tracking for the whole plateau and
   keeps its bias (measured at twice the default noise: a 0.057 bar bias for 30 minutes, 0.1 bar
   pack-off events whenever the detector fired). A friction sample's gain is weighted by its inverse
   error variance relative to the calibration flow, min(1, (q_p/q̄)^(2e)): θ̂'s error grows as (q̄/q_p)^e,
   and at full weight the low-flow plateaus' leftover biases ratcheted the drift over hours (measured on
   an 8-hour busy log calibrated once: θ_d's drift +0.09, five false pluggings; weighted, +0.01 and none).
6. **Gives an early verdict** on a transient that holds an incident: from the first sample of a pump ramp
   in which the observer adapts (:mod:`.rigstate`: a ramp whose adaptation is frozen is ``pumps_off``),
   through settling and re-referencing, the guard's friction test on the mean of the last
   ``verdict_window_s``, with ``verdict_sigmas`` spreads of that shorter mean. The spread takes the larger
   of the previous plateau's noise ratio and the window's own (its mean absolute sample-to-sample change
   against the H0 figure; about the window's trend where the trend carries the deviation away from zero,
   :meth:`ReferenceTracker._window_noise_ratio`), so that a plateau or ramp noisier than the last one does
   not pass for an incident, while an incident's own fast growth does not widen the spread. 4.5 spreads
   rather than the guard's 3: the test repeats over the ramp and the minute after it, ~16 windows of 5 s ×
   7 channels, and 4.5σ (two-sided 6.8e-6) keeps a false verdict per transient under 0.1 %. When it fails
   the reference is rejected there instead of at the end of re-referencing, and the residuals flow to the
   GLRTs from that sample on, through the rest of the transient (a washout, plugging or pack-off begun in a
   ramp or a restart is then seen within a few seconds of its onset instead of a minute after the ramp;
   measured in docs/method.md "Detection through transients"). Friction channels only: the flow balance
   (:mod:`.flow_balance`) watches Δq there. A verdict that does not fire changes nothing.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from drilldiag.pipeline import reference_step, rigstate
from drilldiag.vocabulary import REFERENCE_FLOW_LPM


@dataclass(frozen=True)
class ReferenceSettings:
    """Re-referencing guards and drift tracking (times in s)."""

    guard_pressure_bar: float = 0.1
    guard_noise_bar: float = 0.03
    guard_flow_lpm: float = 5.0
    guard_flow_fraction: float = 0.02
    guard_sigmas: float = 3.0
    drift_time_s: float = 1200.0
    short_time_s: float = 30.0
    pending_sigmas: float = 3.0
    noise_ratio_bounds: tuple[float, float] = (0.5, 4.0)
    verdict_window_s: float = 5.0
    verdict_sigmas: float = 4.5


@dataclass(frozen=True)
class ReferenceModel:
    """What the calibration learned about the H0 estimates.

    ``theta_bar``: H0 mean of every friction channel (bar at 1000 L/min), in channel order.
    ``flow_channel``: index of Δq̂ among the channels. ``q_bar``: calibration pump flow (L/min).
    ``dq_per_q``: c in μ_Δq = c·q_p. ``friction_exponent``: e. ``short_sigma``: H0 spread of the 30 s
    average of each residual channel (for the change-pending test). ``step_spread``: H0 mean absolute
    sample-to-sample change of each residual channel (for the noise ratio). ``pressure_noise_bar``: white
    noise of the downhole and choke pressure transmitters on the calibration interval (median over
    them of the standard deviation of first differences / √2), which scales the guard's zero-error
    allowance (:meth:`zero_error_bar`).
    """

    theta_bar: tuple[float, ...]
    flow_channel: int
    q_bar: float
    dq_per_q: float
    friction_exponent: float
    short_sigma: tuple[float, ...]
    step_spread: tuple[float, ...]
    pressure_noise_bar: float = 0.03

    def zero_error_bar(self, settings: ReferenceSettings) -> float:
        """Transmitter zero error a re-reference may take into a friction offset, in bar: the guard's
        ``guard_pressure_bar`` for transmitters of ``guard_noise_bar`` white noise, in proportion for
        noisier ones (a transmitter's accuracy class bounds its zero error and its noise together)."""
        return settings.guard_pressure_bar * max(1.0, self.pressure_noise_bar / settings.guard_noise_bar)

    @property
    def n_channels(self) -> int:
        return len(self.theta_bar)

    def friction_mask(self) -> np.ndarray:
        mask = np.ones(self.n_channels, dtype=bool)
        mask[self.flow_channel] = False
        return mask

    def scale(self, q_p: float) -> np.ndarray:
        """Divisor turning raw deviations into residual units at pump flow q_p."""
        q = max(q_p, 1e-9)
        s = np.asarray(self.theta_bar, dtype=float) / (q / self.q_bar) ** self.friction_exponent
        s[self.flow_channel] = self.q_bar
        return s

    def prediction(self, q_p: float) -> np.ndarray:
        mu = np.asarray(self.theta_bar, dtype=float).copy()
        mu[self.flow_channel] = self.dq_per_q * q_p
        return mu


def fit_reference(
    raw: np.ndarray,
    q_p: np.ndarray,
    flow_channel: int,
    friction_exponent: float,
    dt: float,
    settings: ReferenceSettings,
    pressure_noise_bar: float = 0.03,
) -> ReferenceModel:
    """Fit the reference on H0 rows (raw: (n, c) estimates of monitored samples, q_p: (n,));
    ``pressure_noise_bar``: the pressure transmitters' white noise on those rows (ReferenceModel)."""
    theta_bar = raw.mean(axis=0)
    q_bar = float(q_p.mean())
    dq_per_q = float(raw[:, flow_channel].sum() / q_p.sum())
    theta_bar[flow_channel] = dq_per_q * q_bar
    model = ReferenceModel(
        tuple(float(v) for v in theta_bar),
        flow_channel,
        q_bar,
        dq_per_q,
        friction_exponent,
        tuple(np.ones(raw.shape[1])),
        tuple(np.ones(raw.shape[1])),
    )
    scales = np.array([model.scale(q) for q in q_p])
    x = (raw - np.array([model.prediction(q) for q in q_p])) / scales
    alpha = min(1.0, dt / settings.short_time_s)
    short = _ewma(x, alpha)
    settle = min(len(x) // 2, round(3 * settings.short_time_s / dt))
    sigma = short[settle:].std(axis=0) if len(x) - settle > 10 else x.std(axis=0)
    spread = np.abs(np.diff(x, axis=0)).mean(axis=0)
    return ReferenceModel(
        model.theta_bar,
        flow_channel,
        q_bar,
        dq_per_q,
        friction_exponent,
        tuple(float(max(s, 1e-12)) for s in sigma),
        tuple(float(max(s, 1e-12)) for s in spread),
        float(pressure_noise_bar),
    )


def _ewma(x: np.ndarray, alpha: float) -> np.ndarray:
    out = np.empty_like(x)
    acc = x[0].copy()
    for i, row in enumerate(x):
        acc += alpha * (row - acc)
        out[i] = acc
    return out


def step_spread_about_trend(steps: np.ndarray) -> np.ndarray:
    """Mean absolute deviation of a window's sample-to-sample changes d_k (n, c) about their own mean d̄,
    per column: the verdict window's own noise, against the H0 mean absolute change
    (``ReferenceModel.step_spread``). The order of the rows does not matter.

    About their mean, so that a trend does not pass for noise: a ramp-like change adds the same amount
    to every d_k and nothing to d_k − d̄, while the plain mean |d_k| grows with the slope.

    Closed form under white noise of spread σ (n changes of a window of n + 1 samples x_0..x_n): d̄ =
    (x_n − x_0)/n telescopes, so Var(d_k − d̄) = 2σ²(1 − 1/n + 1/n²) for the first and last change and
    2σ²(1 + 1/n²) for the others, and E|d_k − d̄| = √(2 Var/π): at n = 49 (5 s at 10 Hz) their mean is
    0.99979 · E|d_k| (E|d_k| = 2σ/√π), so the H0 figure of the plain mean serves without a factor
    (tests/pipeline/test_early_verdict.py).
    """
    return np.mean(np.abs(steps - steps.mean(axis=0)), axis=0)


class ReferenceTracker:
    """Causal residuals: ``push(raw, q_p, state) -> x`` (NaN where the rig state stops monitoring).

    μ(k) = calibrated prediction at q_p + slow drift + the current plateau's offset; ``noise`` is the
    current plateau's noise ratio per channel (x = deviation / (scale · noise)); ``flow_deviation_lpm``
    is Δq̂ − μ_Δq of the last sample in L/min, also through transients (NaN with the pumps off).
    """

    def __init__(self, model: ReferenceModel, settings: ReferenceSettings, dt: float) -> None:
        self.model, self.settings, self.dt = model, settings, dt
        self._friction = model.friction_mask()
        self._sigma = np.asarray(model.short_sigma)
        self._spread = np.asarray(model.step_spread)
        self.reset()

    def reset(self) -> None:
        n = self.model.n_channels
        self.drift = np.zeros(n)
        self.plateau = np.zeros(n)
        self.noise = np.ones(n)
        self._short = np.zeros(n)
        self._step_sum = np.zeros(n)
        self._previous = np.full(n, np.nan)
        self._ref_sum = np.zeros(n)
        self._ref_count = 0
        self._ref_q = 0.0
        # (spread of the plateau offset / H0 spread of the 30 s average)²: 0 on the calibrated reference.
        self._offset_variance = 0.0
        self.rejected_references = 0
        self.flow_deviation_lpm = np.nan
        # The early verdict (:meth:`_verdict`): the running window since the transient began (deviation
        # and flow of each sample), its m − 1 scaled sample-to-sample changes (a ring: their order does
        # not matter) with the sum of their absolute values, and whether it found an incident, after
        # which the residuals flow through the rest of the transient.
        self._verdict_rows: deque[tuple[np.ndarray, float]] = deque()
        self._verdict_sum = np.zeros(n)
        self._verdict_q = 0.0
        m = max(3, round(self.settings.verdict_window_s / self.dt))
        self._verdict_steps = np.zeros((m - 1, n))
        self._verdict_abs_sum = np.zeros(n)
        self._verdict_previous: np.ndarray | None = None
        self._verdict_next = 0
        self.early_rejections = 0
        self._opened = False

    def push(self, raw: np.ndarray, q_p: float, state: str) -> np.ndarray:
        s = self.settings
        flow = self.model.flow_channel
        finite = bool(np.isfinite(raw).all())
        predicted = self.model.prediction(q_p)
        # The flow balance (:mod:`.flow_balance`) reads this in every state with the pumps on, against
        # the reference in force before this sample (in L/min, not scaled by the noise ratio).
        self.flow_deviation_lpm = (
            float(raw[flow] - predicted[flow] - self.drift[flow] - self.plateau[flow])
            if state not in (rigstate.PUMPS_OFF, rigstate.SENSOR_FAULT) and finite
            else np.nan
        )
        if state not in rigstate.TRANSIENT_STATES or not finite:
            self._clear_verdict()
        elif not self._opened:
            self._opened = self._verdict(raw - (predicted + self.drift), q_p)
        if self._opened:
            state = rigstate.CIRCULATING  # an incident begun in the transient: watch it as on a plateau
        if state == rigstate.RE_REFERENCING and finite:
            deviation = raw - (predicted + self.drift)
            self._ref_sum += deviation
            scaled = deviation / self.model.scale(q_p)
            if self._ref_count:
                self._step_sum += np.abs(scaled - self._previous)
            self._previous = scaled
            self._ref_count += 1
            self._ref_q += q_p
            return np.full(self.model.n_channels, np.nan)
        if self._ref_count:
            self._accept_reference()
        if state != rigstate.CIRCULATING or not finite:
            self._short[:] = 0.0
            return np.full(self.model.n_channels, np.nan)
        # x = deviation / (scale · noise), the 30 s average, the pending test and the drift, compiled.
        return reference_step.circulating_residual(
            raw, predicted, self.drift, self.plateau, self.model.scale(q_p), self.noise, self._short,
            self._sigma, self._friction, min(1.0, self.dt / s.short_time_s), s.pending_sigmas,
            self._offset_variance, min(1.0, self.dt / s.drift_time_s), self._drift_weight(q_p),
        )  # fmt: skip

    def _drift_weight(self, q_p: float) -> float:
        """How much a sample at pump flow q_p teaches the drift of a friction parameter (Δq̂'s: 1): its
        inverse error variance relative to the calibration flow's, min(1, (q_p/q̄)^(2e)). θ̂'s error
        (transmitter noise and zero offsets over the friction characteristic) grows as (q̄/q_p)^e, so at
        300 L/min a plateau's leftover bias in θ units is tens of times the calibration flow's, and
        learning from it at full weight ratchets the drift: measured on an 8-hour busy log calibrated
        once, θ_d's drift climbed to +0.09 (5 % of θ̄_d) against a one-hour temperature sine, and the
        re-reference guard then rejected plateaus and raised false pluggings (docs/method.md, "Drift
        tracking over hours")."""
        return min(1.0, (max(q_p, 0.0) / self.model.q_bar) ** (2.0 * self.model.friction_exponent))

    def _accept_reference(self) -> None:
        s = self.settings
        count = self._ref_count
        mean = self._ref_sum / count
        q = self._ref_q / count
        if count > 1:
            ratio = self._step_sum / (count - 1) / self._spread
            self.noise = np.clip(ratio, *s.noise_ratio_bounds)
        self._ref_sum[:] = 0.0
        self._step_sum[:] = 0.0
        self._ref_count, self._ref_q = 0, 0.0
        window_s = count * self.dt
        self._offset_variance = 2.0 * s.short_time_s / window_s
        pressure_ok, sigma = self._friction_within_guard(mean, q, window_s, s.guard_sigmas, self.noise)
        flow = self.model.flow_channel
        flow_limit = (
            s.guard_flow_lpm
            + s.guard_flow_fraction * abs(q - self.model.q_bar)
            + s.guard_sigmas * sigma[flow]
        )
        if pressure_ok and abs(mean[flow]) <= flow_limit:
            self.plateau = mean
        else:
            self._reject_reference()

    def _reject_reference(self) -> None:
        # Kept on the calibrated prediction so that an incident begun in the ramp is detected: the
        # change-pending test stays as strict as on the calibrated plateau.
        self.plateau = np.zeros(self.model.n_channels)
        self._offset_variance = 0.0
        self.rejected_references += 1

    def _friction_within_guard(
        self, mean: np.ndarray, q: float, window_s: float, sigmas: float, noise: np.ndarray
    ) -> tuple[bool, np.ndarray]:
        """Whether every friction channel of ``mean`` (a mean deviation from the calibrated prediction
        over ``window_s`` at mean flow ``q``, raw units) lies within the zero-error allowance plus
        ``sigmas`` H0 spreads of such a mean at noise ratio ``noise``; and those spreads (raw units, every
        channel).

        short_sigma is the spread of a 30 s EWMA of the residual, whose variance is ~1/2 of a block
        mean's over its time constant, so the block mean over T has sigma ≈ short_sigma · √(2 τ / T); for
        T shorter than θ̂'s correlation time (~2 τ_θ = 6 s) that overstates the spread, so a short window
        errs towards no verdict."""
        s = self.settings
        sigma = self._sigma * np.sqrt(2.0 * s.short_time_s / window_s) * noise * self.model.scale(q)
        to_bar = (q / REFERENCE_FLOW_LPM) ** self.model.friction_exponent
        pressure = np.abs(mean[self._friction]) * to_bar
        limit = self.model.zero_error_bar(s) + sigmas * sigma[self._friction] * to_bar
        return bool(np.all(pressure <= limit)), sigma

    def _verdict(self, deviation: np.ndarray, q_p: float) -> bool:
        """The re-reference guard's friction test, on the mean of the last ``verdict_window_s`` of the
        transient, with ``verdict_sigmas`` spreads of that shorter mean at the larger of the plateau's
        noise ratio and the window's own: True when it already fails, i.e. an incident began in the
        transient. The reference is then rejected at once (as the guard would at the end of
        re-referencing) and the detectors watch from this sample instead of a minute later."""
        s = self.settings
        scaled = deviation / self.model.scale(q_p)
        if self._verdict_previous is not None:
            # The ring holds the last m − 1 changes: the one overwritten left the window with its oldest row.
            step = scaled - self._verdict_previous
            slot = self._verdict_next % len(self._verdict_steps)
            self._verdict_abs_sum += np.abs(step) - np.abs(self._verdict_steps[slot])
            self._verdict_steps[slot] = step
            self._verdict_next += 1
        self._verdict_previous = scaled
        self._verdict_rows.append((deviation, q_p))
        self._verdict_sum += deviation
        self._verdict_q += q_p
        m = len(self._verdict_steps) + 1
        if len(self._verdict_rows) > m:
            old, q_old = self._verdict_rows.popleft()
            self._verdict_sum -= old
            self._verdict_q -= q_old
        if len(self._verdict_rows) < m:
            return False
        mean, q = self._verdict_sum / m, self._verdict_q / m
        # The limit grows with the noise ratio, so a mean within it at the plateau's ratio alone is within
        # it at any own ratio: the window's own is needed only beyond that (most samples are not).
        window_s = m * self.dt
        if self._friction_within_guard(mean, q, window_s, s.verdict_sigmas, self.noise)[0]:
            return False
        noise = np.maximum(self.noise, self._window_noise_ratio())
        if self._friction_within_guard(mean, q, window_s, s.verdict_sigmas, noise)[0]:
            return False
        self._ref_sum[:] = 0.0
        self._step_sum[:] = 0.0
        self._ref_count, self._ref_q = 0, 0.0
        self._reject_reference()
        self.early_rejections += 1
        return True

    def _window_noise_ratio(self) -> np.ndarray:
        """The verdict window's own noise ratio per channel: its mean absolute sample-to-sample change
        against the H0 figure (``step_spread``), taken about the window's trend where the trend carries
        the deviation away from zero (:func:`step_spread_about_trend`), plainly where it brings it back.

        Growth away from zero is what an incident's onset looks like, and its slope is no noise (measured:
        a 30 % bit plugging 15 s into a restart read θ_b's ratio as 28 by the plain mean, 6 about the
        trend, and the verdict waited until after the ramp). A deviation shrinking towards zero is the
        observer converging, which it does after every hold of its adaptation (the estimates are held
        while the pumps come up, then catch up within a few seconds): measured on an incident-free restart
        (busy hour 2 of the trials, 3510 s), θ_a3's deviation fell from 0.46 to 0.13 bar in the window's
        5 s, its mean 0.28 bar lay above the limit at the trend-free ratio (0.24 bar) and inside the one
        at the plain ratio (0.38 bar). The plain mean is the conservative figure there."""
        steps = self._verdict_steps
        trend = steps.mean(axis=0)
        away = trend * self._verdict_sum > 0.0  # the window's mean deviation, in raw units: same sign
        plain = self._verdict_abs_sum / len(steps)
        return np.where(away, step_spread_about_trend(steps), plain) / self._spread

    def _clear_verdict(self) -> None:
        self._verdict_rows.clear()
        self._verdict_sum[:] = 0.0
        self._verdict_q = 0.0
        self._verdict_steps[:] = 0.0
        self._verdict_abs_sum[:] = 0.0
        self._verdict_previous = None
        self._verdict_next = 0
        self._opened = False
