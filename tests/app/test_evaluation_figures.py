"""The evaluation view's figure builders and its folder loader, on the tables `drilldiag evaluate` writes
(those of the evaluation's golden record, so the column names are the real ones) and a batch summary."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from drilldiag_app.figures import evaluation as figures
from drilldiag_app.views.evaluation.source import EVALUATE, FLEET, SourceError, load_source

from drilldiag.vocabulary import MAGNITUDE_UNITS, type_label, unit_label

GOLDEN = Path(__file__).parents[1] / "evaluation" / "golden" / "evaluation.json"


@pytest.fixture(scope="module")
def result_folder(tmp_path_factory) -> Path:
    """An evaluate result folder: tables/<name>.csv as aggregate.write_tables writes them."""
    folder = tmp_path_factory.mktemp("evaluation")
    (folder / "tables").mkdir()
    for name, records in json.loads(GOLDEN.read_text())["tables"].items():
        pd.DataFrame(records).to_csv(folder / "tables" / f"{name}.csv", index=False)
    return folder


@pytest.fixture(scope="module")
def source(result_folder):
    return load_source(result_folder)


def test_an_evaluate_folder_loads_its_tables_and_names_its_variants(source):
    assert source.kind == EVALUATE
    assert set(source.tables) == {"detection", "delays", "false_alarms", "roc"}
    assert source.variants == list(dict.fromkeys(source.tables["detection"]["variant"]))
    assert source.detectors[0] == "t"


def test_p_d_against_magnitude_has_a_panel_per_type_and_the_table_values(source):
    detection = source.tables["detection"]
    variant = source.variants[0]
    fig = figures.detection_figure(detection, MAGNITUDE_UNITS, [variant])
    types = sorted(detection["type"].unique())
    assert [a.text for a in fig.layout.annotations] == [type_label(t) for t in types]
    for trace, kind in zip(fig.data, types, strict=True):
        expected = detection[(detection["variant"] == variant) & (detection["type"] == kind)]
        expected = expected.sort_values("magnitude")
        np.testing.assert_array_equal(trace.x, expected["magnitude"])
        np.testing.assert_array_equal(trace.y, expected["p_d"])
    assert [fig.layout.xaxis.title.text, fig.layout.xaxis2.title.text] == [
        f"size ({unit_label(MAGNITUDE_UNITS[t])})" for t in types
    ]


def test_delays_are_the_median_with_the_90th_percentile_above_it(source):
    delays = source.tables["delays"]
    variant = delays["variant"].iloc[0]
    (bar,) = figures.delay_figure(delays, [variant]).data
    sub = delays[delays["variant"] == variant]
    np.testing.assert_array_equal(bar.y, sub["median_delay_s"])
    np.testing.assert_allclose(np.asarray(bar.y) + np.asarray(bar.error_y.array), sub["p90_delay_s"])


def test_the_false_alarm_map_is_n_d_by_p_fa_with_the_measured_rates(source):
    fa = source.tables["false_alarms"]
    (heat,) = figures.false_alarm_map(fa, "t").data
    rows = fa[(fa["source"] == "statistic") & (fa["detector"] == "t") & (fa["method"] == "weibull")]
    assert len(heat.x) == rows["window"].nunique() and len(heat.y) == rows["p_fa"].nunique()
    cells = [cell for line in heat.text for cell in line]
    for rate in rows["measured_per_hour"]:
        assert any(cell.startswith(f"{rate:.3g}/h") for cell in cells)
    assert figures.false_alarm_map(fa, "no such detector").data == ()


def test_the_roc_follows_the_threshold_factor_with_rates_and_p_d_of_all_incidents(source):
    roc = source.tables["roc"]
    variant = roc["variant"].iloc[0]
    (curve,) = figures.roc_figure(roc, [variant]).data
    expected = roc[roc["variant"] == variant].sort_values("factor")  # the curve follows the threshold
    np.testing.assert_array_equal(curve.x, expected["false_alarms_per_hour"])
    np.testing.assert_array_equal(curve.y, expected["p_d_all"])
    np.testing.assert_array_equal(curve.customdata, expected["factor"])


def test_a_batch_folder_loads_its_summary_and_the_fleet_figure_marks_failures(tmp_path):
    summary = pd.DataFrame(
        {
            "log": ["/d/a.csv", "/d/b.csv", "/d/c.csv"],
            "status": ["ok", "ok", "failed"],
            "events": [2, 0, None],
            "incidents": [1, None, None],
            "detected": [1, None, None],
            "false_alarms": [1, None, None],
            "error": [None, None, "c.csv: column q_p_lpm missing"],
        }
    )
    summary.to_csv(tmp_path / "summary.csv", index=False)
    source = load_source(tmp_path)
    assert source.kind == FLEET and source.variants == []
    fig = figures.fleet_figure(source.tables["summary"])
    by_name = {t.name: t for t in fig.data}
    assert list(by_name["events"].x) == ["a.csv", "b.csv"] and list(by_name["events"].y) == [2, 0]
    assert list(by_name["failed"].x) == ["c.csv"] and "q_p_lpm" in by_name["failed"].text[0]


def test_a_folder_that_is_neither_is_named_with_what_is_missing(tmp_path):
    with pytest.raises(SourceError, match=r"tables/detection\.csv"):
        load_source(tmp_path)
    with pytest.raises(SourceError, match="no such folder"):
        load_source(tmp_path / "missing")
