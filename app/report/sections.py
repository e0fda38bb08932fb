"""The report's sections as HTML text: the log, the well and settings, the calibration, the events with
their reviews, one page per event, and the method. Every value is escaped; event texts are the CLI's."""

from __future__ import annotations

import html
from collections.abc import Callable, Iterable, Sequence

import numpy as np
import plotly.graph_objects as go

from drilldiag.detection.thresholds import empirical_exceedance
from drilldiag.pipeline.report import EVENT_COLUMNS, event_cells
from drilldiag.vocabulary import DETECTOR_LABELS, format_clock

from .. import style
from ..views.review.layout import position_text
from ..views.tuning.readouts import samples_in
from .figures import EventFigures
from .inputs import ReportInput, Review

#: Adds a figure to the page and returns the HTML that holds it (document.FigureSheet.embed).
Embed = Callable[[go.Figure, str], str]

NOT_REVIEWED = "not reviewed"
STATISTICS_CAPTION = (
    "Detection and localization statistics g(k) against their thresholds h (dashed), around the event; "
    "the dotted line marks its start."
)
SCHEMATIC_CAPTION = "The well at the middle of the event: the isolated incident and its position."
ESTIMATES_CAPTION = "Parameter estimates θ̂ and Δq̂ around the event, with their H0 bands (mean ± 3σ)."
#: What each calibration key measures: stage, then detector (det_uni_<channel>: per channel).
STAGES = {"det": "detection", "loc": "localization"}
STATISTIC_NAMES = {"t": "t-GLRT", "gauss": "Gaussian GLRT", "uni": "univariate Gaussian"}

METHOD = (
    "drilldiag implements Willersrud, Blanke, Imsland and Pavlov, “Fault diagnosis of downhole drilling "
    "incidents using adaptive observers and statistical change detection” (equation numbers are theirs). "
    "An adaptive observer (eq. 5-7) estimates, sample by sample, the friction parameters of the drillstring "
    "θ_d, the bit θ_b and the annulus θ_a and its segments θ_a,i, the choke coefficient θ_c and the flow "
    "imbalance Δq̂ from the pump and choke flows and the pressures along the well (the model of eq. 2-3). "
    "On the incident-free calibration interval (H0) it fits the friction model, the reference of each "
    "estimate, an AR(3) whitening filter per channel and a multivariate t law of the whitened estimates. "
    "The detection statistic g_D(k) is the generalised likelihood ratio of a change in their mean over "
    "the last N_D samples (the t-GLRT, eq. 14-15). Its threshold h comes from a Weibull law "
    "F(g) = 1 − exp(−(g/α)^β) fitted to g under H0 (eq. 23): h = α(−ln P_FA)^(1/β) at the per-sample "
    "false-alarm probability P_FA (eq. 24, with the scale and shape in the corrected order), or from a "
    "peaks-over-threshold fit for a target number of false alarms per hour. While g_D exceeds h the "
    "incident type is isolated from the direction of the change against the incident signatures "
    "(eq. 17-19), and a GLRT over N_I samples of the annulus estimates localizes it to a segment "
    "(eq. 20-22). An event is a maximal stretch of alarm; its magnitude is read off the estimates. Where "
    "and why drilldiag departs from the paper is listed in its docs/method.md."
)


def esc(value: object) -> str:
    return html.escape(str(value), quote=True)


def table(header: Sequence[str], rows: Iterable[Sequence[str]], css: str = "") -> str:
    """A table of already-escaped cells (a cell may carry markup, such as a colour swatch)."""
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f'<table class="{css}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def facts(pairs: Iterable[tuple[str, str]]) -> str:
    """A two-column table of facts; the values are escaped here."""
    rows = "".join(f"<tr><th>{esc(k)}</th><td>{esc(v)}</td></tr>" for k, v in pairs)
    return f'<table class="facts"><tbody>{rows}</tbody></table>'


def review_text(review: Review | None) -> str:
    if review is None:
        return NOT_REVIEWED
    words = [review.label.replace("_", " ")]
    if review.inherited:
        words.append("(inherited)")
    if review.by:
        words.append(f"by {review.by}")
    if review.at:
        words.append(f"at {review.at}")
    text = " ".join(words)
    return f"{text}: {review.note}" if review.note else text


def swatch(kind: str) -> str:
    return f'<span class="swatch" style="background:{style.event_colour(kind)}"></span>'


def header_section(inp: ReportInput, version: str) -> str:
    d = inp.diagnosis
    n = len(d.events)
    verdict = f"{n} event{'s' if n != 1 else ''}" if n else "no incident detected"
    return (
        f"<header><h1>drilldiag report: {esc(inp.log_name)}</h1>"
        f'<p class="lead">{esc(verdict)}; well {esc(inp.well.name)}; calibration interval '
        f"{inp.calibration.interval[0]:g}-{inp.calibration.interval[1]:g} s.</p>"
        f'<p class="meta">Made {esc(inp.generated_at)} by drilldiag {esc(version)}. '
        "This file holds everything it shows and opens without a network.</p></header>"
    )


def contents_section(drawn: int) -> str:
    items = [
        ("events", "Events and reviews"),
        ("log", "The log"),
        ("well", "The well and the settings"),
        ("calibration", "The calibration"),
        *((f"event-{i + 1}", f"Event {i + 1}") for i in range(drawn)),
        ("method", "The method"),
    ]
    links = "".join(f'<li><a href="#{a}">{esc(t)}</a></li>' for a, t in items)
    return f'<nav class="contents"><h2>Contents</h2><ol>{links}</ol></nav>'


def events_section(inp: ReportInput, drawn: int, overview: str) -> str:
    d = inp.diagnosis
    if not d.events:
        return (
            '<section id="events"><h2>Events and reviews</h2>'
            "<p>No incident detected: the detection statistic stayed below its threshold.</p>"
            f"{overview}</section>"
        )
    header = ["#", *(esc(c) for c in EVENT_COLUMNS), "segment", "review"]
    rows = [
        [
            f'<a href="#event-{i + 1}">{i + 1}</a>' if i < drawn else str(i + 1),
            swatch(e.type) + esc(cells[0]),
            *(esc(c) for c in cells[1:]),
            esc(position_text(e, inp.well.segment_bounds_m)),
            esc(review_text(inp.review_of(i))),
        ]
        for i, e in enumerate(d.events)
        for cells in [event_cells(e)]
    ]
    note = (
        f"<p>Figures are drawn for the first {drawn} of {len(d.events)} events.</p>"
        if drawn < len(d.events)
        else ""
    )
    return (
        '<section id="events"><h2>Events and reviews</h2>'
        "<p>Type, position, start (h:mm:ss since the log's start), duration and magnitude as "
        "<code>drilldiag diagnose</code> prints them; the segment is counted from the bit.</p>"
        f"{table(header, rows, 'events')}{note}{overview}</section>"
    )


def log_section(inp: ReportInput) -> str:
    log = inp.log
    t = log.time_s
    duration = float(t[-1] - t[0]) + log.sample_period_s if len(t) else 0.0
    notices = (
        "<ul>" + "".join(f"<li>{esc(n)}</li>" for n in log.notices) + "</ul>"
        if log.notices
        else "<p>The reader changed nothing: no notices.</p>"
    )
    return (
        '<section id="log"><h2>The log</h2>'
        + facts(
            [
                ("Name", inp.log_name),
                ("Content (SHA-256)", inp.log_sha256),
                ("Rows", f"{len(log):,}"),
                ("Duration", f"{format_clock(duration)} (h:mm:ss), {duration:g} s"),
                ("Sample rate", f"{1.0 / log.sample_period_s:g} Hz"),
                ("Annulus pressure sensors", str(log.n_annulus)),
                ("Segments of usable data", str(len(log.segments))),
                ("Monitored", f"{100 * float(np.mean(inp.diagnosis.monitoring)):.1f} % of the rows"),
            ]
        )
        + f"<h3>Reader notices</h3>{notices}</section>"
    )


def well_section(inp: ReportInput) -> str:
    well = inp.well
    segments = "; ".join(f"{j}: {a:g}-{b:g} m" for j, (a, b) in enumerate(well.segment_bounds_m, start=1))
    settings = inp.diagnosis.settings
    rows = [(k, str(v)) for k, v in settings.items()]
    detector = settings.get("detector")
    if detector in DETECTOR_LABELS:
        rows.append(("detector, in words", DETECTOR_LABELS[detector]))
    return (
        '<section id="well"><h2>The well and the settings</h2>'
        + facts(
            [
                ("Well", well.name),
                ("Well file", well.source),
                ("Annulus length", f"{well.annulus.length_m:g} m"),
                (
                    "Annulus sensors (distance from the bit)",
                    ", ".join(f"{p:g} m" for p in well.annulus_sensor_positions_m),
                ),
                ("Segments (distance from the bit)", segments),
            ]
        )
        + "<h3>Diagnosis settings</h3>"
        + facts(rows)
        + "</section>"
    )


def statistic_name(key: str) -> str:
    """A calibration key (det_t, loc_gauss, det_uni_p_p) as words."""
    stage, _, rest = key.partition("_")
    kind, _, channel = rest.partition("_")
    name = f"{STAGES.get(stage, stage)}, {STATISTIC_NAMES.get(kind, kind)}"
    return f"{name} ({channel})" if channel else name


def calibration_section(inp: ReportInput, weibull_plot: str) -> str:
    cal, d = inp.calibration, inp.diagnosis
    s = cal.settings
    start, end = cal.interval
    rows = []
    for key, h in cal.thresholds.items():
        fit = cal.weibull.get(key)
        p_fa = s.p_fa_localization if key.startswith("loc") else s.p_fa_detection
        method = "rate (POT)" if s.threshold_method == "rate" and key.startswith("det") else "Weibull, eq. 24"
        column = f"g_{key}"
        exceedance = "-"
        if column in d.statistics:
            g = samples_in(d.time_s, d.statistics[column].to_numpy(float), cal.interval)
            if g.size:
                exceedance = f"{empirical_exceedance(g, h):.2g}"
        rows.append(
            [
                esc(statistic_name(key)),
                "-" if fit is None else f"{fit.scale:.4g}",
                "-" if fit is None else f"{fit.shape:.4g}",
                "-" if fit is None else f"{getattr(fit, 'n_used', '-')}",
                f"{p_fa:g}",
                esc(method),
                f"{h:.4g}",
                exceedance,
            ]
        )
    thresholds = table(
        [
            "statistic",
            "Weibull α",
            "Weibull β",
            "H0 samples fitted",
            "P_FA",
            "threshold from",
            "h",
            "H0 share above h",
        ],
        rows,
        "numbers",
    )
    bands = table(
        ["estimate", "H0 mean", "H0 σ", "band, mean ± 3σ"],
        [
            [esc(col), f"{m:.5g}", f"{sd:.3g}", f"{m - 3 * sd:.5g} to {m + 3 * sd:.5g}"]
            for col, (m, sd) in cal.h0_band.items()
        ],
        "numbers",
    )
    notices = "".join(f"<li>{esc(n)}</li>" for n in getattr(cal, "notices", ()))
    return (
        '<section id="calibration"><h2>The calibration</h2>'
        + facts(
            [
                ("H0 interval", f"{start:g}-{end:g} s ({format_clock(start)} to {format_clock(end)})"),
                ("Samples of steady circulation in it", f"{cal.n_h0_samples:,}"),
                ("Threshold method", s.threshold_method),
            ]
        )
        + (f"<ul>{notices}</ul>" if notices else "")
        + "<h3>Thresholds and their Weibull fits</h3>"
        "<p>F(g) = 1 − exp(−(g/α)^β) fitted to g under H0 (eq. 23); h = α(−ln P_FA)^(1/β) (eq. 24, "
        "corrected). The last column is the share of H0 samples of g above h: close to P_FA when the "
        "Weibull law holds in the tail, larger when the extrapolation underestimates it.</p>"
        + thresholds
        + weibull_plot
        + "<h3>H0 bands of the estimates</h3>"
        "<p>Mean and standard deviation of each estimate over the steady-circulation samples of the H0 "
        "interval; the figures shade mean ± 3σ.</p>" + bands + "</section>"
    )


def event_section(inp: ReportInput, index: int, figures: EventFigures, embed: Embed) -> str:
    e = inp.diagnosis.events[index]
    cells = event_cells(e)
    segment = position_text(e, inp.well.segment_bounds_m)
    row = [*(esc(c) for c in cells), esc(format_clock(e.end_s)), esc(segment)]
    return (
        f'<section class="event" id="event-{index + 1}">'
        f"<h2>{swatch(e.type)}Event {index + 1}: {esc(cells[0])}</h2>"
        + table([*(esc(c) for c in EVENT_COLUMNS), "end", "segment"], [row], "events")
        + f'<p class="review"><b>Review:</b> {esc(review_text(inp.review_of(index)))}</p>'
        + embed(figures.schematic, SCHEMATIC_CAPTION)
        + embed(figures.statistics, STATISTICS_CAPTION)
        + embed(figures.estimates, ESTIMATES_CAPTION)
        + "</section>"
    )


def method_section() -> str:
    return f'<section id="method"><h2>The method</h2><p>{esc(METHOD)}</p></section>'
