"""Stand-ins for the drilldiag core, so the dashboard is tested on its own: a synthetic canonical log
with a known lost-circulation incident, a reader, a toy diagnoser and Weibull helpers with the core's
method names. The toy diagnosis is not the paper's method; it only has the right shape and meaning.
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from drilldiag.errors import LogError
from drilldiag.live.changes import EventTracker
from drilldiag.live.incremental import LiveUpdate
from drilldiag.live.replay import LogReplay
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.pipeline.results import Diagnosis, Event
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.pipeline.stream import StreamStep

SAMPLE_RATE_HZ = 10.0
#: Steps in which the stand-in core sleeps its delay, telling its progress after each.
FAKE_PROGRESS_STEPS = 20
INCIDENT = {
    "type": "lost_circulation",
    "position": 2,
    "start_s": 1200.0,
    "end_s": 1500.0,
    "magnitude": 120.0,
    "magnitude_unit": "lpm",
}


def synthetic_frame(duration_s: float = 2400.0, seed: int = 1, n_annulus: int = 4) -> pd.DataFrame:
    """A flow-loop-like log at 10 Hz: steady pumping, a 120 L/min loss between 1200 s and 1500 s."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration_s, 1.0 / SAMPLE_RATE_HZ)
    loss = np.where((t >= INCIDENT["start_s"]) & (t < INCIDENT["end_s"]), INCIDENT["magnitude"], 0.0)
    q_p = 1500.0 + rng.normal(0, 2.0, t.size)
    frame = {
        columns.TIME: t,
        columns.PUMP_FLOW: q_p,
        columns.BACKPRESSURE_PUMP_FLOW: np.zeros_like(t),
        columns.CHOKE_OPENING: 30.0 + rng.normal(0, 0.1, t.size),
        columns.PUMP_PRESSURE: 60.0 - 0.02 * loss + rng.normal(0, 0.2, t.size),
        columns.CHOKE_PRESSURE: 20.0 - 0.01 * loss + rng.normal(0, 0.1, t.size),
        columns.CHOKE_FLOW: q_p - loss + rng.normal(0, 3.0, t.size),
        columns.BIT_PRESSURE: 50.0 + rng.normal(0, 0.2, t.size),
    }
    for i in range(1, n_annulus + 1):
        frame[columns.annulus_pressure(i)] = 40.0 - 4.0 * i + rng.normal(0, 0.1, t.size)
    frame["ref_q_loss_lpm"] = loss
    return pd.DataFrame(frame)


def write_sample_dir(folder: Path, duration_s: float = 2400.0) -> Path:
    """A sample_data/ folder with one case, its truth file and index.json."""
    folder.mkdir(parents=True, exist_ok=True)
    synthetic_frame(duration_s).to_csv(folder / "loss_demo.csv", index=False)
    (folder / "loss_demo.truth.json").write_text(
        json.dumps({"calibration": [0.0, 600.0], "incidents": [INCIDENT]})
    )
    (folder / "index.json").write_text(
        json.dumps(
            [
                {
                    "name": "loss_demo",
                    "file": "loss_demo.csv",
                    "title": "Lost circulation in segment 2",
                    "story": "A 120 L/min loss opens 20 minutes in and heals five minutes later.",
                }
            ]
        )
    )
    return folder


@dataclass(frozen=True)
class FakeWeibull:
    scale: float
    shape: float

    def threshold(self, p: float) -> float:
        return self.scale * (-np.log(p)) ** (1.0 / self.shape)

    def sf(self, h: float) -> float:
        return float(np.exp(-((h / self.scale) ** self.shape)))


@dataclass(frozen=True)
class FakeCalibration:
    """The fields of drilldiag's Calibration that the dashboard and the report read."""

    settings: DiagnoserSettings
    interval: tuple[float, float]
    weibull: dict[str, FakeWeibull]
    thresholds: dict[str, float]
    h0_band: dict[str, tuple[float, float]]
    n_h0_samples: int
    notices: tuple[str, ...] = ()


def _moving_glrt(z: np.ndarray, window: int) -> np.ndarray:
    """window/2 · (mean of the last `window` z)², causal; NaN before a full window."""
    c = np.concatenate([[0.0], np.cumsum(z)])
    g = np.full(z.size, np.nan)
    g[window - 1 :] = window / 2.0 * ((c[window:] - c[:-window]) / window) ** 2
    return g + 1e-9


class FakeCore:
    """The Core protocol of app.engine with toy numerics; counts diagnoses to check the cache."""

    def __init__(self, delay_s: float = 0.0) -> None:
        self.diagnoses = 0
        self.wells: list[str | None] = []  # the name of the well of each diagnosis, in order
        self.delay_s = delay_s  # a slow diagnosis, to test progress and cancel

    def read_log(self, source, name: str, well=None, mapping=None) -> Log:
        raw = source.read_bytes() if isinstance(source, Path) else source
        try:
            frame = (
                pd.read_parquet(io.BytesIO(raw))
                if name.endswith(".parquet")
                else pd.read_csv(io.BytesIO(raw))
            )
        except Exception as exc:  # the real reader names the problem; the fake just passes it on
            raise LogError(f"{name}: cannot be read as a table ({exc})") from None
        missing = [c for c in columns.REQUIRED if c not in frame.columns]
        if missing:
            raise LogError(f"{name}: required column '{missing[0]}' is missing")
        n = sum(1 for c in frame.columns if c.startswith("p_a") and c.endswith("_bar"))
        if well is not None and n != well.n_annulus:  # the core's check, in the core's words
            raise LogError(
                f"{name}: the log has {n} annulus pressure column(s) but the well configuration "
                f"{well.source} has {well.n_annulus} annulus sensors"
            )
        return Log(
            frame=frame,
            source=name,
            n_annulus=n,
            sample_period_s=1.0 / SAMPLE_RATE_HZ,
            segments=((0, len(frame)),),
            bridged=np.zeros(len(frame), bool),
        )

    def diagnose(self, log: Log, interval_s, settings: DiagnoserSettings, well=None, progress=None):
        self.diagnoses += 1
        self.wells.append(None if well is None else well.name)
        for step in range(FAKE_PROGRESS_STEPS):  # the delay in steps, each told as the real core tells
            if progress is not None:
                progress(step / FAKE_PROGRESS_STEPS, "stand-in")
            time.sleep(self.delay_s / FAKE_PROGRESS_STEPS)
        if progress is not None:
            progress(1.0, "done")
        t = log.time_s
        smooth = lambda y: pd.Series(y).ewm(alpha=0.2).mean().to_numpy()  # noqa: E731
        dq = smooth(log.column(columns.PUMP_FLOW) - log.column(columns.CHOKE_FLOW))
        h0 = (t >= interval_s[0]) & (t < interval_s[1])
        z = (dq - dq[h0].mean()) / dq[h0].std()
        estimates = pd.DataFrame(
            {
                "p_p_hat": smooth(log.column(columns.PUMP_PRESSURE)),
                "p_c_hat": smooth(log.column(columns.CHOKE_PRESSURE)),
                "q_bit_hat": smooth(log.column(columns.PUMP_FLOW)),
                "q_c_hat": smooth(log.column(columns.CHOKE_FLOW)),
                "theta_c": 1.0 + 0.001 * z,
                "theta_d": 12.0 + 0.01 * z,
                "theta_b": 10.0 + 0.01 * z,
                "theta_a": 8.0 - 0.2 * z,
                "dq_hat": dq,
                **{
                    f"theta_a{i}": 2.0 - (0.3 * z if i == 2 else 0.01 * z)
                    for i in range(1, log.n_annulus + 1)
                },
            }
        )
        g = {}
        for stage, window in (("det", settings.window_detection), ("loc", settings.window_localization)):
            g[f"g_{stage}_t"] = _moving_glrt(z, window)
            g[f"g_{stage}_gauss"] = 1.3 * g[f"g_{stage}_t"]
        statistics = pd.DataFrame(g)
        # Keyed as the core keys Calibration.thresholds: the statistic's column without its g_.
        thresholds = {}
        for col in statistics:
            p_fa = settings.p_fa_detection if "_det_" in col else settings.p_fa_localization
            thresholds[col.removeprefix("g_")] = self.fit_weibull(statistics[col].to_numpy()[h0]).threshold(
                p_fa
            )
        key = "det_t" if settings.detector == "t" else "det_gauss"
        alarm = np.nan_to_num(statistics[f"g_{key}"].to_numpy()) > thresholds[key]
        events, kinds, positions = [], np.full(t.size, "", dtype=object), np.zeros(t.size, int)
        padded = np.concatenate([[False], alarm, [False]]).astype(int)
        edges = np.flatnonzero(np.diff(padded))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            events.append(
                Event("lost_circulation", 2, float(t[a]), float(t[b - 1]), float(dq[a:b].mean()), "lpm")
            )
            kinds[a:b], positions[a:b] = "lost_circulation", 2
        return Diagnosis(
            time_s=t,
            estimates=estimates,
            statistics=statistics,
            thresholds=thresholds,
            alarm=alarm,
            isolated_type=kinds,
            position=positions,
            monitoring=np.ones(t.size, bool),
            rig_state=np.full(t.size, "drilling", dtype=object),
            events=tuple(events),
            settings=settings.to_dict(),
        ), FakeCalibration(
            settings=settings,
            interval=(float(interval_s[0]), float(interval_s[1])),
            weibull={
                c.removeprefix("g_"): self.fit_weibull(statistics[c].to_numpy()[h0]) for c in statistics
            },
            thresholds=thresholds,
            h0_band=self._h0_band(estimates, h0),
            n_h0_samples=int(h0.sum()),
        )

    @staticmethod
    def _h0_band(estimates: pd.DataFrame, h0: np.ndarray) -> dict[str, tuple[float, float]]:
        """Calibration.h0_band as the core records it: (mean, σ) of each estimate over the H0 rows."""
        return {c: (float(np.nanmean(v[h0])), float(np.nanstd(v[h0]))) for c, v in estimates.items()}

    def calibrate(self, log: Log, interval_s, settings: DiagnoserSettings, well):
        return ("fake calibration", tuple(interval_s))

    def replay(self, log: Log, calibration, well) -> LogReplay:
        return LogReplay(log, FakeLive())

    def fit_weibull(self, g: np.ndarray) -> FakeWeibull:
        g = g[np.isfinite(g) & (g > 0)]
        shape, _, scale = stats.weibull_min.fit(g, floc=0)
        return FakeWeibull(float(scale), float(shape))

    def probability_plot(self, g: np.ndarray):
        """Sorted g and ln(−ln(1 − F)), as the core's probability plot gives them."""
        g = np.sort(g[np.isfinite(g) & (g > 0)])
        F = (np.arange(1, g.size + 1) - 0.3) / (g.size + 0.4)
        return g, np.log(-np.log1p(-F))

    def false_alarm_rates(self, p_fa: float, sample_rate_hz: float, window: int, g_h0, h: float):
        return p_fa * sample_rate_hz * 3600.0 / window, None

    def empirical_exceedance(self, g: np.ndarray, h: float) -> float:
        g = g[np.isfinite(g)]
        return float(np.mean(g > h)) if g.size else float("nan")


class FakeLive:
    """The incremental diagnosis with toy numerics: alarmed inside INCIDENT, its event reported by the real
    EventTracker as the log time passes it."""

    thresholds = (10.0, 5.0)

    def __init__(self) -> None:
        self.tracker = EventTracker(30.0)
        self.now = float("nan")

    def push(self, samples) -> LiveUpdate:
        steps = tuple(self._step(float(s[columns.TIME])) for s in samples)
        if not steps:
            return LiveUpdate()
        self.now = steps[-1].time_s
        return LiveUpdate(steps, tuple(self.tracker.changes(self._events(), self.now)))

    def finish(self):
        return tuple(self.tracker.finish(self._events(), self.now))

    def _step(self, t: float) -> StreamStep:
        inside = INCIDENT["start_s"] <= t <= INCIDENT["end_s"]
        estimates = {"dq_hat": -120.0 if inside else 0.0, "theta_b": 10.0, "theta_a": 8.0}
        kind, position = ("lost_circulation", 2) if inside else ("", 0)
        magnitude = 120.0 if inside else float("nan")
        g = (20.0, 8.0) if inside else (1.0, float("nan"))
        return StreamStep(t, "circulating", *g, inside, kind, position, magnitude, estimates)

    def _events(self) -> tuple[Event, ...]:
        if not self.now >= INCIDENT["start_s"] + 1.0:
            return ()
        end = min(self.now, INCIDENT["end_s"])
        return (Event("lost_circulation", 2, INCIDENT["start_s"], end, 120.0, "lpm"),)


BUNDLED_WELL_TOML = Path(__file__).resolve().parents[2] / "drilldiag" / "data" / "flow_loop.toml"


def well_toml(name: str, length_m: float, positions_m: tuple[float, ...], nozzle_area_m2: float) -> str:
    """The bundled loop's well file with another name, length, annulus sensors and bit: another well."""
    text = BUNDLED_WELL_TOML.read_text(encoding="utf-8")
    replaced = {
        'name = "IRIS 1400 m horizontal flow loop"': f'name = "{name}"',
        "length_m = 1400.0 ": f"length_m = {length_m} ",
        "length_m = 1400.0\n": f"length_m = {length_m}\n",
        "nozzle_area_m2 = 5.9e-4": f"nozzle_area_m2 = {nozzle_area_m2}",
        "positions_m = [2.0, 350.0, 600.0, 900.0]": f"positions_m = {list(positions_m)}",
        "heights_m = [-3.0, -1.5, 0.5, -0.5]": f"heights_m = {[0.0] * len(positions_m)}",
    }
    for old, new in replaced.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


#: A second well for library tests: half the loop's length, three annulus sensors, a smaller bit.
SHORT_WELL = {
    "name": "700 m test loop",
    "length_m": 700.0,
    "positions_m": (2.0, 250.0, 450.0),
    "nozzle_area_m2": 4.5e-4,
}


#: The library's second well: 1000 m, four annulus sensors elsewhere than the loop's, another bit.
LONG_WELL = {
    "name": "Rig 7 1000 m loop",
    "length_m": 1000.0,
    "positions_m": (2.0, 250.0, 430.0, 640.0),
    "nozzle_area_m2": 5.0e-4,
}


def write_library(root: Path, long_log_s: float = 2400.0) -> Path:
    """A library of two wells and three logs: loop/ (a folder well.toml, the 700 m 3-sensor loop) with
    two logs, one of them with a truth file; long/ with one long Parquet log and its own NAME.well.toml
    (a 1000 m 4-sensor well)."""
    (root / "loop").mkdir(parents=True)
    (root / "long").mkdir(parents=True)
    (root / "loop" / "well.toml").write_text(well_toml(**SHORT_WELL))
    synthetic_frame(2000.0, seed=2, n_annulus=3).to_csv(root / "loop" / "first.csv", index=False)
    synthetic_frame(1800.0, seed=3, n_annulus=3).to_parquet(root / "loop" / "second.parquet", index=False)
    (root / "loop" / "second.truth.json").write_text(
        json.dumps({"calibration": [100.0, 700.0], "incidents": []})
    )
    (root / "long" / "day.well.toml").write_text(well_toml(**LONG_WELL))
    synthetic_frame(long_log_s, seed=4).to_parquet(root / "long" / "day.parquet", index=False)
    return root
