"""Flow-loop simulator: a distributed hydraulic plant richer than the observer's model (eq. 2), five
incident injectors, realistic sensors, scenario files and the paper's sample cases.

Build a scenario in code (the evaluation generates thousands this way)::

    from drilldiag.simulate import Incident, NoiseSettings, Scenario, simulate, steps, write_log

    scenario = Scenario(
        duration_s=1800.0,
        pump_lpm=steps([1300, 1000, 1300], hold_s=500.0, ramp_s=30.0),   # (time_s, L/min) breakpoints
        choke_setpoint_bar=((0.0, 15.0), (1200.0, 15.0), (1230.0, 18.0)),
        incidents=(Incident("lost_circulation", start_s=900.0, end_s=1300.0, magnitude=300.0,
                            position=1, ramp_s=20.0),),
        noise=NoiseSettings(scale=1.0),
        seed=3,
    )
    result = simulate(scenario, progress=True)      # .frame (docs/contracts.md §1 + ref_ columns), .truth
    write_log(result, "loss.csv")                   # loss.csv + loss.truth.json

Variations are ``dataclasses.replace(scenario, seed=4)`` or ``replace(scenario.incidents[0], position=2)``.
Or read a TOML scenario (layout in :mod:`drilldiag.simulate.scenario`) with :func:`load_scenario`.
Incident magnitudes: L/min (loss, washout leak, gas at the injection point), plugged area fraction (bit
plugging), bar at the starting flow (pack-off). Position j is the annulus segment between p_a,j and
p_a,j+1 (p_a,N+1 = p_c); the incident sits mid-segment unless ``distance_m`` (from the bit) is given.
Physics, parameter values and their sources: docs/simulator.md.
"""

from drilldiag.simulate.run import SimulationResult, simulate, write_log
from drilldiag.simulate.scenario import (
    Incident,
    NoiseSettings,
    PlantSettings,
    Scenario,
    load_scenario,
    scenario_from_dict,
    steps,
    to_toml,
)

__all__ = [
    "INCIDENT_TYPES",
    "Incident",
    "NoiseSettings",
    "PlantSettings",
    "Scenario",
    "SimulationResult",
    "load_scenario",
    "scenario_from_dict",
    "simulate",
    "steps",
    "to_toml",
    "write_log",
]
