"""Busy operation: an operating change every few minutes, connections, temperature drift (issue 14).

:func:`busy_schedule` draws, after a steady calibration stretch, a sequence of operating changes — pump
steps (ramps of 10-40 L/min/s), slow pump ramps (2-5 L/min/s), choke set-point moves (0.2 bar/s) — one
every ``hold_s`` seconds, and ``connections_per_hour`` connections (pumps ramped down to zero in 20 s,
off for 2-5 minutes, back up in 40 s). It returns the :class:`~drilldiag.simulate.scenario.Scenario` and
the list of :class:`Operation` intervals, so that a trial can place an incident's onset *inside* one of
them (mid-way up a ramp, 15 s after a restart, during a set-point move) and measure the delay by onset
context. Temperature drift: ``temperature_swing_c`` is the amplitude of the simulator's one-hour sine
(5 °C gives a 10 °C swing within the hour).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from drilldiag.simulate.scenario import Incident, NoiseSettings, PlantSettings, Scenario

#: Operation kinds, as :attr:`Operation.kind` names them.
PUMP_STEP = "pump_step"
SLOW_RAMP = "slow_ramp"
SETPOINT_MOVE = "setpoint_move"
CONNECTION = "connection"
OPERATION_KINDS = (PUMP_STEP, SLOW_RAMP, SETPOINT_MOVE, CONNECTION)


@dataclass(frozen=True)
class Operation:
    """One operating change on [start_s, end_s]; for a connection ``restart_s`` is when the pumps start
    again (end_s is when they are back at rate), for the others it equals start_s."""

    kind: str
    start_s: float
    end_s: float
    restart_s: float


@dataclass(frozen=True)
class BusyProfile:
    """How busy the simulated operation is (flows in L/min, times in s)."""

    duration_s: float = 3600.0
    calibration_s: float = 600.0
    calibration_flow_lpm: float = 1300.0
    calibration_choke_bar: float = 15.0
    flow_range_lpm: tuple[float, float] = (270.0, 1500.0)
    hold_s: tuple[float, float] = (180.0, 420.0)
    connections_per_hour: float = 2.0
    slow_ramp_share: float = 0.15
    setpoint_share: float = 0.3
    noise_scale: float = 1.0
    temperature_swing_c: float = 5.0


def busy_schedule(profile: BusyProfile, seed: int, name: str = "busy") -> tuple[Scenario, list[Operation]]:
    """The scenario and its operations; deterministic for a seed."""
    rng = np.random.default_rng(7000 + seed)
    p = profile
    lo, hi = p.flow_range_lpm
    t, q, pc = p.calibration_s, p.calibration_flow_lpm, p.calibration_choke_bar
    pump = [(0.0, q), (t, q)]
    choke = [(0.0, pc), (t, pc)]
    busy_s = p.duration_s - p.calibration_s
    count = round(p.connections_per_hour * busy_s / 3600.0)
    connections = sorted(rng.uniform(p.calibration_s + 60.0, p.duration_s - 400.0, count)) if count else []
    ops: list[Operation] = []
    while True:
        t += rng.uniform(*p.hold_s)
        if t > p.duration_s - 60.0:
            break
        if connections and t >= connections[0]:
            connections.pop(0)
            off = rng.uniform(120.0, 300.0)
            q_new = float(rng.uniform(lo, hi))
            restart = t + 20.0 + off
            pump += [(t, q), (t + 20.0, 0.0), (restart, 0.0), (restart + 40.0, q_new)]
            ops.append(Operation(CONNECTION, t, restart + 40.0, restart))
            t, q = restart + 40.0, q_new
            continue
        draw = rng.uniform()
        if draw < p.setpoint_share:
            pc_new = float(rng.uniform(5.0, 30.0))
            end = t + abs(pc_new - pc) / 0.2
            choke += [(t, pc), (end, pc_new)]
            ops.append(Operation(SETPOINT_MOVE, t, end, t))
            t, pc = end, pc_new
            continue
        q_new = float(rng.uniform(lo, hi))
        slow = draw < p.setpoint_share + p.slow_ramp_share
        rate = rng.uniform(2.0, 5.0) if slow else rng.uniform(10.0, 40.0)
        end = t + abs(q_new - q) / rate
        pump += [(t, q), (end, q_new)]
        ops.append(Operation(SLOW_RAMP if slow else PUMP_STEP, t, end, t))
        t, q = end, q_new
    pump.append((max(p.duration_s, pump[-1][0]), q))
    choke.append((max(p.duration_s, choke[-1][0]), pc))
    scenario = Scenario(
        duration_s=p.duration_s,
        pump_lpm=tuple(pump),
        choke_setpoint_bar=tuple(choke),
        noise=NoiseSettings(scale=p.noise_scale),
        plant=PlantSettings(temperature_swing_c=p.temperature_swing_c),
        seed=seed,
        calibration_s=p.calibration_s,
        name=f"{name}_{seed}",
    )
    return scenario, [o for o in ops if o.end_s <= p.duration_s]


def with_incident(scenario: Scenario, incident: Incident) -> Scenario:
    """The scenario with one incident added."""
    return replace(scenario, incidents=(*scenario.incidents, incident))
