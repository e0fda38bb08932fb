"""Ids of the Live view."""

from __future__ import annotations


class LiveIds:
    SOURCE = "live-source"
    SPEED = "live-speed"
    START = "live-start"
    STOP = "live-stop"
    ACKNOWLEDGE = "live-acknowledge"
    #: The timer that moves the replay on (disabled while nothing is running).
    TICK = "live-tick"
    #: {"key": live session key}: the board itself stays on the server (Engine.live_session).
    SESSION = "live-session"
    STATUS = "live-status"
    RIG_STATE = "live-rig-state"
    BANNER = "live-banner"
    FIGURE = "live-figure"
