"""Adaptive observer of eq. 5-7 for model (2), in scaled units (bar, L/min, s).

States x = [p_p, p_c, q_bit], inputs u = [q_p, q_bpp, u_c], algebraic outputs z (eq. 6b) and
parameters θ = [θ_c, θ_d, θ_b, θ_a, θ_a,1..θ_a,N] (eq. 2j). Per sample the observer

1. **Pressure and flow states** (eq. 7a). q_bit is NOT taken equal to q_p: it is a state of the
   drillstring mass balance (2a) and momentum balance (2c); the annulus mass balance (2b) carries an
   unknown outflow q_loss (losses > 0, influx < 0) besides the choke flow θ̂_c q_c(p_c, u_c) of (2e).
   With C = V/β and M in scaled units (drilldiag.hydraulics.model) and e_p = p̂_p − p_p,
   e_c = p̂_c − p_c::

       dp̂_p/dt   = (q_p − q̂_bit)/C_d − k₁ e_p
       dq̂_bit/dt = a − b̂ + k₂ C_d e_p,   a = M⁻¹ (p_p − p_c − ΔG − F(θ̂, q̂))      (2c)
       db̂/dt     = −k₃ C_d e_p                                             (bias of a)
       dp̂_c/dt   = (q̂_bit + q_bpp − θ̂_c q_c(p_c, u_c) − q̂_loss)/C_a − c₁ e_c
       dq̂_loss/dt = c₂ C_a e_c

   The momentum term a lets q̂_bit follow the loop's pressure-flow oscillation after a pump-rate
   change without lag; the bias state b̂ absorbs any steady mismatch of a (θ̂ still converging, an
   incident changing friction), so in steady state q̂_bit = q_p exactly whatever θ̂ is. Gains:
   (s + 1/τ_x)³ for the drillstring (k₁ = 3/τ_x, k₂ = 3/τ_x², k₃ = 1/τ_x³), (s + 1/τ_x)² for the
   annulus (c₁ = 2/τ_x, c₂ = 1/τ_x²). The error dynamics are linear with these poles at every
   operating point (a only adds the damping dF/dq ≥ 0) and the linear part is discretised exactly
   (matrix exponential, inputs held over the sample; a linearly implicit), so the update is stable
   for every sample period, flow and pressure. The filtered pressure rates are
   ṗ̂_p = (q_p − q̂_bit)/C_d and ṗ̂_c = (q̂_bit + q_bpp − q̂_c − q̂_loss)/C_a.

2. **Parameters** (eq. 7b, Λ-term). λ of eq. 6g is diagonal, so each θ_j has one algebraic equation
   z_j = η_j + λ_j θ_j (eq. 2e-2i) and its error obeys de/dt = −Λ_j λ_j² e. drilldiag sets
   Λ_j = 1/(τ_θ (λ_j² + ε_j)), ε_j = λ_j(q_floor)², so every parameter converges with time constant
   τ_θ at any flow well above the floor and more slowly near it; the update
   θ̂ ← θ̂ + (1 − exp(−dt/τ_θ · λ²/(λ² + ε))) (r/λ − θ̂), with r = z − η, is the exact solution over
   one sample (a gain between 0 and 1: unconditionally stable). The Γ-term of eq. 7b is not used
   (Γ = 0): for θ_c it would pull θ̂_c toward the annulus mass balance and so absorb part of a loss into
   the choke parameter, hiding it from Δq̂; the rows for θ_d, θ_b, θ_a need a measured q_bit, which
   (2) does not have.
   Friction is evaluated at the compression-corrected local flows: drillstring at its mean flow
   (q_p + q̂_bit)/2, the bit at q̂_bit, the annulus (and segment i) at q̂_bit − C_a ṗ̂_c·s with s the
   fraction of the annulus length from the bit to the middle of the stretch. The inertial pressure
   of each part, M_part times the rate of change of its flow, is removed from its pressure difference:
   M_d dq̂_bit/dt for the drillstring, M_a,i (dq̂_bit/dt − s d(C_a ṗ̂_c)/dt) for the annulus, the
   second term from successive filtered p̂_c (at the start and end of a choke ramp the annulus flow
   near the choke changes while q_bit does not).

3. **Flow change** (eq. 3, compression-corrected). Δq̂ := q̂_c − q_p − q_bpp + C_d ṗ̂_p + C_a ṗ̂_c with
   q̂_c = θ̂_c q_c(p_c, u_c): the choke flow minus the flow the well's volume balance says should leave
   it, which the state equations make equal to −q̂_loss. It is 0 for incident-free operation, pump
   and choke ramps included (their compression flows are in ṗ̂), −q_loss during a loss and +q_influx
   during an influx (Table 1 signs).

Condition (8) with Γ = 0 reads Λ λᵀλ > k I: every λ_j must stay away from zero, i.e. flow through the
bit, the annulus and the choke, and bounded pressures. It is checked every sample as q_p, q̂_bit and
q_c(p_c, u_c) ≥ q_floor and finite p_p ≤ p_max. The steady-flow equations 2f-2i must also hold, so a
compression flow |q_p − q̂_bit| above ``transient_flow_fraction``·q̂_bit while the pump rate is
changing (or within ``settling_time_s`` of a change) counts as a failure too; with a steady pump the
same flow means an incident is moving p_p, and θ̂ keeps adapting to follow it. Where either fails,
θ̂ is frozen (``adapting`` False) and after both hold again
adaptation stays frozen for ``settling_time_s`` so that the transient of a pump restart is not read as
friction; Δq̂ and the states keep running.

Initial guess: unless given, θ̂ is the running mean of the algebraic solutions r_j/λ_j of eq. 2e-2i
over the first ``initial_solve_s`` of informative data in each segment (causal), then the gradient
update takes over. Before any flow is seen θ̂ is the well file's physics (nominal_theta).

The per-sample update is compiled (:mod:`drilldiag.estimation.observer_step`, Python's arithmetic in
Python's order); this class keeps the settings, the well's constants and the memory between samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.linalg import expm

from drilldiag.errors import ConfigError
from drilldiag.estimation import observer_step
from drilldiag.estimation.observer_step import PUMP_AVERAGE_S, PUMP_CHANGE_FRACTION, ObserverArrays
from drilldiag.friction_laws import FrictionModel, physics_friction_model
from drilldiag.hydraulics.model import ScaledWell, nominal_theta, scaled_well
from drilldiag.logs import columns
from drilldiag.logs.layout import SensorLayout, full_layout
from drilldiag.logs.log import Log
from drilldiag.well import WellConfig

__all__ = ["PUMP_AVERAGE_S", "PUMP_CHANGE_FRACTION"]  # defined beside the compiled update
#: Rows gathered into one array at a time by :meth:`AdaptiveObserver.run` (8 floats each).
_ROWS_PER_CHUNK = 100_000


@dataclass(frozen=True)
class ObserverSettings:
    """Tuning of the adaptive observer, each gain chosen from a time constant (seconds).

    state_time_s: τ_x, the pole −1/τ_x of the pressure/flow-state error dynamics (K_x of eq. 7a): a
        triple pole for the drillstring (k₁ = 3/τ_x, k₂ = 3/τ_x², k₃ = 1/τ_x³ on p̂_p, q̂_bit and the
        bias b̂) and a double pole for the annulus (c₁ = 2/τ_x, c₂ = 1/τ_x² on p̂_c and q̂_loss). 1 s: an
        order faster than the friction adaptation, slow enough that a 0.05 bar pressure noise gives
        about 1 L/min of noise on q̂_bit (C_d k₂ σ τ_x-filtered).
    parameter_time_s: τ_θ, time constant of every parameter's convergence (Λ of eq. 7b). 3 s: the
        paper's detection window is 15 s (150 samples), so an incident's step in θ is followed within a
        fraction of it, while the noise on θ̂ averages over 2τ_θ/dt = 60 samples.
    flow_floor_lpm: q_floor of condition (8). Below it the regressors f(q) ≈ (q/1000)² < 0.04 amplify
        pressure noise by > 25 into θ̂ and the flow loop's own operating range (270-1500 L/min) is left;
        200 L/min also keeps flow turbulent (Re > 3e4) where the friction shapes hold.
    max_pressure_bar: bound on p_p for condition (8) (a transmitter at full scale or a spike).
    settling_time_s: adaptation stays frozen this long after condition (8) holds again (pump restart):
        10 τ_x covers the q̂_bit filter and the choke controller's pressure transient.
    transient_flow_fraction: adaptation also holds while the pump rate is changing (or settling after
        a change) and the drillstring compression flow |q_p − q̂_bit| = C_d |ṗ̂_p| exceeds this
        fraction of q̂_bit (then settles as after a stop); with a steady pump such a flow comes from an
        incident moving p_p, which θ̂ must follow, so it does not hold adaptation. 5 %:
        a pump-rate change then holds adaptation (friction read at a flow that is 5 % off would be 10 %
        off), while a 0.2 bar/s choke ramp (C_d·0.2 ≈ 11 L/min, 4 % at 270 L/min) does not.
    initial_solve_s: span of the algebraic initial solve of eq. 2e-2i (the first second of data).
    theta_floor_bar: lower bound of every friction parameter (keeps θ̂ physical, > 0).
    choke_band: bounds of θ_c (dimensionless; 1 when the choke table is right).
    """

    state_time_s: float = 1.0
    parameter_time_s: float = 3.0
    flow_floor_lpm: float = 200.0
    max_pressure_bar: float = 1000.0
    settling_time_s: float = 10.0
    transient_flow_fraction: float = 0.05
    initial_solve_s: float = 1.0
    theta_floor_bar: float = 1e-4
    choke_band: tuple[float, float] = (0.5, 2.0)

    def __post_init__(self) -> None:
        for name in (
            "state_time_s",
            "parameter_time_s",
            "flow_floor_lpm",
            "max_pressure_bar",
            "initial_solve_s",
            "transient_flow_fraction",
        ):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ConfigError(f"observer setting '{name}' must be a positive number, got {value!r}")
        if not (math.isfinite(self.settling_time_s) and self.settling_time_s >= 0):
            raise ConfigError(
                f"observer setting 'settling_time_s' must be >= 0, got {self.settling_time_s!r}"
            )
        if not self.theta_floor_bar > 0:
            raise ConfigError(
                f"observer setting 'theta_floor_bar' must be positive, got {self.theta_floor_bar!r}"
            )
        lo, hi = self.choke_band
        if not 0 < lo < 1 < hi:
            raise ConfigError(
                f"observer setting 'choke_band' must satisfy 0 < low < 1 < high, got {self.choke_band!r}"
            )


def theta_names(n_annulus: int) -> tuple[str, ...]:
    """Column names of θ in the order of eq. 2j."""
    return ("theta_c", "theta_d", "theta_b", "theta_a", *(f"theta_a{i}" for i in range(1, n_annulus + 1)))


def group_names(layout: SensorLayout) -> tuple[str, ...]:
    """Columns of the friction groups a reduced layout estimates as a whole (theta_db, theta_dba, ...)."""
    return tuple(c for c in layout.detection_channels[:-1] if len(c) > len("theta_d"))


def estimate_columns(n_annulus: int, layout: SensorLayout | None = None) -> tuple[str, ...]:
    """The columns of Estimates.frame, in order (a reduced layout's group columns before ``adapting``)."""
    groups = group_names(layout) if layout is not None else ()
    return (
        "time_s",
        "p_p_hat",
        "p_c_hat",
        "q_bit_hat",
        "q_c_hat",
        *theta_names(n_annulus),
        "dq_hat",
        *groups,
        "adapting",
    )


class ParameterGroups:
    """θ of a reduced layout as free parameters: one scale factor κ per group of friction parts.

    Where a pressure between two friction parts is not measured (p_d, p_a1), only their sum is: the
    group's measured pressure difference is Σ_j (Δp_j), the missing pressure cancelling, and the
    observer estimates κ in Σ_j Δp_j = κ Σ_j θ⁰_j f_j(q_j), θ⁰ the well file's physics (nominal_theta),
    with the same exact normalised-gradient step as a single parameter. Each member then reads
    θ_j = κ θ⁰_j: the group's relative change is identified, its split is the physics'. Parameters
    measured on their own (θ_c, a part between two sensors, every segment) are groups of one with
    weight 1, which leaves their arithmetic exactly as without groups. The update reads them as arrays
    (observer_step: ``members``, ``weights``, ``merged``).
    """

    def __init__(self, layout: SensorLayout, nominal: list[float]) -> None:
        n = layout.n_annulus
        parts = [tuple(1 + i for i in g) for g in layout.friction_groups]
        self.members = [(0,), *parts, *((4 + i,) for i in range(n))]
        self.weights = [tuple(nominal[j] for j in g) if len(g) > 1 else (1.0,) for g in self.members]
        self.merged = [k for k, g in enumerate(self.members) if len(g) > 1]

    def weighted(self, values: list[float]) -> list[float]:
        """Σ_j θ⁰_j v_j per group (regressors λ of the free parameters)."""
        return [
            sum(w * values[j] for w, j in zip(ws, g, strict=True))
            for ws, g in zip(self.weights, self.members, strict=True)
        ]


@dataclass(frozen=True)
class Estimates:
    """Observer output, one row per log row (rows outside the log's segments are NaN, not adapting)."""

    frame: pd.DataFrame
    n_annulus: int
    settings: ObserverSettings = field(default_factory=ObserverSettings)


def _state_transition(sw: ScaledWell, settings: ObserverSettings, dt: float) -> tuple[list, list]:
    """Exact discretisation (Φ, Γ) of the linear state filter (see the module docstring).

    State [p̂_p, q̂_bit, b̂, p̂_c, q̂_loss]; inputs held over the sample: [q_p, p_p, q_bpp − q̂_c, p_c, a],
    a the momentum acceleration of eq. 2c. The drillstring error dynamics have the triple pole −1/τ_x,
    the annulus ones the double pole −1/τ_x.
    """
    w = 1.0 / settings.state_time_s
    k1, k2, k3 = 3 * w, 3 * w**2, w**3  # (s + w)^3
    c1, c2 = 2 * w, w**2  # (s + w)^2
    cd, ca = sw.compliance_d, sw.compliance_a
    A = np.array(
        [
            [-k1, -1 / cd, 0.0, 0.0, 0.0],
            [k2 * cd, 0.0, -1.0, 0.0, 0.0],
            [-k3 * cd, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1 / ca, 0.0, -c1, -1 / ca],
            [0.0, 0.0, 0.0, c2 * ca, 0.0],
        ]
    )
    B = np.array(
        [
            [1 / cd, k1, 0.0, 0.0, 0.0],
            [0.0, -k2 * cd, 0.0, 0.0, 1.0],
            [0.0, k3 * cd, 0.0, 0.0, 0.0],
            [0.0, 0.0, 1 / ca, c1, 0.0],
            [0.0, 0.0, 0.0, -c2 * ca, 0.0],
        ]
    )
    big = np.zeros((10, 10))
    big[:5, :5], big[:5, 5:] = A, B
    E = expm(big * dt)
    return E[:5, :5].tolist(), E[:5, 5:].tolist()


class AdaptiveObserver:
    """Eq. 7 with the extensions of the module docstring; ``run`` (batch) and ``step`` (streaming).

    ``initial_theta`` ([θ_c, θ_d, θ_b, θ_a, θ_a,1..N]) replaces the algebraic initial solve when given.
    ``layout`` (default: p_d and every annulus sensor of the well) says which downhole pressures exist;
    a reduced layout estimates a friction group where a pressure is missing (:class:`ParameterGroups`).
    Streaming callers call :meth:`reset` where the data are not contiguous (as ``run`` does at every
    segment start).
    """

    def __init__(
        self,
        well: WellConfig,
        settings: ObserverSettings | None = None,
        friction: FrictionModel | None = None,
        initial_theta: np.ndarray | None = None,
        layout: SensorLayout | None = None,
    ) -> None:
        self.well = well
        self.layout = layout or full_layout(well.n_annulus)
        if self.layout.n_annulus != well.n_annulus:
            raise ConfigError(
                f"layout has {self.layout.n_annulus} annulus pressures but well '{well.name}' has "
                f"{well.n_annulus} annulus sensors"
            )
        self.settings = settings or ObserverSettings()
        self.friction = friction or physics_friction_model(well)
        if self.friction.n_annulus != well.n_annulus:
            raise ConfigError(
                f"friction model has {self.friction.n_annulus} annulus segments but well '{well.name}' "
                f"has {well.n_annulus} annulus sensors"
            )
        n = well.n_annulus
        self._sw = scaled_well(well)
        self._n = n
        self._names = estimate_columns(n, None if self.layout.is_full else self.layout)
        self._pa_columns = columns.annulus_pressures(n)
        if initial_theta is not None:
            initial_theta = [float(v) for v in np.asarray(initial_theta, dtype=float)]
            if len(initial_theta) != 4 + n or not all(math.isfinite(v) for v in initial_theta):
                raise ConfigError(f"initial_theta must hold {4 + n} finite values, got {initial_theta!r}")
        self._initial_theta = initial_theta
        self._nominal = [float(v) for v in nominal_theta(well).vector()]
        sw = self._sw
        chars = self.friction.all()
        q_floor = self.settings.flow_floor_lpm
        floor_regressors = [q_floor] + [c.value(q_floor) for c in chars]
        self._groups = None if self.layout.is_full else ParameterGroups(self.layout, self._nominal)
        if self._groups is not None:
            floor_regressors = self._groups.weighted(floor_regressors)
        self._eps = [v**2 for v in floor_regressors]
        self._offsets = [c.offset_bar for c in chars]
        a_mid = 0.5 * (well.first_annulus_position_m + well.annulus.length_m) / well.annulus.length_m
        self._flow_fractions = [a_mid, *sw.segment_mid_fractions]
        self._inertia = [sw.inertia_d, 0.0, sw.inertia_a, *sw.inertia_a_segments]
        # Constant part of each measured friction loss: hydrostatics of eq. 2f-2i minus the offset.
        statics = [sw.G_d, 0.0, -sw.G_a, *(-g for g in sw.G_ai)]
        self._constants = [g - c for g, c in zip(statics, self._offsets, strict=True)]
        self._static_drop = sw.G_a - sw.G_d  # p_p − p_c at rest
        self._total_inertia = sw.inertia
        self._total_offset = sum(self._offsets[:3])
        self._transitions: dict[float, np.ndarray] = {}
        self._no_transition = np.zeros((1, 5, 10))  # the table of rows none of which steps the states
        self._arrays = self._as_arrays(chars)
        # step()'s inputs and output: surface, annulus, transition index and estimates of one row.
        self._one_row = (
            np.empty((1, 8)),
            np.empty((1, self._n)),
            np.empty(1, dtype=np.int64),
            np.empty((1, len(self._names))),
        )
        self.reset()

    def _as_arrays(self, chars: tuple) -> ObserverArrays:
        """The constants of the update as the compiled one takes them (observer_step)."""
        s, sw = self.settings, self._sw
        shape_constants = [c.constants for c in chars]
        if self._groups is None:  # every parameter free on its own: groups of one, weight 1
            members = [(j,) for j in range(4 + self._n)]
            weights = [(1.0,)] * len(members)
            merged: list[int] = []
        else:
            members, weights, merged = self._groups.members, self._groups.weights, self._groups.merged
        width = max(len(g) for g in members)
        return ObserverArrays(
            limits=np.array(
                [
                    s.flow_floor_lpm,
                    s.max_pressure_bar,
                    s.settling_time_s,
                    s.transient_flow_fraction,
                    s.initial_solve_s,
                    s.parameter_time_s,
                    s.theta_floor_bar,
                    s.choke_band[0],
                    s.choke_band[1],
                    self._static_drop,
                    self._total_inertia,
                    self._total_offset,
                    sw.compliance_a,
                    self.well.choke.downstream_pressure_bar,
                ],
                dtype=float,
            ),
            choke_opening=np.array(self.well.choke.opening_pct, dtype=float),
            choke_coefficient=np.array(self.well.choke.coefficient_lpm_per_sqrt_bar, dtype=float),
            shape=np.array([c.code for c in chars], dtype=np.int64),
            shape_constants=np.array(shape_constants, dtype=float).reshape(len(chars), 5),
            flow_fractions=np.array(self._flow_fractions, dtype=float),
            inertia=np.array(self._inertia, dtype=float),
            constants=np.array(self._constants, dtype=float),
            eps=np.array(self._eps, dtype=float),
            members=np.array([list(g) + [-1] * (width - len(g)) for g in members], dtype=np.int64),
            weights=np.array([list(w) + [0.0] * (width - len(w)) for w in weights], dtype=float),
            merged=np.array(merged, dtype=np.int64),
        )

    # -- streaming ---------------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget the states (next sample starts a new contiguous stretch); θ̂ restarts as configured."""
        n_free = len(self._arrays.eps)
        self._x = np.zeros(5)  # [p̂_p, q̂_bit, b̂, p̂_c, q̂_loss], once flags[HAS_STATE]
        self._theta = np.array(self._initial_theta or self._nominal, dtype=float)
        first = self._arrays.members[:, 0]
        self._free = self._theta[first] / self._arrays.weights[:, 0]  # θ itself for groups of one
        self._regressors = np.array([math.nan] + [0.0] * (3 + self._n))  # λ of eq. 6g, last sample
        self._flags = np.zeros(4, dtype=np.int64)  # observer_step.HAS_STATE, INITIALISED, ...
        self._flags[observer_step.INITIALISED] = self._initial_theta is not None
        # observer_step.LAST_T, INFORMATIVE_SINCE, Q_P_SLOW, PUMP_MOVED_AT, INIT_START, COMPRESSION
        self._clock = np.array([math.nan, math.nan, math.nan, -math.inf, math.nan, math.nan])
        self._init_sums = np.zeros(n_free)
        self._init_counts = np.zeros(n_free, dtype=np.int64)
        # Time since each free parameter's last update while its measurement was missing (mud pulse).
        self._waiting_s = np.zeros(n_free)

    def step(self, row: Mapping[str, float]) -> dict[str, float | bool]:
        """One sample (a mapping of canonical column names) → one row of Estimates.frame as a dict.

        The batch update on one row (observer_step.advance), with its inputs written into buffers kept
        for the purpose: :meth:`_advance`'s array work for many rows costs more than the update itself.
        """
        t, q_p, q_bpp, u_c, p_p, p_c, q_c = values = (
            float(row[columns.TIME]),
            float(row[columns.PUMP_FLOW]),
            float(row.get(columns.BACKPRESSURE_PUMP_FLOW, 0.0)),
            float(row[columns.CHOKE_OPENING]),
            float(row[columns.PUMP_PRESSURE]),
            float(row[columns.CHOKE_PRESSURE]),
            float(row[columns.CHOKE_FLOW]),
        )
        surface, annulus, index, out = self._one_row
        surface[0, :7] = values
        surface[0, 7] = float(row[columns.BIT_PRESSURE]) if self.layout.bit_pressure else 0.0
        annulus[0] = [float(row[c]) for c in self._pa_columns]
        # As _advance decides for its rows: a sample with every surface value steps the states over the
        # time since the last one, once the states exist.
        q_bpp = 0.0 if math.isnan(q_bpp) else q_bpp
        table = self._no_transition
        index[0] = -1
        if math.isfinite(t + q_p + p_p + q_bpp + p_c + u_c + q_c) and self._flags[observer_step.HAS_STATE]:
            table = self._transition(round(float(t - self._clock[observer_step.LAST_T]), 9))[None]
            index[0] = 0
        self._update(surface, annulus, index, table, out)
        values: dict[str, float | bool] = dict(zip(self._names, out[0].tolist(), strict=True))
        values["adapting"] = bool(values["adapting"])
        return values

    # -- batch -------------------------------------------------------------------------------------
    def run(self, log: Log, progress: Callable[[float], None] | None = None) -> Estimates:
        """Every row of ``log`` in time order, restarting at each segment start (same numbers as step);
        ``progress(fraction of the rows done)`` after each chunk of rows."""
        if log.n_annulus != self._n:
            raise ConfigError(
                f"{log.source}: log has {log.n_annulus} annulus pressures but well "
                f"'{self.well.name}' has {self._n}"
            )
        cols = [
            log.column(c) if c in log.frame.columns else np.zeros(len(log))
            for c in (
                columns.TIME,
                columns.PUMP_FLOW,
                columns.BACKPRESSURE_PUMP_FLOW,
                columns.CHOKE_OPENING,
                columns.PUMP_PRESSURE,
                columns.CHOKE_PRESSURE,
                columns.CHOKE_FLOW,
                columns.BIT_PRESSURE,
            )
        ]
        if not self.layout.bit_pressure:
            cols[-1] = np.zeros(len(log))  # a missing p_d cancels in the string-and-bit difference
        annulus = np.column_stack([log.column(c) for c in self._pa_columns] or [np.empty((len(log), 0))])
        out = np.full((len(log), len(self._names)), np.nan)
        out[:, 0] = log.time_s
        out[:, -1] = 0.0
        for start, stop in log.segments:
            self.reset()
            # A chunk of rows at a time: the gathered inputs of a day at 10 Hz would be 55 MB.
            for a in range(start, stop, _ROWS_PER_CHUNK):
                b = min(a + _ROWS_PER_CHUNK, stop)
                surface = np.column_stack([c[a:b] for c in cols])
                out[a:b] = self._advance(surface, np.ascontiguousarray(annulus[a:b], dtype=float))
                if progress is not None:
                    progress(b / len(log))
        frame = pd.DataFrame(out, columns=list(self._names), copy=False)
        frame["adapting"] = frame["adapting"].astype(bool)
        return Estimates(frame=frame, n_annulus=self._n, settings=self.settings)

    # -- the update --------------------------------------------------------------------------------
    def _transition(self, dt: float) -> np.ndarray:
        """[Φ | Γ] (5, 10) of the exact discretisation for this sample period (cached)."""
        key = round(dt, 9)
        if key not in self._transitions:
            Phi, Gam = _state_transition(self._sw, self.settings, key)
            self._transitions[key] = np.hstack([np.array(Phi), np.array(Gam)])
        return self._transitions[key]

    def _advance(self, surface: np.ndarray, annulus: np.ndarray) -> np.ndarray:
        """observer_step.advance over consecutive rows of one stretch, from the current memory.

        Each sample with every surface value steps the states over the time since the last such
        sample (or starts them, the first time after a reset): the transitions for those periods
        are computed here, the only part that needs scipy.
        """
        t = surface[:, 0]
        q_bpp = np.where(np.isnan(surface[:, 2]), 0.0, surface[:, 2])
        complete = np.isfinite(
            t + surface[:, 1] + surface[:, 4] + q_bpp + surface[:, 5] + surface[:, 3] + surface[:, 6]
        )
        rows = np.flatnonzero(complete)
        previous = np.concatenate(([self._clock[observer_step.LAST_T]], t[rows[:-1]]))
        has_state = np.ones(len(rows), dtype=bool)
        has_state[0:1] = bool(self._flags[observer_step.HAS_STATE])
        periods = t[rows] - previous
        keys: dict[float, int] = {}
        index = np.full(len(t), -1, dtype=np.int64)
        for r, dt, stepped in zip(rows.tolist(), periods.tolist(), has_state.tolist(), strict=True):
            if stepped:
                index[r] = keys.setdefault(round(dt, 9), len(keys))
        table = np.array([self._transition(k) for k in keys]).reshape(len(keys), 5, 10)
        if not len(keys):
            table = self._no_transition
        out = np.empty((len(t), len(self._names)))
        self._update(np.ascontiguousarray(surface, dtype=float), annulus, index, table, out)
        return out

    def _update(
        self, surface: np.ndarray, annulus: np.ndarray, index: np.ndarray, table: np.ndarray, out: np.ndarray
    ) -> None:
        """observer_step.advance on these rows, from and into the observer's memory."""
        observer_step.advance(
            self._arrays,
            surface,
            annulus,
            index,
            table,
            self._x,
            self._theta,
            self._free,
            self._regressors,
            self._flags,
            self._clock,
            self._init_sums,
            self._init_counts,
            self._waiting_s,
            out,
        )
