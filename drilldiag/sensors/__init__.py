"""Sensor validation ahead of the diagnosis: a faulty transmitter is a sensor fault, never an incident.

One module per rule, each causal (sample k is judged from samples up to k) and each tolerance derived
from the noise of that channel measured on the calibration interval (:mod:`.noise`) and from the
hydraulics' time scales (docs/method.md, "Sensor validation"):

* :mod:`.frozen` — a measured channel repeating its value longer than it ever does under H0;
* :mod:`.zero_flow` — the return-flow meter at zero while the pumps run, reached faster than the
  hydraulics can stop the returns;
* :mod:`.spikes` — one-sample jumps far beyond the largest H0 deviation (held at the last good value);
* :mod:`.drift` — one annulus pressure moving alone while its neighbours and the standpipe stay put;
* :mod:`.dropouts` — a channel with no reading (NaN left by the reader).

:func:`.validate.check_sensors` runs them all and returns a per-channel fault mask
(:class:`.faults.SensorCheck`), the interface through which the diagnosis mutes what a faulty channel
feeds (and through which a reduced sensor layout could replace it later).
"""

from drilldiag.sensors.faults import FAULT_KINDS, SensorCheck, SensorFault
from drilldiag.sensors.noise import ChannelNoise, measure_noise
from drilldiag.sensors.validate import check_sensors, repaired

__all__ = [
    "FAULT_KINDS",
    "ChannelNoise",
    "SensorCheck",
    "SensorFault",
    "check_sensors",
    "measure_noise",
    "repaired",
]
