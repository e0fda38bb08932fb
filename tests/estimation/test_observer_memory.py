"""The compiled observer update keeps all its memory between calls: one sample at a time, or the rows
in chunks of any size, give the batch run's numbers bit for bit, also on the paths the steady tests
do not walk: a reduced layout's parameter groups, a mud-pulse p_a1 between its values (parameters
held and then stepped over the whole wait) and missing surface values (everything held)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilldiag import load_well, read_log
from drilldiag.estimation import observer as observer_module
from drilldiag.estimation import observer_step
from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.friction_laws import (
    LAMINAR_REYNOLDS,
    TURBULENT_REYNOLDS,
    FrictionCharacteristic,
    darcy_factor,
    physics_friction_model,
)
from drilldiag.hydraulics.model import ScalarChoke
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout
from drilldiag.vocabulary import REFERENCE_FLOW_LPM

SAMPLE = Path(__file__).resolve().parents[2] / "sample_data" / "lost_circulation.csv"


@pytest.fixture(scope="module")
def well_and_log():
    well = load_well()
    log = read_log(SAMPLE, well=well)
    frame = log.frame.iloc[6000:8000].reset_index(drop=True)  # steady circulation into the first loss
    rng = np.random.default_rng(8)
    p_a1 = columns.annulus_pressures(well.n_annulus)[0]
    frame.loc[np.arange(len(frame)) % 12 != 0, p_a1] = np.nan  # a mud-pulse reading every 1.2 s
    frame.loc[rng.random(len(frame)) < 0.01, columns.CHOKE_PRESSURE] = np.nan
    return well, replace(log, frame=frame, segments=((0, 900), (900, len(frame))))


@pytest.mark.parametrize("bit_pressure", [True, False], ids=["full", "without-p_d"])
def test_streamed_and_chunked_rows_give_the_batch_numbers(well_and_log, bit_pressure, monkeypatch):
    well, log = well_and_log
    layout = SensorLayout(bit_pressure=bit_pressure, n_annulus=well.n_annulus)
    batch = AdaptiveObserver(well, layout=layout).run(log).frame
    assert batch["adapting"].any()
    observer = AdaptiveObserver(well, layout=layout)
    streamed = []
    for start, stop in log.segments:
        observer.reset()
        streamed += [observer.step(r) for r in log.frame.iloc[start:stop].to_dict("records")]
    names = list(batch.columns)
    values = np.array([[float(r[c]) for c in names] for r in streamed])
    assert np.array_equal(values, batch.to_numpy(dtype=float), equal_nan=True)
    monkeypatch.setattr(observer_module, "_ROWS_PER_CHUNK", 7)
    assert AdaptiveObserver(well, layout=layout).run(log).frame.equals(batch)


def _python_darcy_factor(reynolds, relative_roughness):
    """friction_laws.darcy_factor as it was in plain Python, before the compiled shape replaced it."""
    if reynolds <= LAMINAR_REYNOLDS:
        return 64.0 / max(reynolds, 1e-12)
    turbulent = (
        0.25 / math.log10(relative_roughness / 3.7 + 5.74 / max(reynolds, TURBULENT_REYNOLDS) ** 0.9) ** 2
    )
    if reynolds >= TURBULENT_REYNOLDS:
        return turbulent
    w = (reynolds - LAMINAR_REYNOLDS) / (TURBULENT_REYNOLDS - LAMINAR_REYNOLDS)
    return (1.0 - w) * 64.0 / LAMINAR_REYNOLDS + w * turbulent


def _python_shape(c):
    """friction_laws' plain-Python f(q) closure as it was (the compiled shape_value is now the one)."""
    inv_ref = 1.0 / REFERENCE_FLOW_LPM
    if c.shape == "orifice":
        return lambda q: q * inv_ref * abs(q * inv_ref)
    if c.shape == "power":
        return lambda q: math.copysign(abs(q * inv_ref) ** c.exponent, q)
    re_per_lpm, eps = c.reynolds_per_lpm, c.relative_roughness
    inv_factor_ref = 1.0 / _python_darcy_factor(re_per_lpm * REFERENCE_FLOW_LPM, eps)
    rough = eps / 3.7

    def darcy(q):
        r = q * inv_ref
        re = re_per_lpm * abs(q)
        if re >= TURBULENT_REYNOLDS:
            factor = 0.25 / math.log10(rough + 5.74 * re**-0.9) ** 2
        else:
            factor = _python_darcy_factor(re, eps)
        return factor * inv_factor_ref * r * abs(r)

    return darcy


def test_the_compiled_shapes_are_the_python_ones_bit_for_bit(well_and_log):
    # friction_laws.shape_value (what FrictionCharacteristic.value and the compiled observer both call)
    # against the plain-Python shapes it replaced, through laminar, blend and turbulent flow.
    well, _ = well_and_log
    physics = physics_friction_model(well)
    laminar = FrictionCharacteristic(shape="darcy", reynolds_per_lpm=3.0, relative_roughness=1e-4)
    chars = (
        *physics.all(),
        FrictionCharacteristic(shape="power", exponent=1.83),
        FrictionCharacteristic(shape="power", exponent=2.0),
        laminar,  # laminar below 767 L/min, the blend up to 1333 L/min, turbulent above
        FrictionCharacteristic(shape="darcy", reynolds_per_lpm=40.0, relative_roughness=3e-3),
    )
    rng = np.random.default_rng(2)
    flows = np.concatenate(
        [np.linspace(-2000.0, 2000.0, 4001), rng.uniform(-3000.0, 3000.0, 4000), [0.0, 1e-3, 37.5, 199.99]]
    )
    for c in chars:
        python = _python_shape(c)
        assert [c.value(q) for q in flows] == [python(q) for q in flows], c
        assert [c.scalar()(q) for q in flows[:50]] == [python(q) for q in flows[:50]], c
    for reynolds in np.concatenate([rng.uniform(0.0, 1e6, 3000), [0.0, 2300.0, 3000.0, 4000.0]]):
        for roughness in (0.0, 1e-4, 3e-3):
            assert darcy_factor(reynolds, roughness) == _python_darcy_factor(reynolds, roughness)


def test_the_compiled_choke_is_the_python_one_bit_for_bit(well_and_log):
    # observer_step carries a compiled copy of ScalarChoke (the rest of the library still calls it):
    # the two must not drift apart.
    well, _ = well_and_log
    arrays = AdaptiveObserver(well)._arrays
    choke = ScalarChoke(well.choke)
    rng = np.random.default_rng(1)
    for p_c, u in zip(rng.uniform(-5, 80, 2000), rng.uniform(-10, 110, 2000), strict=True):
        assert observer_step._choke_flow(arrays, p_c, u) == choke.flow_lpm(p_c, u)
