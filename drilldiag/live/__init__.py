"""Live monitoring: follow a growing log, diagnose it as it grows, report each change of an event.

:mod:`.follower` reads the complete new lines of a growing file (``tail -f``), :mod:`.rows` turns log
lines into canonical samples with the batch reader's checks, :mod:`.changes` turns successive event lists
into start / update / end changes, and :mod:`.incremental` ties them to the core's
:class:`~drilldiag.pipeline.stream.DiagnosisStream`: one pipeline, fed a row at a time.
"""
