"""Validation rules of a log, each an error or a documented handling (docs/log_formats.md).

Errors are :class:`~drilldiag.errors.LogError` naming file, column and row (data rows count from 1, as in a
spreadsheet below its header; for CSV the file line is given too). Handlings return plain-words notices.

Thresholds (module constants, documented in docs/log_formats.md):

* pressure below ``MIN_PRESSURE_BAR`` (−1 bar gauge: full vacuum) is impossible;
* choke opening outside 0–100 % by more than ``CHOKE_TOLERANCE_PCT`` is impossible;
* pump flows (stroke counters) below −max(``FLOW_TOLERANCE_LPM``, ``FLOW_TOLERANCE_FRACTION`` × the
  column's largest reading) are impossible (smaller negative readings are rounding or a transient at
  rest, kept as measured); the choke's Coriolis meter reads noise around zero at rest and spurious values
  with gas, so its limit is ``CORIOLIS_TOLERANCE_FRACTION`` of its largest reading (at least the pump
  rule's) — a sign or column error reads near −span, far beyond — and readings between the pump rule's
  limit and that are kept as measured with a notice that counts them;
* sampling is regular when every step is within ``JITTER_FRACTION`` of the period (the median step,
  snapped to a round logger period within ``SNAP_FRACTION``), otherwise the log is resampled onto it;
* NaN gaps of at most ``MAX_BRIDGE_S`` (or ``MAX_BRIDGE_PERIODS`` sample periods, whichever is longer) are
  bridged linearly, longer ones split the log into segments.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from drilldiag.errors import LogError
from drilldiag.logs import columns, layout
from drilldiag.masks import true_runs

MIN_PRESSURE_BAR = -1.0
CHOKE_TOLERANCE_PCT = 0.5
FLOW_TOLERANCE_LPM = 10.0
FLOW_TOLERANCE_FRACTION = 0.02
CORIOLIS_TOLERANCE_FRACTION = 0.10
JITTER_FRACTION = 0.01
SNAP_FRACTION = 0.02
MAX_BRIDGE_S = 2.0
#: Slowest sampling accepted: twice a 10 s logger's period (mud-pulse telemetry sends one value every
#: 5-20 s); anything slower is more likely a time column in ms read as s than a log to diagnose.
MAX_SAMPLE_PERIOD_S = 20.0
#: Slow logs (1-10 s a sample) bridge up to this many periods: a single missing sample at 10 s logging is
#: 10 s, and splitting the log there would restart the observer for nothing.
MAX_BRIDGE_PERIODS = 3
#: Values beyond these cannot be bar or L/min on any rig: the unit is wrong (psi, kPa, Pa, mL/min ...).
MAX_SURFACE_PRESSURE_BAR = 1035.0  # 15 000 psi, the highest-rated surface MPD equipment
MAX_DOWNHOLE_PRESSURE_BAR = 2070.0  # 30 000 psi
MAX_FLOW_LPM = 20_000.0  # ~5 300 gpm, beyond any mud pump
#: A pump flow that never reaches this while not all zero reads like m³/s or m³/min.
MIN_PUMPING_FLOW_LPM = 2.0
_SHOWN = 5  # occurrences listed in one message

RowName = Callable[[int], str]
_ANNULUS = re.compile(r"^p_a(\d+)_bar$")


def _listing(rows: Sequence[int], row: RowName, values: Sequence[object] | None = None) -> str:
    shown = [
        row(int(i)) + (f" ({values[k]!r})" if values is not None else "") for k, i in enumerate(rows[:_SHOWN])
    ]
    more = f" and {len(rows) - _SHOWN} more" if len(rows) > _SHOWN else ""
    return ", ".join(shown) + more


def annulus_columns(names: Sequence[str]) -> list[str]:
    return [c for c in names if _ANNULUS.match(c)]


def check_columns(names: Sequence[str], n_annulus: int, file: str, well_source: str) -> None:
    """Required columns present; the annulus columns are exactly p_a1_bar..p_aN_bar of the well (N may
    be 0); p_d_bar is optional."""
    missing = [c for c in columns.REQUIRED if c not in names]
    if missing:
        raise LogError(
            f"{file}: missing required column(s) {', '.join(missing)}; the file has {', '.join(names)}. "
            "A mapping file (--mapping) renames channels such as SPPA, CHKP, MFIA, MFOA"
        )
    layout.check_annulus(annulus_columns(names), n_annulus, file, well_source)


def to_numbers(series: pd.Series, column: str, file: str, row: RowName) -> np.ndarray:
    """Column as floats; a cell that is neither a number nor empty is an error naming its rows."""
    if pd.api.types.is_bool_dtype(series) or not pd.api.types.is_numeric_dtype(series):
        numbers = pd.to_numeric(series, errors="coerce")
        text = series.astype("string").str.strip()
        bad = np.flatnonzero(numbers.isna().to_numpy() & series.notna().to_numpy() & (text != "").to_numpy())
        if len(bad):
            raise LogError(
                f"{file}: column {column} holds cells that are not numbers: "
                f"{_listing(bad, row, [series.iloc[i] for i in bad[:_SHOWN]])}"
            )
        series = numbers
    values = series.to_numpy(dtype=float, na_value=np.nan)
    infinite = np.flatnonzero(np.isinf(values))
    if len(infinite):
        raise LogError(f"{file}: column {column} holds infinite values at {_listing(infinite, row)}")
    return values


def timestamps_to_seconds(series: pd.Series, column: str, file: str, row: RowName) -> tuple[np.ndarray, str]:
    """ISO-8601 timestamps (or datetimes) as seconds since the first; unreadable cells name their rows."""
    if pd.api.types.is_datetime64_any_dtype(series):
        stamps = pd.to_datetime(series, utc=True)
    else:
        stamps = pd.to_datetime(
            series.astype("string").str.strip(), format="ISO8601", utc=True, errors="coerce"
        )
        bad = np.flatnonzero(stamps.isna().to_numpy() & series.notna().to_numpy())
        if len(bad):
            raise LogError(
                f"{file}: column {column} holds cells that are not ISO-8601 timestamps: "
                f"{_listing(bad, row, [series.iloc[i] for i in bad[:_SHOWN]])}"
            )
    if stamps.isna().all():
        raise LogError(f"{file}: column {column} has no timestamps")
    start = stamps.dropna().iloc[0]
    seconds = ((stamps - start) / pd.Timedelta(seconds=1)).to_numpy(dtype=float, na_value=np.nan)
    return seconds, f"{file}: time from ISO-8601 timestamps in {column}, as seconds since {start.isoformat()}"


def check_time(t: np.ndarray, file: str, row: RowName) -> None:
    """Time present in every row and strictly increasing; duplicates and backward steps are errors."""
    if len(t) < 2:
        raise LogError(f"{file}: needs at least 2 samples, has {len(t)}")
    empty = np.flatnonzero(~np.isfinite(t))
    if len(empty):
        raise LogError(f"{file}: column {columns.TIME} is empty at {_listing(empty, row)}")
    dt = np.diff(t)
    same = np.flatnonzero(dt == 0) + 1
    if len(same):
        raise LogError(
            f"{file}: duplicated time in column {columns.TIME}: {_listing(same, row)} repeat the time of the "
            "row before (rows are never dropped silently; remove or fix them)"
        )
    back = np.flatnonzero(dt < 0) + 1
    if len(back):
        raise LogError(
            f"{file}: time goes backwards in column {columns.TIME} at {_listing(back, row)} "
            "(each earlier than the row before); sort the file or fix the clock"
        )


def check_sample_period(period: float, file: str) -> None:
    """A log sampled more slowly than MAX_SAMPLE_PERIOD_S cannot show the hydraulics (their time constants
    are seconds); the commonest cause is a time column in milliseconds read as seconds."""
    if period > MAX_SAMPLE_PERIOD_S:
        raise LogError(
            f"{file}: rows are {period:g} s apart; the hydraulics change within seconds and drilldiag "
            f"diagnoses logs sampled every {MAX_SAMPLE_PERIOD_S:g} s or faster. If column {columns.TIME} is "
            'in milliseconds, say so in a mapping file: time_s = { from = "...", unit = "ms" }'
        )


def check_physical(frame: pd.DataFrame, n_annulus: int, file: str, row: RowName) -> list[str]:
    """Values no sensor can read: pressure below full vacuum, choke outside 0-100 %, negative flow.

    Returns notices for negative Coriolis readings kept as meter noise (module docstring)."""
    rules = [
        (c, lambda v: v < MIN_PRESSURE_BAR, f"below {MIN_PRESSURE_BAR} bar gauge (full vacuum)")
        for c in columns.pressures(n_annulus)
    ]
    rules.append(
        (
            columns.CHOKE_OPENING,
            lambda v: (v < -CHOKE_TOLERANCE_PCT) | (v > 100 + CHOKE_TOLERANCE_PCT),
            "outside 0-100 %",
        )
    )
    notices = []
    for c in columns.flows():
        if c in frame:
            values = frame[c].to_numpy(dtype=float)
            span = float(np.nanmax(np.abs(values), initial=0.0))
            limit = max(FLOW_TOLERANCE_LPM, FLOW_TOLERANCE_FRACTION * span)
            if c == columns.CHOKE_FLOW:
                noisy = limit
                limit = max(limit, CORIOLIS_TOLERANCE_FRACTION * span)
                with np.errstate(invalid="ignore"):
                    kept = np.flatnonzero((values < -noisy) & (values >= -limit))
                if len(kept):
                    lowest = int(kept[np.argmin(values[kept])])
                    notices.append(
                        f"{file}: column {c} reads below -{noisy:.3g} L/min on {len(kept)} row(s), lowest "
                        f"{values[lowest]:.4g} at {row(lowest)}; kept as measured (Coriolis zero noise or "
                        "gas in the meter)"
                    )
            rules.append(
                (c, lambda v, limit=limit: v < -limit, f"a negative flow (below -{limit:.3g} L/min)")
            )
    for column, impossible, what in rules:
        if column not in frame:
            continue
        values = frame[column].to_numpy(dtype=float)
        with np.errstate(invalid="ignore"):
            bad = np.flatnonzero(impossible(values))
        if len(bad):
            raise LogError(
                f"{file}: column {column} is {what}, which is physically impossible, at "
                f"{_listing(bad, row, [float(values[i]) for i in bad[:_SHOWN]])}"
            )
    return notices


def check_units_plausible(frame: pd.DataFrame, n_annulus: int, declared: set[str], file: str) -> None:
    """For columns whose unit nobody stated: values that cannot be bar, L/min or % mean a wrong unit."""
    hint = "; if the file is in other units, state them in a mapping file (--mapping, docs/log_formats.md)"

    def peak(column: str) -> float:
        values = frame[column].to_numpy(dtype=float)
        return float(np.nanmax(np.abs(values))) if np.isfinite(values).any() else 0.0

    for column in columns.pressures(n_annulus):
        limit = (
            MAX_SURFACE_PRESSURE_BAR
            if column in (columns.PUMP_PRESSURE, columns.CHOKE_PRESSURE)
            else MAX_DOWNHOLE_PRESSURE_BAR
        )
        if column in frame and column not in declared and peak(column) > limit:
            raise LogError(
                f"{file}: column {column} reaches {peak(column):.6g}, above {limit:.0f} bar, which no well "
                f"sees: it looks like psi, kPa or Pa, not bar{hint}"
            )
    for column in columns.flows():
        if column in frame and column not in declared and peak(column) > MAX_FLOW_LPM:
            raise LogError(
                f"{file}: column {column} reaches {peak(column):.6g}, above {MAX_FLOW_LPM:.0f} L/min, beyond "
                f"any pump: the unit is not L/min{hint}"
            )
    pump = columns.PUMP_FLOW
    if pump not in declared and 0 < peak(pump) < MIN_PUMPING_FLOW_LPM:
        raise LogError(
            f"{file}: column {pump} never exceeds {peak(pump):.3g}; as L/min that is no pumping at all, "
            f"so the values look like m³/s or m³/min (unless the pumps never ran){hint}"
        )
    choke = columns.CHOKE_OPENING
    opening = frame[choke].to_numpy(dtype=float)
    if choke not in declared and 0 < peak(choke) <= 1.0 and np.nanmin(opening) >= 0:
        raise LogError(
            f"{file}: column {choke} stays within 0-1; choke opening is in % (0-100), so the values "
            f"look like a fraction (mapping unit 'fraction'){hint}"
        )


def regular_period(t: np.ndarray) -> tuple[float, bool]:
    """(sampling period, whether every step is within JITTER_FRACTION of it).

    The period is the median step, snapped to a round logger period (1, 2, 2.5 or 5 × 10^k s) when
    within ``SNAP_FRACTION`` of one: clock jitter must not leave a 0.1006 s grid for a 10 Hz logger.
    """
    dt = np.diff(t)
    median = float(np.median(dt))
    decade = 10.0 ** np.floor(np.log10(median))
    nearest = min((m * decade for m in (1.0, 2.0, 2.5, 5.0, 10.0)), key=lambda p: abs(p - median))
    period = float(nearest) if abs(nearest - median) <= SNAP_FRACTION * median else median
    return period, bool(np.all(np.abs(dt - period) <= JITTER_FRACTION * period))


def resample(
    frame: pd.DataFrame, measured: Sequence[str], period: float, file: str
) -> tuple[pd.DataFrame, str]:
    """Resample onto t0 + k·period: measured columns linearly, every other column nearest-sample.

    Grid points inside a step longer than 1.5 periods (missing rows) become NaN in the measured columns,
    so that the gap rules below bridge or split them like any other gap.
    """
    t = frame[columns.TIME].to_numpy(dtype=float)
    with np.errstate(over="ignore"):  # a float first: a wild last time stamp gives inf, not an int overflow
        grid_steps = (t[-1] - t[0]) / period
    if not grid_steps < max(20 * len(t), 1_000_000):
        widest = int(np.argmax(np.diff(t)))
        raise LogError(
            f"{file}: sampling is too irregular to put on one grid: median step {period:g} s over "
            f"{t[-1] - t[0]:g} s would give {grid_steps + 1:.3g} samples from {len(t)} rows (the widest step "
            f"is from t = {t[widest]:g} s to {t[widest + 1]:g} s)"
        )
    n_grid = int(np.floor(grid_steps + 1e-9)) + 1
    grid = t[0] + period * np.arange(n_grid)
    right = np.clip(np.searchsorted(t, grid, side="left"), 1, len(t) - 1)
    nearest = np.where(np.abs(t[right - 1] - grid) <= np.abs(t[right] - grid), right - 1, right)
    in_hole = (t[right] - t[right - 1] > 1.5 * period) & ~np.isclose(
        t[nearest], grid, rtol=0, atol=1e-9 * period
    )
    out = frame.iloc[nearest].reset_index(drop=True)
    out[columns.TIME] = grid
    for column in measured:
        if column == columns.TIME:
            continue
        values = np.interp(grid, t, frame[column].to_numpy(dtype=float))
        values[in_hole] = np.nan
        out[column] = values
    notice = (
        f"{file}: irregular sampling (steps {np.min(np.diff(t)):g}-{np.max(np.diff(t)):g} s) resampled to a "
        f"uniform {period:g} s grid, {len(t)} rows -> {n_grid}: measured channels linearly, ref_ and other "
        "columns from the nearest sample"
    )
    return out, notice


def bridge_limit_s(period: float) -> float:
    """Longest gap bridged: 2 s, or three sample periods for a log slower than one sample per 0.67 s."""
    return max(MAX_BRIDGE_S, MAX_BRIDGE_PERIODS * period)


def bridge_and_split(
    frame: pd.DataFrame, measured: Sequence[str], period: float, file: str
) -> tuple[pd.DataFrame, np.ndarray, tuple[tuple[int, int], ...], list[str]]:
    """Bridge NaN gaps up to :func:`bridge_limit_s` linearly; longer gaps (and gaps at either end) split.

    Returns (frame, bridged rows, segments as [start, stop) row ranges, notices). A row is missing when any
    measured column is NaN there; its length is the number of missing rows times the period.
    """
    limit_s = bridge_limit_s(period)
    values = frame[list(measured)].to_numpy(dtype=float)
    missing = ~np.isfinite(values).all(axis=1)
    n = len(frame)
    t = frame[columns.TIME].to_numpy(dtype=float)
    missing_runs = true_runs(missing)
    short = [
        (a, b) for a, b in missing_runs if a > 0 and b < n and (b - a) * period <= limit_s + 1e-9 * period
    ]
    long = [(a, b) for a, b in missing_runs if (a, b) not in set(short)]

    def describe(gaps: list[tuple[int, int]]) -> str:
        parts = []
        for a, b in gaps[:_SHOWN]:
            cols = [measured[j] for j in np.flatnonzero(~np.isfinite(values[a:b]).all(axis=0))]
            parts.append(f"rows {a + 1}-{b} (t = {t[a]:g}-{t[b - 1]:g} s; {', '.join(cols)})")
        return "; ".join(parts) + (f"; and {len(gaps) - _SHOWN} more" if len(gaps) > _SHOWN else "")

    notices = []
    bridged = np.zeros(n, dtype=bool)
    if short:
        for a, b in short:
            bridged[a:b] = True
        good = ~missing
        out = frame.copy()
        for j, column in enumerate(measured):
            fill = bridged & ~np.isfinite(values[:, j])
            if fill.any():
                column_values = values[:, j].copy()
                column_values[fill] = np.interp(t[fill], t[good], values[good, j])
                out[column] = column_values
        frame = out
        notices.append(
            f"{file}: {len(short)} short gap(s) of at most {limit_s:g} s bridged by linear "
            f"interpolation and flagged as bridged: {describe(short)}"
        )
    kept = ~missing | bridged
    segments = true_runs(kept)
    if not segments:
        raise LogError(f"{file}: no row has all of {', '.join(measured)}; nothing usable")
    if long:
        notices.append(
            f"{file}: {len(long)} gap(s) longer than {limit_s:g} s (or at the log's ends) left as NaN; "
            f"the log is used as {len(segments)} separate segment(s): {describe(long)}"
        )
    return frame, bridged, segments, notices
