"""How far a batch diagnosis has gone: ``callback(fraction done, stage name)``, for a long log's caller.

:meth:`drilldiag.pipeline.diagnoser.Diagnoser.run` takes an optional callback. It is called at the start
of each stage and, inside the long ones (the observer, the GLRT traces), every ``ROWS_PER_REPORT`` rows.
The stages that a batch run does chunk by chunk (:mod:`.chunked`: reference tracking to the localization
GLRTs) take turns; each reports how far through the log it is (:meth:`Progress.part`).
The fraction rises monotonically from 0 to 1; it is the stages' shares of a run's time (``STAGE_SHARES``)
filled in as their rows are done, so it is an estimate of the time done, not a promise of the time left.
Without a callback nothing is reported and every stage runs exactly as it would without this module.
"""

from __future__ import annotations

from collections.abc import Callable

#: The callback: fraction of the run done in [0, 1], and the name of the stage under way.
ProgressCallback = Callable[[float, str], None]

#: Rows between two reports inside a long stage: 1000 s of a 10 Hz log, a few seconds of work.
ROWS_PER_REPORT = 10_000

#: Each stage's share of a batch run's time, in the order the stages run. Measured with the default
#: settings on a 1-hour 10 Hz log (the bundled incident-free hour, 36,001 rows): the observer 10 %, the
#: reference tracking 8 %, the detection GLRTs (the whole log at N_D) 38 %, the localization GLRTs (N_I,
#: only where detection alarms, so its share varies most from log to log) 36 %, the rest 1-2 % each.
STAGE_SHARES: tuple[tuple[str, float], ...] = (
    ("checking the sensors", 0.01),
    ("observer", 0.10),
    ("reference tracking", 0.08),
    ("whitening", 0.01),
    ("detection GLRTs", 0.38),
    ("localization GLRTs", 0.36),
    ("decisions", 0.04),
    ("events", 0.02),
)
DONE = "done"


class Progress:
    """Reports a run's progress to ``callback`` (None: reports nothing). ``stage(name)`` enters a stage
    of :data:`STAGE_SHARES`; ``rows`` (None without a callback) takes the fraction of that stage done."""

    def __init__(self, callback: ProgressCallback | None = None) -> None:
        self._callback = callback
        self._starts, start = {}, 0.0
        for name, share in STAGE_SHARES:
            self._starts[name] = (start, share)
            start += share
        self._stage, self._reported = STAGE_SHARES[0][0], 0.0
        self._parts: dict[str, float] = {}

    def stage(self, name: str) -> None:
        self._stage = name
        self._report(self._starts[name][0])

    @property
    def rows(self) -> Callable[[float], None] | None:
        """The hook a long stage calls with its fraction done (None without a callback: the stage then
        runs its unreported path)."""
        return None if self._callback is None else self._within

    def part(self, name: str, fraction: float) -> None:
        """Stage ``name``, one of stages that take turns chunk by chunk, has done ``fraction`` of the log:
        the run is at the first of them plus each one's share times its fraction."""
        self._stage = name
        self._parts[name] = min(max(fraction, 0.0), 1.0)
        first = min(self._starts[n][0] for n in self._parts)
        self._report(first + sum(self._starts[n][1] * f for n, f in self._parts.items()))

    def done(self) -> None:
        self._stage = DONE
        self._report(1.0)

    def _within(self, fraction: float) -> None:
        start, share = self._starts[self._stage]
        self._report(start + share * min(max(fraction, 0.0), 1.0))

    def _report(self, fraction: float) -> None:
        if self._callback is None:
            return
        # Several calibrations in one run_many pass each stage again: the report never goes back.
        self._reported = max(self._reported, min(fraction, 1.0))
        self._callback(self._reported, self._stage)
