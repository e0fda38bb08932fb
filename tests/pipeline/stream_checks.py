"""The stream against the batch run of the same log and calibration (a plain module: test files import it
by bare name)."""

from __future__ import annotations


def assert_stream_equals_batch(diagnoser, calibration, log, diagnosis) -> None:
    """Pushed row by row, the stream gives the batch run's alarm and type at each sample, and its events."""
    stream = diagnoser.stream(calibration)
    steps = [stream.push(row) for row in log.frame.to_dict("records")]
    assert [s.alarm for s in steps] == list(diagnosis.alarm)
    assert [s.incident for s in steps] == list(diagnosis.isolated_type)
    assert [(e.type, e.start_s, e.end_s) for e in stream.events] == [
        (e.type, e.start_s, e.end_s) for e in diagnosis.events
    ]
