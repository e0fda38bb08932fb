"""The one error family a drilldiag user sees.

Every problem found in a user's input (a well file, a log, a calibration interval, a setting) is raised
as a :class:`DrilldiagError` whose message names the file, key or column, and row where it applies.
The command line and the dashboard show the message and never a traceback.
"""

from __future__ import annotations


class DrilldiagError(Exception):
    """Base class: a problem with the user's input, explained in plain words."""


class ConfigError(DrilldiagError):
    """A well configuration, scenario or mapping file is malformed or physically impossible."""


class LogError(DrilldiagError):
    """A log file cannot be read or fails validation."""


class CalibrationError(DrilldiagError):
    """The H0 (incident-free) calibration interval is unusable."""
