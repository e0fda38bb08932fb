"""The compiled observer update keeps all its memory between calls: one sample at a time, or the rows
in chunks of any size, give the batch run's numbers bit for bit, also on the paths the steady tests
do not walk: a reduced layout's parameter groups, a mud-pulse p_a1 between its values (parameters
held and then stepped over the whole wait) and missing surface values (everything held)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilldiag import load_well, read_log
from drilldiag.estimation import observer as observer_module
from drilldiag.estimation import observer_step
from drilldiag.estimation.observer import AdaptiveObserver
from drilldiag.friction_laws import FrictionCharacteristic, FrictionModel, physics_friction_model
from drilldiag.hydraulics.model import ScalarChoke
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout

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


def test_compiled_shapes_and_choke_are_the_python_ones_bit_for_bit(well_and_log):
    # observer_step carries compiled copies of friction_laws' shapes and of ScalarChoke (the rest of
    # the library still calls those): the two must not drift apart.
    well, _ = well_and_log
    physics = physics_friction_model(well)
    laminar = FrictionCharacteristic(shape="darcy", reynolds_per_lpm=3.0, relative_roughness=1e-4)
    other = FrictionModel(
        drillstring=FrictionCharacteristic(shape="power", exponent=1.83),
        bit=FrictionCharacteristic(shape="power", exponent=2.0),
        annulus=laminar,  # laminar below 767 L/min, the blend up to 1333 L/min, turbulent above
        annulus_segments=physics.annulus_segments,
    )
    flows = np.concatenate([np.linspace(-2000.0, 2000.0, 4001), [0.0, 1e-3, 37.5, 199.99, 1000.0]])
    for friction in (physics, other):
        arrays = AdaptiveObserver(well, friction=friction)._arrays
        for kind, constants, c in zip(arrays.shape, arrays.shape_constants, friction.all(), strict=True):
            compiled = [observer_step._shape(kind, constants, q, arrays.two) for q in flows]
            assert compiled == [c.value(q) for q in flows], c
    choke = ScalarChoke(well.choke)
    rng = np.random.default_rng(1)
    for p_c, u in zip(rng.uniform(-5, 80, 2000), rng.uniform(-10, 110, 2000), strict=True):
        assert observer_step._choke_flow(arrays, p_c, u) == choke.flow_lpm(p_c, u)
