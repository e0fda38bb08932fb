"""Dashboard read-outs against values derived by hand, on the real core's numerics (no fakes).

The parameters are chosen so that every read-out has a closed form worked out below, not the code's own
expression: a Weibull H0 law of scale α = 5 and shape β = 3 and P_FA = e⁻⁸ put the threshold at
h = α·(−ln P_FA)^(1/β) = 5·8^(1/3) = 10 exactly (eq. 24, corrected); an H1 law of scale 20 and shape 2
gives P_D = exp(−(10/20)²) = e^(−1/4) (eq. 25). An H0 statistic built of 20 clusters of 4 samples above
h has extremal index 20/80 = 1/4.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from drilldiag_app.engine import DrilldiagCore
from drilldiag_app.figures import tuning as tuning_figures
from drilldiag_app.views.tuning.layout import readout_table
from drilldiag_app.views.tuning.readouts import readouts

from drilldiag.detection.thresholds import WeibullFit
from drilldiag.pipeline.calibration import h0_band

P_FA = math.exp(-8.0)  # 3.3546e-4
H = 10.0
P_D = math.exp(-0.25)  # 0.77880
RATE_HZ, WINDOW = 10.0, 150
N_CLUSTERS, CLUSTER_SIZE, SPACING = 20, 4, 500  # clusters far more than N samples apart


def _g_h0() -> np.ndarray:
    """10 000 samples at 1.0 with 20 clusters of 4 samples at 12.0 (above h = 10)."""
    g = np.ones(N_CLUSTERS * SPACING)
    for c in range(N_CLUSTERS):
        g[c * SPACING + 100 : c * SPACING + 100 + CLUSTER_SIZE] = 12.0
    return g


@pytest.fixture(scope="module")
def core():
    return DrilldiagCore()


@pytest.fixture(scope="module")
def fits():
    return WeibullFit(5.0, 3.0, 10_000, 0, 10_000), WeibullFit(20.0, 2.0, 3000, 0, 3000)


@pytest.fixture(scope="module")
def by_pfa(core, fits):
    return readouts(core, *fits, _g_h0(), 3000, RATE_HZ, WINDOW, p_fa=P_FA)


def test_threshold_and_detection_probability_from_eq_24_and_25(by_pfa):
    assert by_pfa.h == pytest.approx(10.0, rel=1e-12)
    assert by_pfa.p_d == pytest.approx(0.7788007830714049, rel=1e-12)
    assert by_pfa.p_m == pytest.approx(0.2211992169285951, rel=1e-12)


def test_false_alarms_per_hour_the_papers_way(by_pfa):
    """P_FA · 10 Hz · 3600 s / 150 = 240 e⁻⁸ = 0.080511 per hour; × 8766 h = 705.76 per year."""
    assert by_pfa.false_alarms_per_hour == pytest.approx(0.0805110307, rel=1e-8)
    assert by_pfa.false_alarms_per_year == pytest.approx(705.7597, rel=1e-6)


def test_clustered_false_alarm_rate_uses_the_extremal_index_of_h0(by_pfa):
    """θ = 20 clusters / 80 exceedances = 1/4; θ · P_FA · 36 000 samples per hour = 9000 e⁻⁸ = 3.01916
    per hour; × 8766 h = 26 466 per year."""
    assert by_pfa.false_alarms_per_hour_clustered == pytest.approx(3.0191636511, rel=1e-8)
    assert by_pfa.false_alarms_per_year_clustered == pytest.approx(26465.99, rel=1e-6)


def test_empirical_exceedance_counts_the_h0_samples_above_h(by_pfa):
    assert by_pfa.empirical_exceedance == 80 / 10_000
    assert (by_pfa.n_h0, by_pfa.n_h1) == (10_000, 3000)


def test_choosing_p_d_reads_p_fa_off_the_h0_law(core, fits):
    r = readouts(core, *fits, _g_h0(), 3000, RATE_HZ, WINDOW, p_d=P_D)
    assert r.h == pytest.approx(10.0, rel=1e-10)
    assert r.p_fa == pytest.approx(P_FA, rel=1e-9)
    assert r.false_alarms_per_hour_clustered == pytest.approx(3.0191636511, rel=1e-8)


def _cells(table) -> dict[str, str]:
    rows = table.children[0].children
    return {row.children[1].id: row.children[1].children for row in rows}


def test_the_readout_table_shows_the_derived_numbers(by_pfa):
    cells = _cells(readout_table(by_pfa))
    assert cells["ro-h"] == "10"
    assert cells["ro-pd"] == "0.779" and cells["ro-pm"] == "0.221"
    assert cells["ro-fah"] == "0.0805" and cells["ro-fay"] == "706"
    assert cells["ro-fahc"] == "3.02" and cells["ro-fayc"] == "2.65e+04"
    assert cells["ro-emp"] == "0.008"


def test_no_clusters_when_h0_never_exceeds_h(core, fits):
    r = readouts(core, *fits, np.ones(1000), 3000, RATE_HZ, WINDOW, p_fa=P_FA)
    assert r.false_alarms_per_hour_clustered is None and r.false_alarms_per_year_clustered is None
    assert "never exceeded" in _cells(readout_table(r))["ro-fahc"]


def test_h0_band_is_the_mean_and_deviation_of_the_h0_samples():
    """The calibration's band record (its one owner): values alternating 1 and 3 on the H0 samples give
    mean 2 and deviation 1 exactly; samples outside H0 (100) and NaN do not count."""
    theta = np.where(np.arange(9000) % 2 == 0, 1.0, 3.0)
    theta[6000:] = 100.0
    theta[10] = np.nan
    theta[11] = np.nan  # one 1 and one 3 missing: still mean 2, deviation 1
    in_h0 = np.arange(9000) < 6000
    band = h0_band(pd.DataFrame({"time_s": np.arange(9000) * 0.1, "theta_d": theta}), in_h0)
    assert set(band) == {"theta_d"}
    assert band["theta_d"] == pytest.approx((2.0, 1.0), rel=1e-12)


def test_the_weibull_plot_line_crosses_zero_at_the_scale_and_beta_at_e_times_the_scale():
    """On the plot's axes (ln g, ln(−ln(1−F))) the law F = 1 − exp(−(g/α)^β) gives 0 at g = α and β at
    g = e·α."""
    alpha, beta = 2.0, 1.5
    g = np.geomspace(0.1, 20.0, 50)
    plotting_position = (np.arange(1, 51) - 0.5) / 50
    points = tuning_figures.ProbabilityPoints(g, np.log(-np.log1p(-plotting_position)), "H0")
    fig = tuning_figures.weibull_figure([(points, tuning_figures.FittedLine(alpha, beta))], 5.0, "g")
    line = next(t for t in fig.data if t.mode == "lines")
    ln_x, y = np.log(np.asarray(line.x)), np.asarray(line.y)
    assert np.interp(math.log(alpha), ln_x, y) == pytest.approx(0.0, abs=1e-9)
    assert np.interp(math.log(alpha) + 1.0, ln_x, y) == pytest.approx(beta, rel=1e-9)
