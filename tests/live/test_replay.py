"""Live sources: a log replayed a stretch of log time at a time, capped in rows, ended at its end; a
followed file read as it grows, restarted when replaced."""

from __future__ import annotations

from drilldiag.detection.events import Event
from drilldiag.live.changes import EventChange
from drilldiag.live.incremental import LiveUpdate
from drilldiag.live.replay import LogReplay
from drilldiag.logs import read_log
from drilldiag.well import load_well

END = EventChange("end", 1, Event("lost_circulation", 1, 1.0, 2.0, 100.0, "lpm"), 9.9)


class Recorder:
    """A stand-in LiveDiagnosis that records the times of the samples it gets."""

    thresholds = (1.0, 2.0)

    def __init__(self) -> None:
        self.times: list[float] = []
        self.finished = 0

    def push(self, samples) -> LiveUpdate:
        self.times += [s["time_s"] for s in samples]
        return LiveUpdate()

    def finish(self):
        self.finished += 1
        return (END,)


def test_a_replay_pushes_the_rows_of_each_stretch_and_ends_its_events_at_the_end(tmp_log, log_frame):
    log = read_log(tmp_log(log_frame(n=100)), well=load_well())  # 0.0 .. 9.9 s
    live = Recorder()
    replay = LogReplay(log, live)
    replay.advance(1.0, max_rows=600)
    assert live.times[-1] == 1.0 and len(live.times) == 11
    replay.advance(2.0, max_rows=5)  # capped: the replay falls behind instead of stalling
    assert len(live.times) == 16 and replay.time_s == live.times[-1]
    assert not replay.done and live.finished == 0
    last = replay.advance(100.0, max_rows=600)
    assert replay.done and live.finished == 1 and last.changes == (END,)
    assert live.times == list(log.time_s)
    assert replay.advance(1.0, 600) == LiveUpdate() and replay.thresholds == (1.0, 2.0)
