"""The Diagnoser: calibrate on an incident-free interval, then diagnose a log, in batch or streaming.

Stages (each causal, in this order, for every sample k):

1. adaptive observer (eq. 5-7) → Θ_D = [θ̂_d, θ̂_b, θ̂_a, Δq̂] and Θ_I = [θ̂_a,1..θ̂_a,N] (eq. 4);
2. rig state from pump flow and observer condition (8) (:mod:`drilldiag.pipeline.rigstate`);
3. residuals against an H0 reference that follows the operating point (:mod:`.reference`);
4. white-filtering fitted on H0 (third order per channel);
5. GLRTs: multivariate t on whitened Θ_D (detection, window N_D) and Θ_I (localization, N_I), with the
   Gaussian baselines on the non-whitened residuals;
6. thresholds from the H0 statistics (Weibull at P_FA, eq. 23-25 corrected, or a target rate per hour);
7. isolation of type (eq. 16-19, or the likelihood rule) and position (eq. 20-22) at alarm samples;
8. events (:mod:`drilldiag.detection.events`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import pandas as pd
from scipy import linalg

from drilldiag.detection import glrt, isolation, signatures, thresholds
from drilldiag.detection.events import EventRules, ReportingFloors, build_events
from drilldiag.errors import CalibrationError
from drilldiag.estimation.friction import fit_friction_model
from drilldiag.estimation.observer import AdaptiveObserver, ObserverSettings
from drilldiag.estimation.tdist import MultivariateT, fit_multivariate_t
from drilldiag.estimation.whitening import WhiteningFilter
from drilldiag.friction_laws import FrictionModel
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.reference import (
    ReferenceModel,
    ReferenceSettings,
    ReferenceTracker,
    fit_reference,
)
from drilldiag.pipeline.results import Diagnosis
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.vocabulary import LOCALIZED_TYPES, REFERENCE_FLOW_LPM
from drilldiag.well import WellConfig

DETECTION_CHANNELS = ("theta_d", "theta_b", "theta_a", "dq_hat")
FLOW_CHANNEL = 3
#: Fewest monitored H0 samples a calibration accepts, besides two localization windows.
MIN_CALIBRATION_SAMPLES = 1200
STEP_RESPONSE_LENGTH = 8
ISOLATION_PERIOD_S = 0.5
#: e in the residual scaling (q_p/q̄)^e (reference.py): the friction characteristics (Darcy turbulent,
#: orifice) are close to q², so transmitter noise divided by f(q) scales with about the second power.
NOISE_FRICTION_EXPONENT = 2.0
#: The likelihood rule reports a position only when it beats the next one by this log-likelihood
#: (a likelihood ratio of e³ ≈ 20): a wrong position sends a crew to the wrong place, null does not.
LOCALIZATION_MARGIN_NATS = 3.0
#: Settings a run may change without recalibrating (they do not enter thresholds).
RUN_TIME_SETTINGS = ("detector", "isolation", "signature_set")


@dataclass(frozen=True)
class GaussianFit:
    """Mean and covariance of the non-whitened residuals under H0 (the Gaussian baselines)."""

    mean: np.ndarray
    cov: np.ndarray


@dataclass(frozen=True)
class Calibration:
    """Everything learned from the H0 interval; serialises to JSON (:func:`save_calibration`)."""

    settings: DiagnoserSettings
    interval: tuple[float, float]
    well_name: str
    sample_period_s: float
    friction: FrictionModel
    reference: ReferenceModel
    whitening_detection: WhiteningFilter
    whitening_localization: WhiteningFilter
    t_detection: MultivariateT
    t_localization: MultivariateT
    gauss_detection: GaussianFit
    gauss_localization: GaussianFit
    weibull: dict[str, thresholds.WeibullFit]
    thresholds: dict[str, float]
    h0_band: dict[str, tuple[float, float]]
    n_h0_samples: int
    localization_inflation: float = 1.0
    notices: tuple[str, ...] = ()
    rig: rigstate.RigStateSettings = field(default_factory=rigstate.RigStateSettings)
    reference_settings: ReferenceSettings = field(default_factory=ReferenceSettings)
    observer_settings: ObserverSettings = field(default_factory=ObserverSettings)


@dataclass(frozen=True)
class _FrontEnd:
    """Per-sample results of stages 1-4."""

    estimates: pd.DataFrame
    raw: np.ndarray
    q_p: np.ndarray
    state: np.ndarray
    residual: np.ndarray
    noise: np.ndarray
    whitened: np.ndarray
    valid: np.ndarray  # every residual channel finite: the samples the GLRTs may read


class Diagnoser:
    """``calibrate(log, (start_s, end_s))`` then ``run(log, calibration)`` or ``stream(calibration)``."""

    def __init__(
        self,
        well: WellConfig,
        settings: DiagnoserSettings | None = None,
        observer_settings: ObserverSettings | None = None,
        rig_settings: rigstate.RigStateSettings | None = None,
        reference_settings: ReferenceSettings | None = None,
        event_rules: EventRules | None = None,
        floors: ReportingFloors | None = None,
    ) -> None:
        self.well = well
        self.settings = settings or DiagnoserSettings()
        self.observer_settings = observer_settings or ObserverSettings()
        self.rig_settings = rig_settings or rigstate.RigStateSettings()
        self.reference_settings = reference_settings or ReferenceSettings()
        self.event_rules = event_rules or EventRules()
        self.floors = floors or ReportingFloors()

    # ------------------------------------------------------------------------------------ calibration
    def calibrate(self, log: Log, interval: tuple[float, float]) -> Calibration:
        """Fit friction model, reference, whitening, t-laws and thresholds on the H0 interval."""
        return self.calibrate_windows(log, interval, (self.settings.window_detection,))[0]

    def calibrate_windows(
        self, log: Log, interval: tuple[float, float], windows: Sequence[int]
    ) -> tuple[Calibration, ...]:
        """:meth:`calibrate` for several detection windows N_D at once, one Calibration per window.

        Only the detection thresholds depend on N_D: the models are fitted once and shared (the very
        same objects), so that :meth:`run_many` also computes their front end once. This is what choosing
        N_D costs (evaluation, detectability).
        """
        start_s, end_s = (float(v) for v in interval)
        t = log.time_s
        if not end_s > start_s:
            raise CalibrationError(f"{log.source}: calibration interval {start_s}:{end_s} s is empty")
        if start_s < t[0] - 1e-9 or end_s > t[-1] + log.sample_period_s + 1e-9:
            raise CalibrationError(
                f"{log.source}: calibration interval {start_s}:{end_s} s lies outside the log "
                f"({t[0]:.1f}-{t[-1]:.1f} s)"
            )
        per_window = [replace(self.settings, window_detection=int(w)) for w in windows]
        head = log.slice_time(t[0], end_s)
        friction = fit_friction_model(log, self.well, start_s, end_s)
        estimates, raw, q_p, state = _observe(
            self.well, head, AdaptiveObserver(self.well, self.observer_settings, friction), self.rig_settings
        )
        in_h0 = (head.time_s >= start_s) & (state == rigstate.CIRCULATING)
        n_h0 = int(in_h0.sum())
        needed = max(MIN_CALIBRATION_SAMPLES, 2 * self.settings.window_localization)
        if n_h0 < needed:
            raise CalibrationError(
                f"{log.source}: calibration interval {start_s:g}:{end_s:g} s holds {n_h0} samples of steady "
                f"circulation, fewer than the {needed} needed (pump ramps, stops and the first "
                f"{self.rig_settings.settle_s + self.rig_settings.reference_s:g} s after each do not count)"
            )
        reference = fit_reference(
            raw[in_h0],
            q_p[in_h0],
            FLOW_CHANNEL,
            NOISE_FRICTION_EXPONENT,
            head.sample_period_s,
            self.reference_settings,
        )
        residual, _ = _track(raw, q_p, state, reference, self.reference_settings, head.sample_period_s)
        h0 = in_h0 & np.all(np.isfinite(residual), axis=1)
        n_d = len(DETECTION_CHANNELS)
        x_d, x_i = residual[:, :n_d], residual[:, n_d:]
        white_d = WhiteningFilter.fit(_longest_run(x_d, h0))
        white_i = WhiteningFilter.fit(_longest_run(x_i, h0))
        w_d, w_i = np.hsplit(_whiten(residual, white_d, white_i), [n_d])
        ok = h0 & np.all(np.isfinite(w_d), axis=1) & np.all(np.isfinite(w_i), axis=1)
        t_d, t_i = fit_multivariate_t(w_d[ok]), fit_multivariate_t(w_i[ok])
        g_d = GaussianFit(x_d[ok].mean(axis=0), np.cov(x_d[ok], rowvar=False))
        g_i = GaussianFit(x_i[ok].mean(axis=0), np.cov(x_i[ok], rowvar=False))

        s = self.settings
        valid = np.all(np.isfinite(residual), axis=1)
        fs = 1.0 / head.sample_period_s
        loc, _ = _localization_statistics(s, w_i, x_i, valid, t_i, g_i, None)
        loc_fits, loc_h = _fit_thresholds(s, loc, h0, fs, log.source)
        inflation = _window_mean_inflation(_longest_run(x_i, ok), white_i, t_i, s.window_localization)
        band = {}
        for c in estimates.columns:
            if c not in ("time_s", "adapting"):
                h0_values = estimates[c].to_numpy(dtype=float)[in_h0]
                band[c] = (float(np.nanmean(h0_values)), float(np.nanstd(h0_values)))
        calibrations = []
        for settings in per_window:
            det, _ = _detection_statistics(settings, w_d, x_d, valid, t_d, g_d)
            fits, hs = _fit_thresholds(settings, det, h0, fs, log.source)
            calibrations.append(
                Calibration(
                    settings=settings,
                    interval=(start_s, end_s),
                    well_name=self.well.name,
                    sample_period_s=head.sample_period_s,
                    friction=friction,
                    reference=reference,
                    whitening_detection=white_d,
                    whitening_localization=white_i,
                    t_detection=t_d,
                    t_localization=t_i,
                    gauss_detection=g_d,
                    gauss_localization=g_i,
                    weibull={**fits, **loc_fits},
                    thresholds={**hs, **loc_h},
                    h0_band=band,
                    n_h0_samples=n_h0,
                    localization_inflation=inflation,
                    rig=self.rig_settings,
                    reference_settings=self.reference_settings,
                    observer_settings=self.observer_settings,
                )
            )
        return tuple(calibrations)

    # ---------------------------------------------------------------------------------------- batch
    def run(self, log: Log, calibration: Calibration) -> Diagnosis:
        """Diagnose a whole log (vectorised where the stages allow; same numbers as :meth:`stream`)."""
        return self.run_many(log, [(calibration, self.settings)])[0]

    def run_many(self, log: Log, runs: Sequence[tuple[Calibration, DiagnoserSettings]]) -> list[Diagnosis]:
        """:meth:`run` for several (calibration, settings) pairs on one log; each Diagnosis is the one its
        own run gives.

        Work that is the same is done once: the front end (stages 1-4) for calibrations that share their
        fitted models (one :meth:`calibrate_windows` call), the detection GLRTs per window N_D, and the
        localization GLRTs over the union of the runs' alarms (each run keeps them only where it alarms).
        Diagnoses that share a front end share its ``estimates`` frame (read-only by convention).
        """
        cals = [_with_settings(cal, settings) for cal, settings in runs]
        judges = [_Judge(self.well, cal, self.floors) for cal in cals]
        front: dict[tuple, _FrontEnd] = {}
        detection: dict[tuple, tuple[dict, dict]] = {}
        for cal in cals:
            if _models_key(cal) not in front:
                front[_models_key(cal)] = self._front_end(log, cal)
            fe = front[_models_key(cal)]
            key = _detection_key(cal)
            if key not in detection:
                n_d = len(DETECTION_CHANNELS)
                detection[key] = _detection_statistics(
                    cal.settings,
                    fe.whitened[:, :n_d],
                    fe.residual[:, :n_d],
                    fe.valid,
                    cal.t_detection,
                    cal.gauss_detection,
                )
        # Localization is subject to prior detection (paper, Sec. 8): computed only where some run alarms.
        alarms = []
        wanted: dict[tuple, np.ndarray] = {}
        for cal, judge in zip(cals, judges, strict=True):
            fe = front[_models_key(cal)]
            alarm = fe.valid & judge.detector_alarm(detection[_detection_key(cal)][0])
            alarms.append(alarm)
            key = _localization_key(cal)
            wanted[key] = wanted[key] | alarm if key in wanted else alarm
        localization = {}
        for cal in cals:
            key = _localization_key(cal)
            if key not in localization:
                fe = front[_models_key(cal)]
                n_d = len(DETECTION_CHANNELS)
                localization[key] = _localization_statistics(
                    cal.settings,
                    fe.whitened[:, n_d:],
                    fe.residual[:, n_d:],
                    fe.valid,
                    cal.t_localization,
                    cal.gauss_localization,
                    wanted[key],
                )
        out = []
        for cal, judge, alarmed in zip(cals, judges, alarms, strict=True):
            det_g, det_start = detection[_detection_key(cal)]
            loc_g, loc_start = localization[_localization_key(cal)]
            stats = {**det_g, **{k: np.where(alarmed, g, np.nan) for k, g in loc_g.items()}}
            starts = {**det_start, **{k: np.where(alarmed, st, -1) for k, st in loc_start.items()}}
            out.append(self._decide(log, front[_models_key(cal)], cal, judge, stats, starts, alarmed))
        return out

    def _decide(
        self,
        log: Log,
        fe: _FrontEnd,
        cal: Calibration,
        judge: _Judge,
        stats: dict[str, np.ndarray],
        starts: dict[str, np.ndarray],
        alarmed: np.ndarray,
    ) -> Diagnosis:
        """Stages 7-8 over the samples: type, position and magnitude where the detector alarms, events."""
        n = len(log)
        alarm = np.zeros(n, dtype=bool)
        kinds = np.full(n, "", dtype=object)
        where = np.zeros(n, dtype=int)
        magnitude = np.full(n, np.nan)
        tail = judge.tail_length
        for k in range(n):
            if not alarmed[k]:  # what decide() would conclude at once; skip building its inputs
                judge.quiet()
                continue
            at_k = {name: g[k] for name, g in stats.items()}
            lengths = {name: np.where(st[k] >= 0, k - st[k] + 1, 0) for name, st in starts.items()}
            lo = max(0, k - tail + 1)
            alarm[k], kinds[k], where[k], magnitude[k] = judge.decide(
                at_k,
                lengths,
                fe.residual[lo : k + 1],
                fe.whitened[lo : k + 1],
                fe.q_p[k],
                fe.noise[k],
                fe.valid[k],
            )
        return _diagnosis(log, fe, stats, cal, alarm, kinds, where, magnitude, self.event_rules, self.floors)

    def stream(self, calibration: Calibration):
        """A :class:`~drilldiag.pipeline.stream.DiagnosisStream` for live monitoring."""
        from drilldiag.pipeline.stream import DiagnosisStream

        return DiagnosisStream(
            self.well, _with_settings(calibration, self.settings), self.event_rules, self.floors
        )

    def _front_end(self, log: Log, cal: Calibration) -> _FrontEnd:
        observer = AdaptiveObserver(self.well, cal.observer_settings, cal.friction)
        estimates, raw, q_p, state = _observe(self.well, log, observer, cal.rig)
        residual, noise = _track(raw, q_p, state, cal.reference, cal.reference_settings, log.sample_period_s)
        whitened = _whiten(residual, cal.whitening_detection, cal.whitening_localization)
        valid = np.all(np.isfinite(residual), axis=1)
        return _FrontEnd(estimates, raw, q_p, state, residual, noise, whitened, valid)


# ------------------------------------------------------------------------------------------- helpers


def _with_settings(cal: Calibration, settings: DiagnoserSettings) -> Calibration:
    """Thresholds belong to window lengths and P_FA: a run with other settings needs recalibration."""
    same = {k: v for k, v in settings.to_dict().items() if k not in RUN_TIME_SETTINGS} == {
        k: v for k, v in cal.settings.to_dict().items() if k not in RUN_TIME_SETTINGS
    }
    if not same:
        raise CalibrationError(
            "the calibration was made with other window lengths, false-alarm probabilities or threshold "
            "method than this run asks for: calibrate again with these settings"
        )
    return replace(cal, settings=settings)


def _observe(
    well: WellConfig, log: Log, observer: AdaptiveObserver, rig: rigstate.RigStateSettings
) -> tuple[pd.DataFrame, np.ndarray, np.ndarray, np.ndarray]:
    """Stages 1-2: observer estimates, the raw Θ_D/Θ_I channels, pump flow and rig state per sample."""
    estimates = observer.run(log).frame
    raw = _raw_channels(estimates, well.n_annulus)
    q_p = log.column(columns.PUMP_FLOW)
    ok = _observer_ok(estimates, raw)
    state = rigstate.classify(q_p, ok, rig, log.sample_period_s, log.column(columns.BACKPRESSURE_PUMP_FLOW))
    return estimates, raw, q_p, state


def _channel_names(n_annulus: int) -> list[str]:
    """Θ_D then Θ_I (eq. 4), the order of every residual and whitened array."""
    return [*DETECTION_CHANNELS, *(f"theta_a{i}" for i in range(1, n_annulus + 1))]


def _raw_channels(estimates: pd.DataFrame, n_annulus: int) -> np.ndarray:
    return estimates[_channel_names(n_annulus)].to_numpy(dtype=float)


def _raw_row(estimate: Mapping[str, float], n_annulus: int) -> np.ndarray:
    return np.array([float(estimate[c]) for c in _channel_names(n_annulus)])


def _observer_ok(estimates: pd.DataFrame, raw: np.ndarray) -> np.ndarray:
    return estimates["adapting"].to_numpy(dtype=bool) & np.all(np.isfinite(raw), axis=1)


def _track(
    raw: np.ndarray,
    q_p: np.ndarray,
    state: np.ndarray,
    model: ReferenceModel,
    settings: ReferenceSettings,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Residuals (n, c) and the noise ratio in force at each sample (n, c)."""
    tracker = ReferenceTracker(model, settings, dt)
    residual = np.empty_like(raw)
    noise = np.empty_like(raw)
    for k, (r, q, s) in enumerate(zip(raw, q_p, state, strict=True)):
        residual[k] = tracker.push(r, float(q), str(s))
        noise[k] = tracker.noise
    return residual, noise


def _whiten(residual: np.ndarray, detection: WhiteningFilter, localization: WhiteningFilter) -> np.ndarray:
    """Stage 4: Θ_D and Θ_I residuals whitened, each monitored stretch with a fresh warm start."""
    segments = _runs(np.all(np.isfinite(residual), axis=1))
    n_d = len(DETECTION_CHANNELS)
    return np.hstack(
        [detection.apply(residual[:, :n_d], segments), localization.apply(residual[:, n_d:], segments)]
    )


def _runs(ok: np.ndarray) -> tuple[tuple[int, int], ...]:
    """[start, stop) ranges where ok is True."""
    edges = np.diff(np.concatenate([[0], ok.astype(int), [0]]))
    return tuple(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist(), strict=True))


def _longest_run(x: np.ndarray, ok: np.ndarray) -> np.ndarray:
    runs = _runs(ok)
    a, b = max(runs, key=lambda r: r[1] - r[0])
    return x[a:b]


def _detection_statistics(
    s: DiagnoserSettings,
    w_d: np.ndarray,
    x_d: np.ndarray,
    valid: np.ndarray,
    t_d: MultivariateT,
    g_d: GaussianFit,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Detection GLRT traces over window N_D and their best window starts: t on the whitened Θ_D
    (eq. 14-15), multivariate and univariate Gaussian on the raw residuals."""
    nd, m = s.window_detection, s.min_window
    out = {
        "det_t": glrt.glrt_t_with_start(w_d, t_d.mu, t_d.S, t_d.nu, nd, m, valid),
        "det_gauss": glrt.glrt_gaussian_with_start(x_d, g_d.mean, g_d.cov, nd, m, valid),
        "det_uni": glrt.glrt_univariate_with_start(x_d, g_d.mean, np.diag(g_d.cov), nd, m, valid),
    }
    return {k: v[0] for k, v in out.items()}, {k: v[1] for k, v in out.items()}


def _localization_statistics(
    s: DiagnoserSettings,
    w_i: np.ndarray,
    x_i: np.ndarray,
    valid: np.ndarray,
    t_i: MultivariateT,
    g_i: GaussianFit,
    mask: np.ndarray | None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Localization GLRT traces over window N_I (t on the whitened Θ_I, Gaussian on the raw residuals).

    With ``mask`` they are computed only there, exactly (each stretch with N_I − 1 samples of history),
    and are NaN elsewhere: the N_I = 400 t-GLRT is the costliest stage and is needed only while alarmed.
    """
    ni, m = s.window_localization, s.min_window
    out = {
        "loc_t": _where(
            lambda a, b, ok: glrt.glrt_t_with_start(w_i[a:b], t_i.mu, t_i.S, t_i.nu, ni, m, ok),
            valid,
            ni,
            mask,
        ),
        "loc_gauss": _where(
            lambda a, b, ok: glrt.glrt_gaussian_with_start(x_i[a:b], g_i.mean, g_i.cov, ni, m, ok),
            valid,
            ni,
            mask,
        ),
    }
    return {k: v[0] for k, v in out.items()}, {k: v[1] for k, v in out.items()}


def _fit_thresholds(
    s: DiagnoserSettings, stats: dict[str, np.ndarray], h0: np.ndarray, fs: float, source: str
) -> tuple[dict[str, thresholds.WeibullFit], dict[str, float]]:
    """Weibull fit of each statistic's H0 values (one per channel for the univariate one) and its
    threshold: Weibull at P_FA (eq. 23-24 corrected) or, for detection, the rate-targeted one."""
    fits: dict[str, thresholds.WeibullFit] = {}
    hs: dict[str, float] = {}
    for name, g in stats.items():
        values = g[h0]
        p_fa = s.p_fa_localization if name.startswith("loc") else s.p_fa_detection
        cols = [values] if values.ndim == 1 else [values[:, c] for c in range(values.shape[1])]
        for c, v in enumerate(cols):
            key = name if values.ndim == 1 else f"{name}_{DETECTION_CHANNELS[c]}"
            fits[key] = thresholds.fit_weibull(v)
            if s.threshold_method == "rate" and not name.startswith("loc"):
                hs[key] = _rate_threshold(v, fs, s.target_false_alarms_per_hour, source)
            else:
                hs[key] = fits[key].threshold(p_fa)
    return fits, hs


def _models_key(cal: Calibration) -> tuple:
    """What the front end depends on; the fitted models by identity (shared by calibrate_windows)."""
    parts = (cal.friction, cal.reference, cal.whitening_detection, cal.whitening_localization)
    return (*map(id, parts), cal.observer_settings, cal.rig, cal.reference_settings)


def _detection_key(cal: Calibration) -> tuple:
    s = cal.settings
    return (_models_key(cal), id(cal.t_detection), id(cal.gauss_detection), s.window_detection, s.min_window)


def _localization_key(cal: Calibration) -> tuple:
    s = cal.settings
    return (
        _models_key(cal),
        id(cal.t_localization),
        id(cal.gauss_localization),
        s.window_localization,
        s.min_window,
    )


def _where(kernel, valid: np.ndarray, window: int, mask: np.ndarray | None):
    """Run ``kernel(a, b, valid[a:b])`` over the stretches of ``mask`` (all samples when None)."""
    n = len(valid)
    if mask is None:
        return kernel(0, n, valid)
    g, start = np.full(n, np.nan), np.full(n, -1, dtype=int)
    for a, b in _runs(mask):
        lo = max(0, a - window + 1)
        gs, ss = kernel(lo, b, valid[lo:b])
        g[a:b] = gs[a - lo :]
        start[a:b] = np.where(ss[a - lo :] >= 0, ss[a - lo :] + lo, -1)
    return g, start


class _Judge:
    """Per-sample decision: alarm, isolated type, located position, magnitude (shared by batch and stream)."""

    def __init__(self, well: WellConfig, cal: Calibration, floors: ReportingFloors) -> None:
        self.cal = cal
        self.s = cal.settings
        ref = cal.reference
        n_d = len(DETECTION_CHANNELS)
        shares = signatures.FrictionShares(ref.theta_bar[n_d:], ref.friction_exponent)
        self.physics = signatures.physics_signatures(well, shares)
        self.paper = signatures.paper_signatures(well.n_annulus)
        self.n_d = n_d
        self.l_d = linalg.cholesky(linalg.inv(cal.t_detection.S), lower=True)
        self.l_i = linalg.cholesky(linalg.inv(cal.t_localization.S), lower=True)
        self.step_d = _step_response(cal.whitening_detection, n_d)
        self.step_i = _step_response(cal.whitening_localization, well.n_annulus)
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
        self._last = ("", 0)

    @property
    def tail_length(self) -> int:
        """Rows of history a decision reads: the longest window."""
        return max(self.s.window_detection, self.s.window_localization)

    @property
    def detection_name(self) -> str:
        """The statistic the chosen detector alarms on: det_t, det_gauss or det_uni (one per channel)."""
        return {"t": "det_t", "gaussian": "det_gauss", "univariate": "det_uni"}[self.s.detector]

    @property
    def localization_name(self) -> str:
        """The localization statistic read with the chosen detector (t, else the Gaussian one)."""
        return "loc_t" if self.s.detector == "t" else "loc_gauss"

    def _limits(self) -> float | np.ndarray:
        h = self.cal.thresholds
        if self.s.detector == "univariate":
            return np.array([h[f"det_uni_{c}"] for c in DETECTION_CHANNELS])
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
    ) -> tuple[bool, str, int, float]:
        """Alarm, type, position (0 = none) and magnitude at sample k.

        at_k: each statistic's value at k; lengths: each statistic's best window length at k;
        residual, whitened: the latest rows up to and including k (at least the longest window);
        noise: the reference tracker's noise ratios at k (residual = deviation / (scale · noise)).
        """
        on, m = self._detector(at_k, lengths)
        if not (on and valid and m > 0):
            self.quiet()
            return False, "", 0, np.nan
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
            self._last = (choice.incident, located)
            self._age = 0
        self._age += 1
        kind, position = self._last
        change = mean_change * noise[:n_d]
        magnitude = self._magnitude(kind, change, q_p)
        if not self.floors.reached(kind, magnitude, q_p, self._bit_rise_bar(change, q_p)):
            return False, "", 0, np.nan
        return True, kind, position, magnitude

    def _candidates(self, q_p: float, noise: np.ndarray) -> list[isolation.Candidate]:
        ref = self.cal.reference
        phi = (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent
        to_residual = np.array([phi, phi, phi, q_p / ref.q_bar]) / noise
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
        """Position 1..N when the localization GLRT exceeds its threshold (eq. 20-22), else 0."""
        if kind not in LOCALIZED_TYPES:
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

    def _bit_rise_bar(self, mean_change: np.ndarray, q_p: float) -> float:
        """Extra bit pressure loss at q_p that the θ_b change means (bar)."""
        ref = self.cal.reference
        relative_b = mean_change[1] / (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent
        return float(relative_b * ref.theta_bar[1] * (q_p / REFERENCE_FLOW_LPM) ** ref.friction_exponent)

    def _magnitude(self, kind: str, mean_change: np.ndarray, q_p: float) -> float:
        """Per-sample size in the event's unit (L/min, plugged area fraction, bar)."""
        ref = self.cal.reference
        phi = (max(q_p, 1e-9) / ref.q_bar) ** ref.friction_exponent
        if kind == "lost_circulation":
            return float(-mean_change[FLOW_CHANNEL] * ref.q_bar)
        if kind == "gas_influx":
            return float(mean_change[FLOW_CHANNEL] * ref.q_bar)
        relative_b = mean_change[1] / phi
        if kind == "washout":
            # The bit passes q_p minus the leak, and θ_b ∝ q_bit² reads the bit flow: q_bit = q_p·sqrt(1+ρ_b).
            return float(q_p * (1.0 - np.sqrt(max(1.0 + relative_b, 0.0))))
        if kind == "bit_plugging":
            # θ_b ∝ 1/A²: the open area fell to A·(1+ρ_b)^(-1/2); report the plugged fraction.
            return float(1.0 - 1.0 / np.sqrt(max(1.0 + relative_b, 1e-9)))
        # pack-off: the extra annulus pressure loss at the current flow, in bar.
        theta_a = ref.theta_bar[2]
        return float(mean_change[2] / phi * theta_a * (q_p / REFERENCE_FLOW_LPM) ** ref.friction_exponent)


#: Base quantiles tried in turn by the rate calibration: the highest that leaves enough clusters.
RATE_BASE_QUANTILES = (0.99, 0.98, 0.95, 0.9)


def _rate_threshold(g: np.ndarray, fs: float, target: float, source: str) -> float:
    """Peaks-over-threshold h for ``target`` alarms per hour, from the highest workable base quantile."""
    last = None
    for q in RATE_BASE_QUANTILES:
        try:
            return thresholds.fit_rate_threshold(g, fs, target, base_quantile=q).h
        except CalibrationError as exc:
            last = exc
    raise CalibrationError(
        f"{source}: the rate-targeted threshold needs a longer incident-free interval ({last}); "
        "use about an hour of H0 data, or --threshold-method weibull"
    )


def _window_mean_inflation(x: np.ndarray, white: WhiteningFilter, t: MultivariateT, window: int) -> float:
    """How much more H0 window means of the Θ_I residuals spread than the AR(3) long-run variance says.

    The third-order filters see a few seconds of memory; slow components (coloured transmitter noise,
    the choke loop) make means over the localization window wander more. The ratio of the observed
    variance of non-overlapping window means to the predicted one (median over channels, at least 1)
    scales the covariance the localization rule uses, so that its margin is not overconfident.
    """
    n_blocks = len(x) // window
    if n_blocks < 3:
        return 1.0
    means = x[: n_blocks * window].reshape(n_blocks, window, -1).mean(axis=1)
    innovations = np.diag(t.S) * (t.nu / (t.nu - 2.0) if t.nu > 2.0 else 1.0)
    predicted = innovations / np.clip(white.mean_step_gain, 1e-3, None) ** 2 / window
    return float(max(1.0, np.median(means.var(axis=0, ddof=1) / predicted)))


def _step_response(white: WhiteningFilter, p: int) -> np.ndarray:
    """(STEP_RESPONSE_LENGTH, p): the filter's output after a unit step in every channel."""
    lead = 8
    x = np.zeros((lead + STEP_RESPONSE_LENGTH, p))
    x[lead:] = 1.0
    out = white.apply(x) - white.apply(np.zeros_like(x))
    return out[lead:]


def _diagnosis(log, fe, stats, cal, alarm, kinds, where, magnitude, rules, floors) -> Diagnosis:
    s = cal.settings
    events = build_events(alarm, log.time_s, kinds, where, magnitude, rules)
    statistics = pd.DataFrame(
        {
            "g_det_t": stats["det_t"],
            "g_det_gauss": stats["det_gauss"],
            "g_loc_t": stats["loc_t"],
            "g_loc_gauss": stats["loc_gauss"],
            **{f"g_det_uni_{c}": stats["det_uni"][:, i] for i, c in enumerate(DETECTION_CHANNELS)},
        }
    )
    monitoring = fe.state == rigstate.CIRCULATING
    return Diagnosis(
        time_s=log.time_s,
        estimates=fe.estimates,
        statistics=statistics,
        thresholds=dict(cal.thresholds),
        alarm=alarm,
        isolated_type=kinds.astype(str),
        position=where,
        monitoring=monitoring,
        rig_state=fe.state.astype(str),
        events=events,
        settings={**s.to_dict(), "event_rules": asdict(rules), "reporting_floors": asdict(floors)},
    )
