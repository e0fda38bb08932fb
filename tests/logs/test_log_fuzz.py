"""Property: malformed CSV text or random bytes never raise anything but LogError (or give a valid Log)."""

from __future__ import annotations

import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drilldiag.errors import LogError
from drilldiag.logs import columns, read_log
from drilldiag.logs.log import Log

HEADER = ",".join(columns.canonical(4))
CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["", "nan", "NA", "-", "1e400", "0x1F", '"', "'", ";", "2024-01-01T00:00:00Z", " "]),
    st.text(max_size=6),
)
ROWS = st.lists(st.lists(CELLS, min_size=0, max_size=14).map(",".join), min_size=0, max_size=12)
TEXT = st.one_of(
    st.text(max_size=300),
    ROWS.map(lambda rows: "\n".join([HEADER, *rows])),
    st.tuples(ROWS, st.integers(0, 2000)).map(lambda a: "\n".join([HEADER, *a[0]])[: a[1]]),
)
#: 150 examples keep `make test` fast; DRILLDIAG_FUZZ_EXAMPLES=5000 for a longer hunt.
FUZZ = settings(
    max_examples=int(os.environ.get("DRILLDIAG_FUZZ_EXAMPLES", "150")),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)


def _check(data: bytes, name: str) -> None:
    try:
        log = read_log(data, name=name)
    except LogError as exc:
        assert name in str(exc)
        return
    assert isinstance(log, Log)
    assert np.all(np.diff(log.time_s) > 0)
    for a, b in log.segments:
        # p_d is optional: an edit of its header leaves a valid log of the no-p_d layout. A channel the
        # reader takes for mud-pulse data keeps only its own samples, blank between (docs/log_formats.md).
        present = [c for c in columns.canonical(4) if c in log.frame and c not in log.pulsed]
        assert np.isfinite(log.frame[present].iloc[a:b].to_numpy(dtype=float)).all()
        for c in log.pulsed:
            assert np.isfinite(log.frame[c].to_numpy(dtype=float)).any()


@FUZZ
@given(TEXT)
def test_malformed_csv_text_raises_only_log_error(text):
    _check(text.encode("utf-8", errors="surrogatepass"), "fuzz.csv")


@FUZZ
@given(st.binary(max_size=400), st.sampled_from(["fuzz.csv", "fuzz.parquet", "fuzz.las"]))
def test_random_bytes_raise_only_log_error(data, name):
    _check(data, name)


def _valid_text() -> str:
    t = np.arange(30) * 0.1
    rows = [HEADER] + [
        ",".join(f"{v:g}" for v in (ti, 1200, 0, 30, 40, 10, 1200, 35, 18, 16, 14, 12)) for ti in t
    ]
    return "\n".join(rows) + "\n"


VALID = _valid_text()
EDITS = st.lists(
    st.tuples(st.integers(0, len(VALID)), st.integers(0, 40), st.one_of(CELLS, st.sampled_from(["\n", ","]))),
    min_size=1,
    max_size=4,
)


@FUZZ
@given(EDITS)
def test_edited_valid_csv_raises_only_log_error(edits):
    text = VALID
    for at, cut, insert in edits:
        text = text[:at] + insert + text[at + cut :]
    _check(text.encode("utf-8", errors="surrogatepass"), "edited.csv")


def test_the_text_being_edited_is_a_valid_log():
    assert len(read_log(VALID.encode(), name="valid.csv")) == 30
