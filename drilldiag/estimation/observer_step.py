"""The adaptive observer's per-sample update (eq. 5-7, drilldiag.estimation.observer), compiled.

:class:`~drilldiag.estimation.observer.AdaptiveObserver` keeps its settings, friction shapes, choke
table and parameter groups as plain arrays (:class:`ObserverArrays`) and its memory in a few more;
:func:`advance` runs the update over rows of a log, in place on that memory, for the batch run and
for one streamed sample alike. The arithmetic is Python's, in Python's order (no fastmath), so the
estimates are those of the interpreted update it replaces, bit for bit. The module docstring of
``observer`` says what each step means; the comments here say only how the arrays are laid out.

Rows: ``surface`` (n, 8) = [t, q_p, q_bpp, u_c, p_p, p_c, q_c, p_d], ``annulus`` (n, N) the p_a,i.
``transition[k]`` indexes ``transitions`` (m, 5, 10), the exact discretisation [Φ | Γ] for the time
since the last sample with every surface value (−1 where there is none: the first such sample of a
stretch, or a sample missing one); the caller computes them (scipy's expm), see ``observer.run``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from drilldiag.compiled import compiled
from drilldiag.friction_laws import TWO, shape_value

#: A pump-rate change is the stroke-counter flow leaving its PUMP_AVERAGE_S average by this fraction.
PUMP_AVERAGE_S = 2.0
PUMP_CHANGE_FRACTION = 0.01

# Indices into ObserverArrays.limits and into the float memory ``clock``.
(FLOW_FLOOR, MAX_PRESSURE, SETTLING, TRANSIENT_FRACTION, INITIAL_SOLVE, PARAMETER_TIME, THETA_FLOOR) = range(
    7
)
(CHOKE_LOW, CHOKE_HIGH, STATIC_DROP, TOTAL_INERTIA, TOTAL_OFFSET, COMPLIANCE_A, CHOKE_P0) = range(7, 14)
(LAST_T, INFORMATIVE_SINCE, Q_P_SLOW, PUMP_MOVED_AT, INIT_START, COMPRESSION) = range(6)
# Indices into the integer memory ``flags``.
HAS_STATE, INITIALISED, INIT_COUNT, SEEN_STOP = range(4)


class ObserverArrays(NamedTuple):
    """The constants of one observer as arrays (built by AdaptiveObserver)."""

    limits: np.ndarray  # (14,) settings and well constants, indexed as above
    choke_opening: np.ndarray  # the choke table's openings (%)
    choke_coefficient: np.ndarray  # and its coefficients (L/min per √bar)
    shape: np.ndarray  # (3+N,) int: each friction part's shape code (friction_laws.shape_value)
    shape_constants: np.ndarray  # (3+N, 5): each part's FrictionCharacteristic.constants
    flow_fractions: np.ndarray  # (1+N,) s of each annulus part
    inertia: np.ndarray  # (3+N,)
    constants: np.ndarray  # (3+N,) hydrostatics minus offsets
    eps: np.ndarray  # (n_free,) ε_j of Λ_j
    members: np.ndarray  # (n_free, M) int: the θ indices of each free parameter (−1 padding)
    weights: np.ndarray  # (n_free, M): θ⁰_j of each member (1 for a group of one)
    merged: np.ndarray  # (G,) int: the free parameters that are groups of several parts
    #: friction_laws.TWO, passed at run time (see there).
    two: float = TWO


@compiled
def _choke_flow(a, p_c, u):  # pragma: no cover - compiled
    """hydraulics.model.ScalarChoke.flow_lpm: q_c(p_c, u_c) of eq. 2e with θ_c = 1."""
    us, gs = a.choke_opening, a.choke_coefficient
    dp = p_c - a.limits[CHOKE_P0]
    if not dp:
        return 0.0
    if u <= us[0]:
        g = gs[0]
    elif u >= us[-1]:
        g = gs[-1]
    else:
        i = np.searchsorted(us, u, side="right") - 1
        g = gs[i] + (gs[i + 1] - gs[i]) * (u - us[i]) / (us[i + 1] - us[i])
    return math.copysign(g * math.sqrt(abs(dp)), dp)


@compiled
def _py_max(a, b):  # pragma: no cover - compiled
    return b if b > a else a  # Python's max(a, b)


@compiled
def _py_min(a, b):  # pragma: no cover - compiled
    return b if b < a else a  # Python's min(a, b)


@compiled
def _group_sum(values, members, weights, k, weighted):  # pragma: no cover - compiled
    """Σ_j θ⁰_j v_j (weighted) or Σ_j v_j over free parameter k's members, from 0 as Python's sum."""
    acc = 0.0
    for m in range(members.shape[1]):
        j = members[k, m]
        if j < 0:
            break
        acc += weights[k, m] * values[j] if weighted else values[j]
    return acc


@compiled
def _adapt(
    a, theta, free, regressors, measured, t, dt, flags, clock, sums, counts, waiting
):  # pragma: no cover
    """AdaptiveObserver's initial solve, then the exact normalised-gradient step (eq. 7b, Λ-term)."""
    lim = a.limits
    n_free = len(free)
    solutions = np.empty(n_free)
    for k in range(n_free):
        lam = _group_sum(regressors, a.members, a.weights, k, True)
        solutions[k] = _group_sum(measured, a.members, a.weights, k, False) / lam
    new = np.empty(n_free)
    if not flags[INITIALISED]:
        if flags[INIT_COUNT] == 0:
            clock[INIT_START] = t
        flags[INIT_COUNT] += 1
        for k in range(n_free):
            sol = solutions[k]
            if sol == sol:  # not NaN: a measurement
                sums[k] += sol
                counts[k] += 1
        for k in range(n_free):
            new[k] = sums[k] / counts[k] if counts[k] else free[k]
        flags[INITIALISED] = t - clock[INIT_START] >= lim[INITIAL_SOLVE] - 1e-9
    elif math.isfinite(dt):
        for k in range(n_free):
            th, sol = free[k], solutions[k]
            if sol != sol:  # NaN: no measurement this sample
                waiting[k] += dt
                new[k] = th
                continue
            lam = _group_sum(regressors, a.members, a.weights, k, True)
            rate = -(dt + waiting[k]) / lim[PARAMETER_TIME]
            waiting[k] = 0.0
            new[k] = th + (1.0 - math.exp(rate * lam * lam / (lam * lam + a.eps[k]))) * (sol - th)
    else:
        return
    free[0] = _py_min(_py_max(new[0], lim[CHOKE_LOW]), lim[CHOKE_HIGH])
    for k in range(1, n_free):
        free[k] = new[k] if new[k] > lim[THETA_FLOOR] else lim[THETA_FLOOR]
    for k in range(n_free):  # θ_j = κ θ⁰_j
        for m in range(a.members.shape[1]):
            j = a.members[k, m]
            if j < 0:
                break
            theta[j] = free[k] * a.weights[k, m]


@compiled
def advance(
    a,
    surface,
    annulus,
    transition,
    transitions,
    x,
    theta,
    free,
    regressors,
    flags,
    clock,
    sums,
    counts,
    waiting,
    out,
):  # pragma: no cover - compiled
    """The update over these rows, writing one row of Estimates.frame each into ``out``."""
    lim = a.limits
    n = annulus.shape[1]
    n_parts = 3 + n
    floor = lim[FLOW_FLOOR]
    flows = np.empty(n_parts)
    measured = np.empty(1 + n_parts)
    for k in range(surface.shape[0]):
        t, q_p, q_bpp, u_c, p_p, p_c, q_c, p_d = surface[k]
        q_bpp = 0.0 if math.isnan(q_bpp) else q_bpp
        adapting = False
        if not math.isfinite(t + q_p + p_p + q_bpp + p_c + u_c + q_c):
            # A missing surface value: hold states and parameters (the log reader bridges short gaps);
            # a missing downhole pressure (mud pulse) holds only the parameters that need it (_adapt).
            q_choke_model = regressors[0]
        else:
            q_choke_model = _choke_flow(a, p_c, u_c)
            net_choke_side = q_bpp - theta[0] * q_choke_model
            dq_bit_dt, dt, annulus_slowdown = 0.0, math.nan, 0.0
            if not flags[HAS_STATE]:
                x[0], x[1], x[2], x[3], x[4] = p_p, q_p, 0.0, p_c, 0.0
                flags[HAS_STATE] = 1
            else:
                dt = t - clock[LAST_T]
                x0, x1, x2, x3, x4 = x[0], x[1], x[2], x[3], x[4]
                # dq_bit/dt of eq. 2c (AdaptiveObserver's momentum term), F at the last regressors.
                friction = theta[1] * regressors[1] + theta[2] * regressors[2] + theta[3] * regressors[3]
                drive = p_p - p_c - lim[STATIC_DROP] - friction - lim[TOTAL_OFFSET]
                slope = 2.0 * abs(friction) / _py_max(abs(x1), floor)
                u4 = drive / (lim[TOTAL_INERTIA] + dt * slope)
                r = transitions[transition[k]]
                for i in range(5):
                    x[i] = (
                        r[i, 0] * x0
                        + r[i, 1] * x1
                        + r[i, 2] * x2
                        + r[i, 3] * x3
                        + r[i, 4] * x4
                        + r[i, 5] * q_p
                        + r[i, 6] * p_p
                        + r[i, 7] * net_choke_side
                        + r[i, 8] * p_c
                        + r[i, 9] * u4
                    )
                dq_bit_dt = (x[1] - x1) / dt
                compression = lim[COMPLIANCE_A] * (x[3] - x3) / dt
                if math.isfinite(clock[COMPRESSION]):
                    annulus_slowdown = (compression - clock[COMPRESSION]) / dt
                clock[COMPRESSION] = compression
            clock[LAST_T] = t
            q_bit, q_loss = x[1], x[4]
            compression_a = q_bit + net_choke_side - q_loss
            flows[0], flows[1] = 0.5 * (q_p + q_bit), q_bit
            for i in range(1 + n):
                flows[2 + i] = q_bit - compression_a * a.flow_fractions[i]
            regressors[0] = q_choke_model
            for i in range(n_parts):
                regressors[1 + i] = shape_value(a.shape[i], a.shape_constants[i], flows[i], a.two)

            alpha = _py_min(1.0, dt / PUMP_AVERAGE_S) if math.isfinite(dt) else 1.0
            slow = clock[Q_P_SLOW]
            clock[Q_P_SLOW] = q_p if math.isnan(slow) else slow + alpha * (q_p - slow)
            if abs(q_p - clock[Q_P_SLOW]) > PUMP_CHANGE_FRACTION * _py_max(clock[Q_P_SLOW], floor):
                clock[PUMP_MOVED_AT] = t
            pump_settling = t - clock[PUMP_MOVED_AT] < lim[SETTLING]
            informative = (
                _py_min(_py_min(q_p, q_bit), q_choke_model) >= floor
                and p_p <= lim[MAX_PRESSURE]
                and not (pump_settling and abs(q_p - q_bit) > lim[TRANSIENT_FRACTION] * q_bit)
            )
            if not informative:
                clock[INFORMATIVE_SINCE] = math.nan
                flags[SEEN_STOP] = 1
            elif math.isnan(clock[INFORMATIVE_SINCE]):
                clock[INFORMATIVE_SINCE] = t if flags[SEEN_STOP] else t - lim[SETTLING]
            adapting = informative and t - clock[INFORMATIVE_SINCE] >= lim[SETTLING] - 1e-9
            if adapting:
                # The measured pressure difference of each part (upstream − downstream + constant −
                # inertia × acceleration); without p_a1 (or p_d) the missing pressure is 0 and cancels.
                p_a1 = annulus[k, 0] if n else 0.0
                measured[0] = q_c
                for j in range(n_parts):
                    if j == 0:
                        up, down, acc = p_p, p_d, dq_bit_dt
                    elif j == 1:
                        up, down, acc = p_d, p_a1, 0.0
                    else:  # the annulus (j = 2, from p_a1 to p_c) and its segments
                        up = p_a1 if j == 2 else annulus[k, j - 3]
                        down = annulus[k, j - 2] if 2 < j < 2 + n else p_c
                        acc = dq_bit_dt - annulus_slowdown * a.flow_fractions[j - 2]
                    measured[1 + j] = up - down + a.constants[j] - a.inertia[j] * acc
                _adapt(a, theta, free, regressors, measured, t, dt, flags, clock, sums, counts, waiting)
        # The row of Estimates.frame: Δq̂ = −q̂_loss (the state equations make them equal).
        row = out[k]
        row[0] = t
        if flags[HAS_STATE]:
            row[1], row[2], row[3], q_loss = x[0], x[3], x[1], x[4]
        else:
            row[1], row[2], row[3], q_loss = math.nan, math.nan, math.nan, math.nan
        row[4] = theta[0] * q_choke_model
        n_theta = len(theta)
        row[5 : 5 + n_theta] = theta
        row[5 + n_theta] = -q_loss
        for g in range(len(a.merged)):
            row[6 + n_theta + g] = _group_sum(theta, a.members, a.weights, a.merged[g], False)
        row[-1] = 1.0 if adapting else 0.0
