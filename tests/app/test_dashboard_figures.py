"""Figure builders and the pure helpers behind them: traces, thresholds and shapes present and correct."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from app_fakes import INCIDENT, FakeCore, synthetic_frame
from drilldiag_app import style
from drilldiag_app.downsample import downsample, minmax_indices
from drilldiag_app.figures import review, schematic, tuning
from drilldiag_app.figures.common import CURSOR_SHAPE

from drilldiag.masks import true_runs
from drilldiag.pipeline.settings import DiagnoserSettings
from drilldiag.vocabulary import INCIDENT_TYPES, format_clock, format_magnitude
from drilldiag.well import load_well


@pytest.fixture(scope="module")
def case():
    core = FakeCore()
    frame = synthetic_frame(2400.0)
    log = core.read_log(frame.to_csv(index=False).encode(), "demo.csv")
    diagnosis, _ = core.diagnose(log, (0.0, 600.0), DiagnoserSettings())
    return log, diagnosis


@pytest.fixture(scope="module")
def h0_band(case):
    """The stand-in calibration's h0_band record {column: (mean, σ)} over 0-600 s, as the core gives it."""
    log, _ = case
    return FakeCore().diagnose(log, (0.0, 600.0), DiagnoserSettings())[1].h0_band


def test_minmax_downsampling_keeps_every_bucket_extreme():
    rng = np.random.default_rng(0)
    y = rng.normal(size=100_000)
    y[31_337] = 50.0  # a spike an operator must not lose
    keep = minmax_indices(y, 2000)
    assert len(keep) <= 2000 and np.all(np.diff(keep) > 0)
    assert 31_337 in keep
    buckets = np.array_split(np.arange(y.size), 1000)  # same bucket edges as the builder (size 100)
    for rows in buckets[:50]:
        assert rows[np.argmax(y[rows])] in keep and rows[np.argmin(y[rows])] in keep


def test_downsampling_respects_the_visible_range_and_keeps_gaps():
    x = np.arange(10_000, dtype=float)
    y = np.sin(x / 100)
    y[5000:5100] = np.nan
    xs, ys = downsample(x, y, (4000.0, 6000.0), 400)
    assert xs[0] <= 4000 <= xs[1] and xs[-2] <= 6000 <= xs[-1]
    assert np.isnan(ys).any(), "a data gap must stay a gap"
    _short_x, short_y = downsample(x[:100], y[:100], None, 400)
    np.testing.assert_array_equal(short_y, y[:100])


def test_event_colours_cover_every_incident_type_and_differ():
    assert set(style.EVENT_COLOURS) == set(INCIDENT_TYPES)
    assert [style.event_name(k) for k in INCIDENT_TYPES] == [
        "Lost circulation",
        "Drillstring washout",
        "Gas influx",
        "Bit plugging",
        "Pack-off",
    ]
    assert len(set(style.EVENT_COLOURS.values())) == len(INCIDENT_TYPES)
    assert format_clock(3725.4) == "1:02:05"
    assert format_magnitude(0.399, "fraction") == "40 % of nozzle area"
    assert format_magnitude(120.0, "lpm") == "120 L/min" and format_magnitude(1000.0, "lpm") == "1000 L/min"
    assert format_magnitude(None, "lpm") == "-" and format_magnitude(3.0, "bar") == "3 bar"


def test_measured_figure_pairs_each_channel_with_its_estimate(case):
    log, diagnosis = case
    fig = review.measured_figure(log, diagnosis)
    lines = [t for t in fig.data if t.x is not None and len(t.x) > 1]
    assert len(lines) == 2 * len(review.MEASURED_ROWS)
    assert {t.name for t in lines} == {"Measured", "Estimated (observer)"}
    assert all(len(t.x) <= 2000 for t in lines)
    titles = [a.text for a in fig.layout.annotations]
    assert "Pump pressure p_p [bar]" in titles and "Choke flow q_c [L/min]" in titles
    assert fig.layout.xaxis4.title.text == "Time since log start [min]"


def test_events_are_shaded_in_their_type_colour_and_the_cursor_is_shape_zero(case):
    _log, diagnosis = case
    fig = review.statistics_figure(diagnosis, cursor_s=1300.0)
    cursor = fig.layout.shapes[CURSOR_SHAPE]
    assert cursor.name == "cursor" and cursor.visible and cursor.x0 == pytest.approx(1300.0 / 60)
    events = [s for s in fig.layout.shapes if (s.name or "").startswith("event:")]
    assert len(events) == len(diagnosis.events) >= 1
    assert events[0].fillcolor == style.EVENT_COLOURS["lost_circulation"]
    assert events[0].x0 == pytest.approx(diagnosis.events[0].start_s / 60)
    assert review.statistics_figure(diagnosis).layout.shapes[CURSOR_SHAPE].visible is False


@pytest.mark.parametrize("builder", ["measured", "parameters", "statistics"])
def test_truth_incidents_are_outlined_as_reference_in_every_review_plot(case, h0_band, builder):
    log, diagnosis = case
    build = {
        "measured": lambda **kw: review.measured_figure(log, diagnosis, **kw),
        "parameters": lambda **kw: review.parameters_figure(log, diagnosis, h0_band, **kw),
        "statistics": lambda **kw: review.statistics_figure(diagnosis, **kw),
    }[builder]
    fig = build(incidents=[INCIDENT])
    truth = [s for s in fig.layout.shapes if (s.name or "").startswith("truth:")]
    assert len(truth) == 1 and truth[0].name == "truth:lost_circulation"
    assert (truth[0].x0, truth[0].x1) == pytest.approx((1200.0 / 60, 1500.0 / 60))
    assert truth[0].line.dash == "dash" and truth[0].line.color == style.EVENT_COLOURS["lost_circulation"]
    assert [t.name for t in fig.data if t.name.startswith("Truth")] == ["Truth: Lost circulation"]
    assert fig.layout.shapes[CURSOR_SHAPE].name == "cursor", "the cursor stays shape 0"
    assert not [s for s in build().layout.shapes if (s.name or "").startswith("truth:")]


def test_statistics_figure_draws_each_threshold_at_its_value(case):
    _, diagnosis = case
    fig = review.statistics_figure(diagnosis)
    thresholds = {t.name: t for t in fig.data if (t.name or "").startswith("Threshold")}
    assert {"Threshold h (t-GLRT)", "Threshold h (Gaussian GLRT)"} <= set(thresholds)
    det_t = next(t for t in fig.data if t.name == "Threshold h (t-GLRT)" and t.yaxis == "y")
    assert det_t.y == (diagnosis.thresholds["det_t"],) * 2
    loc_t = next(t for t in fig.data if t.name == "Threshold h (t-GLRT)" and t.yaxis == "y2")
    assert loc_t.y[0] == diagnosis.thresholds["loc_t"]
    assert fig.layout.yaxis.type == "log"


def test_threshold_lookup_takes_the_core_keys_without_g_prefix():
    assert review.threshold_for({"det_t": 3.0}, "g_det_t") == 3.0
    assert review.threshold_for({"loc_gauss": 4.0}, "g_loc_gauss") == 4.0
    assert review.threshold_for({"g_det_t": 3.0}, "g_det_t") is None, "only the core's keys"
    assert review.threshold_for({}, "g_det_t") is None


def test_parameters_figure_has_h0_bands_and_the_actual_incident(case, h0_band):
    log, diagnosis = case
    fig = review.parameters_figure(log, diagnosis, h0_band)
    names = {t.name for t in fig.data}
    assert {"θ̂_a,1", "θ̂_a,4", "Actual q loss"} <= names
    titles = [a.text for a in fig.layout.annotations]
    assert titles[-1] == "Actual incident (reference, not used by the diagnosis) [L/min]"
    bands = [s for s in fig.layout.shapes if s.yref not in (None, "paper")]
    theta_d = next(s for s in bands if s.yref == "y")
    mean, sd = h0_band["theta_d"]
    lo, hi = mean - 3 * sd, mean + 3 * sd
    assert (theta_d.y0, theta_d.y1) == pytest.approx((lo, hi))


@pytest.mark.parametrize(
    ("group", "members", "segments"),
    [("theta_db", ("theta_d", "theta_b"), True), ("theta_dba", ("theta_d", "theta_b", "theta_a"), False)],
)
def test_a_reduced_layout_draws_its_friction_group_in_place_of_its_members(
    case, h0_band, group, members, segments
):
    """Without p_d (θ_db) or without downhole pressures (θ_dba) the observer identifies the group only:
    the figure draws the group's estimate and H0 band under its own label, not the members' rows."""
    log, diagnosis = case
    estimates = diagnosis.estimates.assign(**{group: diagnosis.estimates[list(members)].sum(axis=1)})
    if not segments:
        estimates = estimates.drop(columns=[c for c in estimates if c[7:].isdigit()])
    band = {**h0_band, group: (float(estimates[group].iloc[:6000].mean()), 0.01)}
    fig = review.parameters_figure(log, dataclasses.replace(diagnosis, estimates=estimates), band)
    titles = [a.text for a in fig.layout.annotations]
    expected = dict(review.GROUP_ROWS)[group]
    assert titles[0] == expected
    assert not [t for t in titles if t.startswith(("Drillstring friction", "Bit friction"))]
    assert ("Annulus friction θ_a [bar @ 1000 L/min]" in titles) is (group == "theta_db")
    assert ("Annulus segment friction θ_a,i [bar @ 1000 L/min]" in titles) is segments
    if segments:  # the segments follow the annulus friction, as with the full layout
        assert titles.index("Annulus segment friction θ_a,i [bar @ 1000 L/min]") == 2
    trace = next(t for t in fig.data if t.yaxis == "y" and t.name == "Estimate")
    assert np.nanmax(trace.y) == pytest.approx(estimates[group].max())
    shape = next(s for s in fig.layout.shapes if s.yref == "y")
    assert (shape.y0 + shape.y1) / 2 == pytest.approx(band[group][0])


def test_only_varying_incident_references_are_drawn(case):
    log, _ = case
    frame = log.frame.assign(
        ref_temperature_c=20.0 + log.frame["time_s"] / 1e4,
        ref_q_gas_in_lpm=0.0,
        ref_packoff_dp_bar=(log.frame["time_s"] > 1000) * 3.0,
        ref_incident="washout",
    )
    refs = review.incident_references(dataclasses.replace(log, frame=frame))
    assert refs == {"L/min": ("ref_q_loss_lpm",), "bar": ("ref_packoff_dp_bar",)}


def test_runs_of_finds_true_stretches():
    assert list(true_runs(np.array([0, 1, 1, 0, 1], bool))) == [(1, 3), (4, 5)]
    assert list(true_runs(np.zeros(3, bool))) == []


def test_schematic_highlights_the_located_segment_in_the_type_colour():
    well = load_well()
    state = schematic.SchematicState(1300.0, "lost_circulation", 2, 120.0, "lpm")
    fig = schematic.schematic_figure(well, state)
    segments = {s.name: s for s in fig.layout.shapes if (s.name or "").startswith("segment")}
    assert len(segments) == well.n_annulus
    assert segments["segment 2"].fillcolor == style.EVENT_COLOURS["lost_circulation"]
    assert segments["segment 1"].fillcolor == schematic.PIPE_FILL
    a, b = well.segment_bounds_m[1]
    assert {segments["segment 2"].x0, segments["segment 2"].x1} == {
        well.annulus.length_m - b,
        well.annulus.length_m - a,
    }
    texts = " ".join(a.text for a in fig.layout.annotations)
    assert "Lost circulation at position 2, magnitude 120 L/min" in texts
    assert all(f"p_a{i}" in texts for i in range(1, well.n_annulus + 1))


def test_schematic_shows_normal_state_and_bit_plugging_on_the_bit():
    well = load_well()
    normal = schematic.schematic_figure(well, schematic.SchematicState(10.0))
    assert all(s.fillcolor != style.EVENT_COLOURS["lost_circulation"] for s in normal.layout.shapes)
    assert "Normal operation" in " ".join(a.text for a in normal.layout.annotations)
    plugged = schematic.schematic_figure(well, schematic.SchematicState(10.0, "bit_plugging"))
    bit = next(s for s in plugged.layout.shapes if s.name == "bit")
    assert bit.fillcolor == style.EVENT_COLOURS["bit_plugging"]


def test_weibull_plot_puts_a_weibull_sample_on_its_fitted_line():
    rng = np.random.default_rng(3)
    alpha, beta = 2.0, 1.5
    g = np.sort(alpha * rng.weibull(beta, 5000))
    F = (np.arange(1, g.size + 1) - 0.5) / g.size
    points = tuning.ProbabilityPoints(g, tuning.weibull_y(F), "H0")
    fig = tuning.weibull_figure([(points, tuning.FittedLine(alpha, beta))], h=5.0, statistic_label="g")
    markers, _line = fig.data
    assert len(markers.x) <= tuning.MAX_MARKERS and markers.x[-1] == g[-1], "the upper tail is kept"
    # On Weibull data the points follow y = β(ln g − ln α); check the median point against the line.
    mid = len(markers.x) // 2
    assert markers.y[mid] == pytest.approx(beta * (np.log(markers.x[mid]) - np.log(alpha)), abs=0.05)
    assert fig.layout.shapes[0].x0 == 5.0 and fig.layout.xaxis.type == "log"


def test_statistic_time_figure_has_threshold_first_and_both_intervals(case):
    _, diagnosis = case
    g = diagnosis.statistics["g_det_t"].to_numpy()
    fig = tuning.statistic_time_figure(diagnosis.time_s, g, 42.0, "g", (0.0, 600.0), (1200.0, 1500.0))
    assert fig.layout.shapes[0].name == "threshold" and fig.layout.shapes[0].y0 == 42.0
    assert [s.name for s in fig.layout.shapes[1:]] == ["H0 (calibration)", "H1 (selected)"]
    assert fig.layout.shapes[2].x0 == pytest.approx(INCIDENT["start_s"] / 60)


def test_figures_built_without_plotly_checks_are_the_checked_ones(case, h0_band, monkeypatch):
    """The builders skip plotly's property checks (common.VALIDATE, for a day's log): with the checks on,
    every figure is the same JSON object, so nothing they set is one the checks would change or refuse."""
    from drilldiag_app.figures import common

    log, diagnosis = case
    well = load_well()

    def built() -> list[dict]:
        figures = [
            review.measured_figure(log, diagnosis, cursor_s=1300.0, incidents=[INCIDENT]),
            review.parameters_figure(log, diagnosis, h0_band, (600.0, 1800.0), incidents=[INCIDENT]),
            review.statistics_figure(diagnosis, incidents=[INCIDENT]),
            review.review_figure_empty("Diagnosis failed: nothing to show"),
            schematic.schematic_figure(
                well, schematic.SchematicState(1300.0, "lost_circulation", 2, 120.0, "lpm")
            ),
            tuning.statistic_time_figure(
                diagnosis.time_s, diagnosis.statistics["g_det_t"].to_numpy(), 42.0, "g", (0.0, 600.0), None
            ),
        ]
        return [json.loads(f.to_json()) for f in figures]  # the browser's view: key order aside

    unchecked = built()
    monkeypatch.setattr(common, "VALIDATE", True)
    assert built() == unchecked
