"""Calibration on an incident-free (H0) interval: the models every stage reads, and the thresholds.

:func:`calibrate_windows` fits, in order, the friction model, the H0 reference, the whitening filters,
the t laws (ECME) and Gaussian baselines, then the thresholds of each statistic (stage 6): Weibull at
P_FA (eq. 23-25, corrected; :mod:`drilldiag.detection.thresholds`) or, for detection with
``threshold_method="rate"``, a peaks-over-threshold level for a target number of false alarms per hour.
It also records the H0 band (mean and spread of every estimate column under H0) that the dashboard
draws. The :class:`Calibration` it returns serialises to JSON (:mod:`drilldiag.pipeline.serialize`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from drilldiag.detection import thresholds
from drilldiag.detection.arrivals import (
    MIN_ARRIVALS,
    ArrivalModel,
    annulus_friction_at_arrivals,
    fit_arrival_model,
)
from drilldiag.errors import CalibrationError
from drilldiag.estimation.friction import fit_friction_model
from drilldiag.estimation.observer import AdaptiveObserver, ObserverSettings
from drilldiag.estimation.tdist import MultivariateT, fit_multivariate_t
from drilldiag.estimation.whitening import WhiteningFilter
from drilldiag.friction_laws import FrictionModel
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout, full_layout
from drilldiag.logs.log import Log
from drilldiag.masks import true_runs
from drilldiag.pipeline import rigstate
from drilldiag.pipeline.front_end import (
    DETECTION_CHANNELS,
    FrontEndModels,
    observe,
    raw_channels,
    track,
    whiten,
)
from drilldiag.pipeline.plausibility import check_units_against_physics
from drilldiag.pipeline.reference import ReferenceModel, ReferenceSettings, fit_reference
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.stationarity import stationarity_notices
from drilldiag.pipeline.statistics import GaussianFit, detection_glrts, localization_glrts, traces
from drilldiag.sensors import ChannelNoise, measure_noise
from drilldiag.well import WellConfig

#: Shortest steady circulation a calibration accepts, in seconds (1200 samples at 10 Hz)...
MIN_CALIBRATION_S = 120.0
#: ...and never fewer samples than this, whatever the logging rate: the AR(3) whitening, the t law of
#: up to 4 + N channels and the Weibull tail are fitted on them (at 10 s logging: 2000 s, not 3.3 h).
MIN_CALIBRATION_SAMPLES = 200
#: e in the residual scaling (q_p/q̄)^e (reference.py): the friction characteristics (Darcy turbulent,
#: orifice) are close to q², so transmitter noise divided by f(q) scales with about the second power.
NOISE_FRICTION_EXPONENT = 2.0
#: Settings a run may change without recalibrating (they do not enter thresholds).
RUN_TIME_SETTINGS = ("detector", "isolation", "signature_set")
#: Base quantiles tried in turn by the rate calibration: the highest that leaves enough clusters.
RATE_BASE_QUANTILES = (0.99, 0.98, 0.95, 0.9)


@dataclass(frozen=True)
class Calibration:
    """Everything learned from the H0 interval; serialises to JSON (``save_calibration``).

    ``h0_band``: mean and standard deviation under H0 of every estimate column (the one owner of that
    band: the dashboard draws it from here). ``sensor_noise``: each channel's noise on the interval, which
    the sensor validation's tolerances are built from (empty in a calibration saved before it existed:
    then no channel is validated). ``layout``: the sensor layout calibrated (None in files
    written before layouts: the full layout).
    """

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
    sensor_noise: dict[str, ChannelNoise] = field(default_factory=dict)
    layout: SensorLayout | None = None
    #: The H0 relation of a mud-pulse p_a1 to the surface readings (drilldiag.detection.arrivals), which
    #: the judge reads on its arrivals to tell a pack-off from a plugging; None without one.
    arrivals: ArrivalModel | None = None

    @property
    def sensor_layout(self) -> SensorLayout:
        """The layout calibrated (the full one for a calibration saved before layouts existed)."""
        return self.layout or full_layout(self.reference.n_channels - len(DETECTION_CHANNELS))

    @property
    def front_end_models(self) -> FrontEndModels:
        """The models stages 1-4 read."""
        return FrontEndModels(
            self.friction,
            self.observer_settings,
            self.rig,
            self.reference,
            self.reference_settings,
            self.whitening_detection,
            self.whitening_localization,
            self.sensor_layout,
        )


def check_calibration_interval(log: Log, interval: Sequence[float]) -> tuple[float, float]:
    """(start_s, end_s) of a calibration interval that is not empty and lies inside the log (up to one
    sample period past its last row); CalibrationError naming the log otherwise."""
    start_s, end_s = (float(v) for v in interval)
    t = log.time_s
    if not end_s > start_s:
        raise CalibrationError(f"{log.source}: calibration interval {start_s}:{end_s} s is empty")
    if start_s < t[0] - 1e-9 or end_s > t[-1] + log.sample_period_s + 1e-9:
        raise CalibrationError(
            f"{log.source}: calibration interval {start_s}:{end_s} s lies outside the log "
            f"({t[0]:.1f}-{t[-1]:.1f} s)"
        )
    return start_s, end_s


def samples_needed(settings: DiagnoserSettings, sample_period_s: float = 0.1) -> int:
    """Fewest samples of steady circulation a calibration accepts at this logging rate: MIN_CALIBRATION_S
    of data, at least MIN_CALIBRATION_SAMPLES, and two localization windows (N_I is in samples)."""
    return max(
        round(MIN_CALIBRATION_S / sample_period_s), MIN_CALIBRATION_SAMPLES, 2 * settings.window_localization
    )


def check_windows_fit(log: Log, interval: Sequence[float], windows: dict[str, int]) -> None:
    """Every GLRT window must fit in the calibration interval: its H0 statistics are what set the
    threshold. Checked before any stage runs, so that a mistyped window is an error, not an hour's run."""
    start_s, end_s = interval
    rows = int(np.count_nonzero((log.time_s >= start_s) & (log.time_s <= end_s)))
    for name, n in windows.items():
        if n > rows:
            raise CalibrationError(
                f"{log.source}: setting '{name}' = {n} samples ({n * log.sample_period_s:g} s) is longer "
                f"than the calibration interval {start_s:g}:{end_s:g} s ({rows} samples): a window must fit "
                "in the incident-free data that calibrates its threshold"
            )


def calibrate_windows(
    well: WellConfig,
    log: Log,
    interval: Sequence[float],
    windows: Sequence[int],
    settings: DiagnoserSettings,
    observer_settings: ObserverSettings,
    rig_settings: rigstate.RigStateSettings,
    reference_settings: ReferenceSettings,
    pulsed_pwd: tuple[str, np.ndarray, float] | None = None,
) -> tuple[Calibration, ...]:
    """One Calibration per detection window N_D in ``windows`` (the other settings from ``settings``).

    Only the detection thresholds depend on N_D: the models are fitted once and shared (the very same
    objects), so that a run over several of them computes their front end once. ``pulsed_pwd``: a
    mud-pulse p_a1 that ``log`` leaves out — (its column, its values on the log's rows, NaN between
    arrivals, and the well's G_a for it) — whose H0 relation is fitted on the arrivals (``arrivals``).
    """
    start_s, end_s = check_calibration_interval(log, interval)
    longest = {
        "window_detection": max(int(w) for w in windows),
        "window_localization": settings.window_localization,
    }
    check_windows_fit(log, (start_s, end_s), longest)
    check_units_against_physics(well, log, (start_s, end_s), rig_settings.min_flow_lpm)
    t = log.time_s
    per_window = [replace(settings, window_detection=int(w)) for w in windows]
    head = log.slice_time(t[0], end_s)
    layout = log.layout
    friction = fit_friction_model(log, well, start_s, end_s)
    estimates, q_p, state = observe(
        well, head, AdaptiveObserver(well, observer_settings, friction, layout=layout), rig_settings
    )
    raw = raw_channels(estimates, layout)
    in_h0 = (head.time_s >= start_s) & (state == rigstate.CIRCULATING)
    n_h0 = int(in_h0.sum())
    needed = samples_needed(settings, head.sample_period_s)
    if n_h0 < needed:
        raise CalibrationError(
            f"{log.source}: calibration interval {start_s:g}:{end_s:g} s holds {n_h0} samples of steady "
            f"circulation, fewer than the {needed} needed (pump ramps, stops and the first "
            f"{rig_settings.settle_s + rig_settings.reference_s:g} s after each do not count)"
        )
    reference = fit_reference(
        raw[in_h0],
        q_p[in_h0],
        layout.flow_channel,
        NOISE_FRICTION_EXPONENT,
        head.sample_period_s,
        reference_settings,
        pressure_transmitter_noise(head, in_h0),
    )
    residual, _, _ = track(raw, q_p, state, reference, reference_settings, head.sample_period_s)
    h0 = in_h0 & np.all(np.isfinite(residual), axis=1)
    n_d = len(layout.detection_channels)
    x_d, x_i = residual[:, :n_d], residual[:, n_d:]
    white_d = WhiteningFilter.fit(_longest_run(x_d, h0))
    white_i = WhiteningFilter.fit(_longest_run(x_i, h0))
    w_d, w_i = np.hsplit(whiten(residual, white_d, white_i, n_d), [n_d])
    ok = h0 & np.all(np.isfinite(w_d), axis=1) & np.all(np.isfinite(w_i), axis=1)
    t_d, t_i = fit_multivariate_t(w_d[ok]), fit_multivariate_t(w_i[ok])
    g_d = GaussianFit(x_d[ok].mean(axis=0), np.cov(x_d[ok], rowvar=False))
    g_i = GaussianFit(x_i[ok].mean(axis=0), np.cov(x_i[ok], rowvar=False))

    s = settings
    valid = np.all(np.isfinite(residual), axis=1)
    fs = 1.0 / head.sample_period_s
    # Only the H0 samples' statistics are fitted: the traces are computed there alone (exactly, each
    # stretch with its window's history), not over the whole head of the log before the interval.
    loc, _ = traces(
        localization_glrts(t_i, g_i), w_i, x_i, valid, s.window_localization, s.min_window, mask=h0
    )
    loc_fits, loc_h = fit_thresholds(s, loc, h0, fs, log.source, layout.detection_channels)
    inflation = window_mean_inflation(_longest_run(x_i, ok), white_i, t_i, s.window_localization)
    band = h0_band(estimates, in_h0)
    notices = stationarity_notices(
        w_d[ok], settings.window_detection, (start_s, end_s), layout.detection_channels
    )
    sensor_noise = measure_noise(log, (start_s, end_s))
    arrivals = None
    if pulsed_pwd is not None:
        arrivals, note = _fit_arrivals(pulsed_pwd, head, estimates, in_h0, friction, settings)
        notices = (*notices, *note)
    detection = detection_glrts(t_d, g_d)
    calibrations = []
    for window_settings in per_window:
        det, _ = traces(
            detection, w_d, x_d, valid, window_settings.window_detection, window_settings.min_window, h0
        )
        fits, hs = fit_thresholds(window_settings, det, h0, fs, log.source, layout.detection_channels)
        calibrations.append(
            Calibration(
                settings=window_settings,
                interval=(start_s, end_s),
                well_name=well.name,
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
                rig=rig_settings,
                reference_settings=reference_settings,
                observer_settings=observer_settings,
                sensor_noise=sensor_noise,
                notices=notices,
                layout=layout,
                arrivals=arrivals,
            )
        )
    return tuple(calibrations)


def _fit_arrivals(
    pulsed_pwd: tuple[str, np.ndarray, float],
    head: Log,
    estimates: pd.DataFrame,
    in_h0: np.ndarray,
    friction: FrictionModel,
    settings: DiagnoserSettings,
) -> tuple[ArrivalModel | None, tuple[str, ...]]:
    """The arrival model of a mud-pulse p_a1 on the calibration rows (and a notice when too few came)."""
    channel, values, hydrostatic = pulsed_pwd
    p_a1 = values[: len(head)]
    q_bit = estimates["q_bit_hat"].to_numpy(dtype=float)
    f_q = annulus_friction_at_arrivals(p_a1, q_bit, friction.annulus.scalar())
    p_c = head.column(columns.CHOKE_PRESSURE)
    model = fit_arrival_model(channel, p_a1, p_c, f_q, in_h0, hydrostatic, settings.p_fa_localization)
    if model is not None:
        return model, ()
    n = int(np.count_nonzero(in_h0 & np.isfinite(p_a1)))
    return None, (
        f"{channel} by mud pulse: {n} value(s) arrived in steady circulation in the calibration interval, "
        f"fewer than the {MIN_ARRIVALS} its H0 relation needs; bit plugging and pack-off stay each other's "
        "alternative",
    )


def check_layout(log: Log, cal: Calibration) -> None:
    """A calibration diagnoses only logs of the sensor layout it was fitted on (its channels)."""
    if log.layout != cal.sensor_layout:
        raise CalibrationError(
            f"{log.source}: the log's sensor layout is {log.layout.describe()} but the calibration was made "
            f"on {cal.sensor_layout.describe()}: calibrate on a log with the same channels"
        )


def with_run_settings(cal: Calibration, settings: DiagnoserSettings) -> Calibration:
    """The calibration with a run's settings; only RUN_TIME_SETTINGS may differ from its own, since
    thresholds belong to window lengths, P_FA and the threshold method."""
    same = {k: v for k, v in settings.to_dict().items() if k not in RUN_TIME_SETTINGS} == {
        k: v for k, v in cal.settings.to_dict().items() if k not in RUN_TIME_SETTINGS
    }
    if not same:
        raise CalibrationError(
            "the calibration was made with other window lengths, false-alarm probabilities or threshold "
            "method than this run asks for: calibrate again with these settings"
        )
    return replace(cal, settings=settings)


def pressure_transmitter_noise(log: Log, rows: np.ndarray) -> float:
    """White noise of the choke and downhole pressure transmitters on ``rows``, in bar: the median over
    them of the standard deviation of first differences between consecutive rows, / √2.

    The pump pressure is left out (pump pulsation is not transmitter noise). First differences cancel
    the slow part of the signal (set-point moves, drift) and keep the white noise, √2 times over.
    """
    pair = rows[1:] & rows[:-1]
    names = [columns.CHOKE_PRESSURE, *columns.annulus_pressures(log.n_annulus)]
    if log.bit_pressure:
        names.append(columns.BIT_PRESSURE)
    sigmas = []
    for name in names:
        step = np.diff(log.column(name))[pair]
        step = step[np.isfinite(step)]
        if len(step) > 1:
            sigmas.append(float(np.std(step) / np.sqrt(2.0)))
    return float(np.median(sigmas))


def h0_band(estimates: pd.DataFrame, in_h0: np.ndarray) -> dict[str, tuple[float, float]]:
    """(mean, standard deviation) under H0 of every estimate column but time and the adapting flag."""
    band = {}
    for c in estimates.columns:
        if c not in ("time_s", "adapting"):
            h0_values = estimates[c].to_numpy(dtype=float)[in_h0]
            band[c] = (float(np.nanmean(h0_values)), float(np.nanstd(h0_values)))
    return band


def fit_thresholds(
    s: DiagnoserSettings,
    stats: dict[str, np.ndarray],
    h0: np.ndarray,
    fs: float,
    source: str,
    channels: Sequence[str],
) -> tuple[dict[str, thresholds.WeibullFit], dict[str, float]]:
    """Weibull fit of each statistic's H0 values (one per channel for the univariate one, named by
    ``channels``, the layout's Θ_D) and its threshold: Weibull at P_FA (eq. 23-24 corrected) or, for
    detection, the rate-targeted one."""
    fits: dict[str, thresholds.WeibullFit] = {}
    hs: dict[str, float] = {}
    for name, g in stats.items():
        values = g[h0]
        p_fa = s.p_fa_localization if name.startswith("loc") else s.p_fa_detection
        cols = [values] if values.ndim == 1 else [values[:, c] for c in range(values.shape[1])]
        for c, v in enumerate(cols):
            key = name if values.ndim == 1 else f"{name}_{channels[c]}"
            fits[key] = thresholds.fit_weibull(v)
            if s.threshold_method == "rate" and not name.startswith("loc"):
                hs[key] = rate_threshold(v, fs, s.target_false_alarms_per_hour, source)
            else:
                hs[key] = fits[key].threshold(p_fa)
    return fits, hs


def rate_threshold(g: np.ndarray, fs: float, target: float, source: str) -> float:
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


def window_mean_inflation(x: np.ndarray, white: WhiteningFilter, t: MultivariateT, window: int) -> float:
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


def _longest_run(x: np.ndarray, ok: np.ndarray) -> np.ndarray:
    a, b = max(true_runs(ok), key=lambda r: r[1] - r[0])
    return x[a:b]
