"""Model (2) integrated with known θ: the observer's own model, for tests and the observer benchmark.

``simulate_model2`` integrates eq. 2a-2c (RK4) in the scaled units of :mod:`drilldiag.hydraulics.model`
with a PI choke controller; the product uses the independent flow-loop simulator (drilldiag.simulate)
instead. Test modules import it by bare name (``from model2 import ...``): tests/ is on sys.path through
tests/conftest.py.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from drilldiag.friction_laws import FrictionModel
from drilldiag.hydraulics.model import ScaledWell, Theta, scaled_well
from drilldiag.logs import columns
from drilldiag.logs.log import Log
from drilldiag.well import WellConfig


@dataclass(frozen=True)
class Operation:
    """What the crew does, as functions of time (s): pump flow, back-pressure pump, choke, losses.

    choke_setpoint_bar: p_c set-point followed by a PI choke controller (the MPD system's job).
    loss_lpm: flow leaving the annulus just above the bit (negative = influx), for tests of Δq̂.
    """

    pump_lpm: Callable[[float], float]
    choke_setpoint_bar: Callable[[float], float]
    backpressure_pump_lpm: Callable[[float], float] = lambda t: 0.0
    loss_lpm: Callable[[float], float] = lambda t: 0.0


@dataclass(frozen=True)
class Noise:
    """Standard deviations of white measurement noise (bar, L/min)."""

    pressure_bar: float = 0.0
    flow_lpm: float = 0.0


def _pressures(
    sw: ScaledWell,
    fm: FrictionModel,
    th: Theta,
    q_p: float,
    q_bit: float,
    dq_dt: float,
    dp_p: float,
    dp_c: float,
    loss: float,
    distributed: bool,
    annulus_slowdown: float = 0.0,
) -> tuple[float, float, list[float]]:
    """Friction + inertia pressure drops (drillstring, bit, annulus segments) at the current flows.

    Model 2 proper (``distributed=False``): every conduit carries q_bit (eq. 2f-2i). ``distributed=True``
    is richer: drillstring friction at its mean flow (q_p + q_bit)/2, annulus segments at the flow left
    after compression upstream of their middle, whose flow changes at dq_bit/dt − s·C_a d²p_c/dt²
    (``annulus_slowdown`` = C_a d²p_c/dt²). Both put each part's share of the inertia M of eq. 2c
    (M_d, M_a,i) times its flow's rate of change in its pressure drop, which eq. 2f-2i leave out (they
    are written for steady flow).
    """
    q_a = q_bit - loss
    if distributed:
        q_d = q_bit + 0.5 * sw.compliance_d * dp_p
        q_segs = [q_a - sw.compliance_a * dp_c * f for f in sw.segment_mid_fractions]
        accelerations = [dq_dt - annulus_slowdown * f for f in sw.segment_mid_fractions]
    else:
        q_d, q_segs = q_bit, [q_a] * len(th.a_segments)
        accelerations = [dq_dt] * len(th.a_segments)
    drop_d = th.d * fm.drillstring.value(q_d) + sw.inertia_d * dq_dt
    segs = [
        t * fm.annulus_segments[i].value(q_segs[i]) + sw.inertia_a_segments[i] * accelerations[i]
        for i, t in enumerate(th.a_segments)
    ]
    return drop_d, th.b * fm.bit.value(q_bit), segs


def simulate_model2(
    well: WellConfig,
    friction: FrictionModel,
    theta: Theta,
    operation: Operation,
    duration_s: float,
    *,
    sample_period_s: float = 0.1,
    substeps: int = 5,
    noise: Noise | None = None,
    seed: int = 0,
    distributed: bool = False,
    choke_gain_pct_per_bar: float = 2.0,
    choke_reset_time_s: float = 5.0,
    choke_time_constant_s: float = 0.5,
) -> Log:
    """Integrate eq. 2a-2c (RK4, ``substeps`` per sample) with known θ and return the canonical log.

    Starts at steady state for the operation at t = 0. The choke follows the set-point through a PI
    controller on opening (gain in % per bar, reset time in s) with the choke table's inverse as
    feedforward; the actuator follows the command with a first-order lag (``choke_time_constant_s``).
    Columns ``ref_q_bit_lpm`` and ``ref_q_loss_lpm`` hold the truth.
    """
    sw = scaled_well(well)
    choke = well.choke
    n = round(duration_s / sample_period_s) + 1
    h = sample_period_s / substeps
    static = sw.G_a - sw.G_d  # p_p − p_c at rest

    def choke_flow(p_c: float, u: float) -> float:
        return theta.c * float(choke.flow_lpm(p_c, u))

    # Inertia split (distributed): segment i's flow changes at dq/dt − s_i (dq/dt − κ), κ = d q_c/dt at a
    # held opening; M_eff dq/dt + κ Σ M_a,i s_i = p_p − p_c − static − friction.
    held = sum(m * f for m, f in zip(sw.inertia_a_segments, sw.segment_mid_fractions, strict=True))
    effective_inertia = sw.inertia - held if distributed else sw.inertia

    def choke_flow_rate(p_c: float, u: float, dp_c: float, du: float) -> float:
        """d q_c/dt = θ_c (g'(u) u̇ √Δp + g(u) ṗ_c / (2√Δp)); only the distributed inertia needs it."""
        if not distributed:
            return 0.0
        dp = max(abs(p_c - choke.downstream_pressure_bar), 1e-6)
        slope = (float(choke.coefficient(u + 1e-3)) - float(choke.coefficient(u - 1e-3))) / 2e-3
        return theta.c * (
            slope * du * math.sqrt(dp) + float(choke.coefficient(u)) * dp_c / (2.0 * math.sqrt(dp))
        )

    def rhs(t: float, s: list[float], command: float) -> list[float]:
        p_p, p_c, q, u = s
        q_p, loss, bpp = operation.pump_lpm(t), operation.loss_lpm(t), operation.backpressure_pump_lpm(t)
        dp_p = (q_p - q) / sw.compliance_d
        dp_c = (q - loss + bpp - choke_flow(p_c, u)) / sw.compliance_a
        du = (command - u) / choke_time_constant_s
        d0, b0, a0 = _pressures(sw, friction, theta, q_p, q, 0.0, dp_p, dp_c, loss, distributed)
        kappa = choke_flow_rate(p_c, u, dp_c, du)
        dq = (p_p - p_c - static - d0 - b0 - sum(a0) - kappa * held) / effective_inertia
        return [dp_p, dp_c, dq, du]

    # Steady state at t = 0: q_bit = q_p, p_c at its set-point, choke opened to pass the flow.
    q0 = operation.pump_lpm(0.0)
    pc0 = operation.choke_setpoint_bar(0.0)
    loss0, bpp0 = operation.loss_lpm(0.0), operation.backpressure_pump_lpm(0.0)
    d0, b0, a0 = _pressures(sw, friction, theta, q0, q0, 0.0, 0.0, 0.0, loss0, distributed)
    g_needed = (q0 - loss0 + bpp0) / (theta.c * math.sqrt(max(pc0 - choke.downstream_pressure_bar, 1e-6)))
    command = float(choke.opening_for(g_needed))
    state = [pc0 + static + d0 + b0 + sum(a0), pc0, q0, command]
    integral = 0.0

    rows = np.empty((n, 8 + well.n_annulus))
    truth = np.empty((n, 2))
    t = 0.0
    for k in range(n):
        t = k * sample_period_s
        derivative = rhs(t, state, command)
        q_p, loss, bpp = operation.pump_lpm(t), operation.loss_lpm(t), operation.backpressure_pump_lpm(t)
        p_p, p_c, q, u = state
        slowdown = derivative[2] - choke_flow_rate(p_c, u, derivative[1], derivative[3])
        drop_d, drop_b, segs = _pressures(
            sw,
            friction,
            theta,
            q_p,
            q,
            derivative[2],
            derivative[0],
            derivative[1],
            loss,
            distributed,
            slowdown,
        )
        p_d = p_p + sw.G_d - drop_d
        p_a = [p_d - drop_b]
        for i in range(well.n_annulus - 1):
            p_a.append(p_a[-1] - segs[i] - sw.G_ai[i])
        rows[k] = [t, q_p, bpp, u, p_p, p_c, choke_flow(p_c, u), p_d, *p_a]
        truth[k] = (q, loss)
        # Choke PI controller commands the opening; the actuator follows with a first-order lag.
        error = p_c - operation.choke_setpoint_bar(t)
        integral += error * sample_period_s / choke_reset_time_s
        g_ff = (q - loss + bpp) / (theta.c * math.sqrt(max(operation.choke_setpoint_bar(t), 1e-6)))
        command = float(
            np.clip(choke.opening_for(g_ff) + choke_gain_pct_per_bar * (error + integral), 0.0, 100.0)
        )
        for j in range(substeps):
            tj = t + j * h
            k1 = rhs(tj, state, command)
            k2 = rhs(tj + h / 2, [s + h / 2 * d for s, d in zip(state, k1, strict=True)], command)
            k3 = rhs(tj + h / 2, [s + h / 2 * d for s, d in zip(state, k2, strict=True)], command)
            k4 = rhs(tj + h, [s + h * d for s, d in zip(state, k3, strict=True)], command)
            state = [
                s + h / 6 * (a + 2 * b + 2 * c + d)
                for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
            ]

    names = list(columns.canonical(well.n_annulus))
    frame = pd.DataFrame(rows, columns=names)
    if noise is not None:
        rng = np.random.default_rng(seed)
        for c in columns.pressures(well.n_annulus):
            frame[c] += rng.normal(0.0, noise.pressure_bar, n)
        for c in (columns.PUMP_FLOW, columns.CHOKE_FLOW):
            frame[c] += rng.normal(0.0, noise.flow_lpm, n)
    frame["ref_q_bit_lpm"] = truth[:, 0]
    frame["ref_q_loss_lpm"] = truth[:, 1]
    return Log(
        frame=frame,
        source="<simulate_model2>",
        n_annulus=well.n_annulus,
        sample_period_s=sample_period_s,
        segments=((0, n),),
        bridged=np.zeros(n, dtype=bool),
    )
