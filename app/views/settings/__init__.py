"""The data-and-settings panel beside every tab: the log on show, its calibration interval, the detection
settings, and the diagnosis run."""
