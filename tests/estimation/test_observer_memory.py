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
from drilldiag.estimation.observer import AdaptiveObserver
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
