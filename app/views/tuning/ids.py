"""Ids of the tuning view."""

from __future__ import annotations


class TuningIds:
    STATISTIC = "tune-stat"
    H1_START = "h1-start"
    H1_END = "h1-end"
    P_FA_SLIDER = "pfa-slider"
    P_D_SLIDER = "pd-slider"
    WEIBULL = "fig-weibull"
    STATISTIC_TIME = "fig-tune-g"
    READOUTS = "readouts"
    # One cell per read-out, for the tests and for anyone reading the page's values.
    READOUT_H = "ro-h"
    READOUT_P_FA = "ro-pfa"
    READOUT_P_D = "ro-pd"
    READOUT_P_M = "ro-pm"
    READOUT_ALARMS_PER_HOUR = "ro-fah"
    READOUT_ALARMS_PER_YEAR = "ro-fay"
    READOUT_CLUSTERED_PER_HOUR = "ro-fahc"
    READOUT_CLUSTERED_PER_YEAR = "ro-fayc"
    READOUT_EMPIRICAL = "ro-emp"
