"""The distributed single-phase (plus free gas) hydraulics of the flow loop, and its time integration.

Equations (bar, L/min, s), on the grid of :mod:`drilldiag.simulate.grid`:

* node i (mass balance with effective bulk modulus, pipe compliance included in β):
  C_i dp_i/dt = Σ q_in − Σ q_out + sources,  C_i = V_liquid,i / β + V_gas,i / p_abs,i
* face f (momentum): (ρ L_f / A_f) dq_f/dt = p_up − p_down + ρ g (h_up − h_down) − F_f(q_f)
  with F_f Darcy–Weisbach (Churchill friction factor), the bit face an orifice ρ q|q| / (2 C_d² A²), a
  pack-off an extra orifice loss.
* sources: pump into drillstring node 0, choke out of the last annulus node
  (q_c = g_c(u_c) √(ρ_l/ρ_mix) √(p_c − p_c0)), loss sink, washout orifice between the drillstring and
  annulus nodes at the same distance from the bit, gas injection and expansion.

Integration: linearly implicit (Rosenbrock–Euler, L-stable) fixed step on the whole state, the face flows
eliminated by a Schur complement, so each step is one dense solve of size 2·cells + 2. Gas transport is
explicit (it moves at the liquid velocity, far slower than the acoustic modes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dgesv

from drilldiag.simulate.friction import orifice_loss_bar, pipe_friction_bar
from drilldiag.simulate.grid import Grid, build_grid
from drilldiag.simulate.incidents import PlacedIncident
from drilldiag.simulate.scenario import PlantSettings
from drilldiag.simulate.sensors import quantise
from drilldiag.well import PA_PER_BAR, WellConfig

GAS_CONSTANT_N2_J_KG_K = 296.8
ATMOSPHERE_BAR = 1.01325
LPM_PER_M3S = 60000.0
MAX_GAS_FRACTION = 0.9
#: Width of the √ regularisation near zero pressure difference (choke, washout), bar.
SQRT_SMOOTHING_BAR = 0.05
#: Pressure below which a formation loss fades out (a sink cannot draw a near-empty annulus), bar.
LOSS_FADE_BAR = 0.5


def smooth_sqrt(x: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """sgn(x)√|x| made smooth at 0: x (x² + ε²)^(-1/4), and its derivative."""
    r = x * x + SQRT_SMOOTHING_BAR**2
    return x * r**-0.25, (0.5 * x * x + SQRT_SMOOTHING_BAR**2) * r**-1.25


def _clamp(x: float, lo: float, hi: float) -> float:
    """np.clip for one float (the time loop calls it 40 times a simulated second; np.clip on a scalar
    costs microseconds of dispatch)."""
    return min(max(float(x), lo), hi)


@dataclass(frozen=True)
class Inputs:
    """Inputs per internal step (pump flow) and per sample (the rest)."""

    pump_lpm: np.ndarray  # (n_steps,) true flow, pulsation included
    initial_pump_lpm: float  # mean pump flow at t = 0, for the steady start
    measured_pump_lpm: np.ndarray  # (n_samples,) the flow meter reading the choke controller uses
    setpoint_bar: np.ndarray  # (n_samples,)
    viscosity_pa_s: np.ndarray  # (n_samples,)
    levels: np.ndarray  # (n_samples, n_incidents), 0..1
    choke_pressure_error_bar: np.ndarray  # (n_samples,) what the controller's transmitter adds


@dataclass(frozen=True)
class Record:
    """Plant state at each sample time."""

    p_bar: np.ndarray  # (n_samples, n_nodes)
    q_lpm: np.ndarray  # (n_samples, n_faces)
    gas_fraction: np.ndarray  # (n_samples, annulus nodes)
    choke_opening_pct: np.ndarray
    choke_flow_lpm: np.ndarray
    pump_lpm: np.ndarray
    loss_lpm: np.ndarray
    washout_lpm: np.ndarray
    gas_in_lpm: np.ndarray
    gas_volume_l: np.ndarray
    bit_plugged_fraction: np.ndarray
    packoff_dp_bar: np.ndarray
    #: bar/(L/min)² of the pack-off in force in each annulus face that holds one (for the sensor model)
    packoff_coefficient: dict[int, np.ndarray]


class Plant:
    """Flow-loop hydraulics: constant coefficients, steady state, and the time loop."""

    def __init__(self, well: WellConfig, settings: PlantSettings, incidents: tuple[PlacedIncident, ...]):
        self.well, self.settings, self.incidents = well, settings, incidents
        self.grid: Grid = build_grid(well, settings.cells, settings.bit_inertia_length_m)
        g = self.grid
        self.rho = well.fluid_density_kg_m3
        self.liquid_compliance = g.node_volume_m3 / g.node_bulk_modulus_bar * LPM_PER_M3S  # L/min·s/bar
        self.inertance = self.rho * g.face_length_m / (g.face_area_m2 * LPM_PER_M3S * PA_PER_BAR)
        self.dh = g.node_height_m[g.face_up] - g.node_height_m[g.face_down]
        self.ann = g.annulus_nodes
        self.ann_faces = g.annulus_faces
        self.ann_volume = g.node_volume_m3[self.ann]
        self.gas_rt = GAS_CONSTANT_N2_J_KG_K * settings.gas_temperature_k
        table_g = np.asarray(well.choke.coefficient_lpm_per_sqrt_bar)
        rising = np.concatenate([[True], np.diff(table_g) > 0])
        self._choke_inverse = (table_g[rising], np.asarray(well.choke.opening_pct)[rising])
        self._choke_table = (np.asarray(well.choke.opening_pct), table_g)
        # Without gas the densities are constant: computed once (the time loop asks 40 times a second).
        self._liquid_densities = self._mixture_densities(np.zeros(self.grid.cells + 1))

    # --- pieces of the right-hand side ------------------------------------------------------------------

    def densities(self, gas_fraction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mixture density per node and per face (mean of its two nodes); read-only arrays."""
        if not gas_fraction.any():
            return self._liquid_densities
        return self._mixture_densities(gas_fraction)

    def _mixture_densities(self, gas_fraction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        node = np.full(self.grid.n_nodes, self.rho)
        node[self.ann] = self.rho * (1.0 - gas_fraction)
        face = 0.5 * (node[self.grid.face_up] + node[self.grid.face_down])
        node.flags.writeable = face.flags.writeable = False
        return node, face

    def losses(
        self,
        q: np.ndarray,
        face_density: np.ndarray,
        viscosity: float,
        plugged: float,
        packoff: dict[int, float],
    ) -> np.ndarray:
        """Friction and local losses F_f(q_f) of every face, bar."""
        g = self.grid
        loss = pipe_friction_bar(
            q, g.face_length_m, g.face_diameter_m, g.face_area_m2, g.face_roughness_m, face_density, viscosity
        )
        bit = self.well.bit
        loss[g.bit_face] += orifice_loss_bar(
            q[g.bit_face], bit.nozzle_area_m2 * (1.0 - plugged), bit.discharge_coefficient, self.rho
        )
        for face, k in packoff.items():
            loss[face] += k * q[face] * abs(q[face])
        return loss

    def choke_coefficient(self, opening_pct: float, density_last: float) -> float:
        return float(np.interp(opening_pct, *self._choke_table)) * np.sqrt(self.rho / density_last)

    # --- steady state ---------------------------------------------------------------------------------

    def steady_state(
        self, q_lpm: float, setpoint_bar: float, viscosity: float
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Pressures, flows and choke opening of the incident-free loop at a constant flow, the choke
        holding ``setpoint_bar`` (closed, pressure trapped, when there is no flow)."""
        g, choke = self.grid, self.well.choke
        q = np.full(g.n_faces, float(q_lpm))
        if q_lpm > 0:
            root, _ = smooth_sqrt(setpoint_bar - choke.downstream_pressure_bar)
            opening = float(np.clip(choke.opening_for(q_lpm / root), 0.0, 100.0))
            coefficient = float(choke.coefficient(opening))
            # Solve q = g_c √(p_c − p_c0) for p_c with the smoothed root (a few Newton steps).
            x = (q_lpm / coefficient) ** 2
            for _ in range(30):
                value, slope = smooth_sqrt(x)
                x -= (coefficient * value - q_lpm) / (coefficient * slope)
            p_choke = choke.downstream_pressure_bar + x
        else:
            opening, p_choke = 0.0, setpoint_bar
        _, face_rho = self.densities(np.zeros(g.cells + 1))
        drop = self.losses(q, face_rho, viscosity, 0.0, {}) - self.hydrostatic(face_rho)
        p = np.empty(g.n_nodes)
        p[g.choke_node] = p_choke
        for f in range(g.n_faces - 1, -1, -1):  # march upstream from the choke: p_up = p_down + F − G
            p[g.face_up[f]] = p[g.face_down[f]] + drop[f]
        return p, q, opening

    def hydrostatic(self, face_density: np.ndarray) -> np.ndarray:
        return face_density * 9.80665 * self.dh / PA_PER_BAR

    # --- time loop ------------------------------------------------------------------------------------

    def run(self, inputs: Inputs, resolution_bar: float, progress=None) -> Record:
        """Integrate over all samples; ``progress(n)`` is called with the number of samples done."""
        s, g, well = self.settings, self.grid, self.well
        n_samples = len(inputs.setpoint_bar)
        sub = round(s.sample_period_s / s.step_s)
        dt = s.sample_period_s / sub
        n_nodes, n_faces = g.n_nodes, g.n_faces
        B = g.incidence
        Bt = B.T.copy()
        cn = g.choke_node
        ann0 = g.annulus_node(0)
        p0c = well.choke.downstream_pressure_bar

        p, q, opening = self.steady_state(
            inputs.initial_pump_lpm, inputs.setpoint_bar[0], inputs.viscosity_pa_s[0]
        )
        integral = opening - (
            self._feedforward(inputs.measured_pump_lpm[0], inputs.setpoint_bar[0])
            if s.controller_feedforward
            else 0.0
        )
        gas_mass = np.zeros(g.cells + 1)
        constants: dict[int, float] = {}  # per incident, fixed from the state when it starts

        rec = {
            k: np.zeros(n_samples)
            for k in ("u", "qc", "qp", "loss", "wash", "gas_in", "gas_vol", "plug", "po_dp")
        }
        # Per face: a sensor inside a face sees only the pack-off in force in that face, not another's.
        rec_po = {
            pl.annulus_face: np.zeros(n_samples) for pl in self.incidents if pl.annulus_face is not None
        }
        rec_p = np.zeros((n_samples, n_nodes))
        rec_q = np.zeros((n_samples, n_faces))
        rec_alpha = np.zeros((n_samples, g.cells + 1))
        kp = s.controller_gain_pct_per_bar
        ki = kp / s.controller_integral_time_s
        ts = s.sample_period_s
        step_index = 0
        for k in range(n_samples):
            mu = inputs.viscosity_pa_s[k]
            plugged, packoff, sinks, leaks, injections = self._active(inputs.levels[k], p, q, mu, constants)

            # Record the state at the sample time, then let the controller act on what it measures.
            alpha = self._gas_fraction(gas_mass, p)
            node_rho, _ = self.densities(alpha)
            rec_p[k], rec_q[k], rec_alpha[k] = p, q, alpha
            coeff = self.choke_coefficient(opening, node_rho[cn])
            rec["u"][k] = opening
            rec["qc"][k] = coeff * smooth_sqrt(p[cn] - p0c)[0]
            rec["qp"][k] = inputs.pump_lpm[step_index]
            rec["loss"][k] = sum(m * np.tanh(max(p[n], 0.0) / LOSS_FADE_BAR) for n, m in sinks)
            rec["wash"][k] = sum(c * smooth_sqrt(p[a] - p[b])[0] for a, b, c in leaks)
            rec["gas_in"][k] = sum(
                m * self.gas_rt / ((p[ann0 + n] + ATMOSPHERE_BAR) * PA_PER_BAR) * LPM_PER_M3S
                for n, m in injections
            )
            rec["gas_vol"][k] = 1000.0 * float(np.sum(alpha * self.ann_volume))
            rec["plug"][k] = plugged
            for face, c in packoff.items():
                rec_po[face][k] = c
            rec["po_dp"][k] = sum(c * q[f] * abs(q[f]) for f, c in packoff.items())
            if progress is not None and k % 600 == 0:
                progress(k)

            measured = quantise(p[cn] + inputs.choke_pressure_error_bar[k], resolution_bar)
            error = measured - inputs.setpoint_bar[k]
            base = (
                self._feedforward(inputs.measured_pump_lpm[k], inputs.setpoint_bar[k])
                if s.controller_feedforward
                else 0.0
            )
            command = base + integral + kp * error
            if 0.0 < command < 100.0 or (command >= 100.0 and error < 0) or (command <= 0.0 and error > 0):
                integral = _clamp(integral + ki * error * ts, -100.0, 100.0)
            command = _clamp(base + integral + kp * error, 0.0, 100.0)

            for _ in range(sub):
                rate = _clamp(
                    (command - opening) / s.choke_time_constant_s,
                    -s.choke_rate_limit_pct_per_s,
                    s.choke_rate_limit_pct_per_s,
                )
                opening += dt * rate
                p, q, gas_mass = self._step(
                    p,
                    q,
                    gas_mass,
                    dt,
                    inputs.pump_lpm[step_index],
                    opening,
                    mu,
                    plugged,
                    packoff,
                    sinks,
                    leaks,
                    injections,
                    B,
                    Bt,
                )
                step_index += 1
        if progress is not None:
            progress(n_samples)
        return Record(
            p_bar=rec_p,
            q_lpm=rec_q,
            gas_fraction=rec_alpha,
            choke_opening_pct=rec["u"],
            choke_flow_lpm=rec["qc"],
            pump_lpm=rec["qp"],
            loss_lpm=rec["loss"],
            washout_lpm=rec["wash"],
            gas_in_lpm=rec["gas_in"],
            gas_volume_l=rec["gas_vol"],
            bit_plugged_fraction=rec["plug"],
            packoff_dp_bar=rec["po_dp"],
            packoff_coefficient=rec_po,
        )

    def _active(
        self, levels: np.ndarray, p: np.ndarray, q: np.ndarray, viscosity: float, constants: dict[int, float]
    ) -> tuple:
        """What the incidents do during one sample: plugged bit fraction, pack-off coefficients per face,
        loss sinks (node, L/min), washout leaks (drill node, annulus node, K), gas injections (annulus
        index, kg/s). ``constants`` keeps each incident's coefficient fixed from the state at its start."""
        plugged, packoff, sinks, leaks, injections = 0.0, {}, [], [], []
        for i, placed in enumerate(self.incidents):
            lvl, inc = levels[i], placed.incident
            if inc.type == "bit_plugging":
                plugged += lvl * inc.magnitude
                continue
            if lvl <= 0.0:
                continue
            if inc.type == "lost_circulation":
                sinks.append((placed.annulus_node, inc.magnitude * lvl))
            elif inc.type == "washout":
                if i not in constants:
                    constants[i] = self._washout_coefficient(placed, q, viscosity, inc.magnitude)
                leaks.append((placed.drill_node, placed.annulus_node, constants[i] * lvl))
            elif inc.type == "pack_off":
                if i not in constants:
                    constants[i] = inc.magnitude / max(abs(q[placed.annulus_face]), 100.0) ** 2
                face = placed.annulus_face
                packoff[face] = packoff.get(face, 0.0) + constants[i] * lvl
            elif inc.type == "gas_influx":
                node = placed.annulus_node
                if i not in constants:
                    p_abs = (p[node] + ATMOSPHERE_BAR) * PA_PER_BAR
                    constants[i] = inc.magnitude / LPM_PER_M3S * p_abs / self.gas_rt
                injections.append((node - self.grid.annulus_node(0), constants[i] * lvl))
        return min(plugged, 0.95), packoff, sinks, leaks, injections

    def _feedforward(self, pump_lpm: float, setpoint_bar: float) -> float:
        """Opening that passes the measured pump flow at the set-point by the choke table (eq. 2e), the
        model-based part of an MPD choke controller; the PI term trims what the model misses."""
        if pump_lpm <= 0:
            return 0.0
        head = max(setpoint_bar - self.well.choke.downstream_pressure_bar, 0.1)
        return float(np.interp(pump_lpm / np.sqrt(head), *self._choke_inverse))

    def _washout_coefficient(
        self, placed: PlacedIncident, q: np.ndarray, viscosity: float, leak_lpm: float
    ) -> float:
        """Orifice coefficient K (L/min/√bar) that leaks ``leak_lpm`` at the present operating point once
        settled: the pressure difference is the loss along the path drillstring node → bit → annulus
        node, which carries the flow less the leak (the flow taken as at least 1.5 × the leak)."""
        g = self.grid
        faces = np.r_[
            np.arange(placed.drill_node, g.bit_face + 1),
            g.annulus_face(0) + np.arange(placed.annulus_node - g.annulus_node(0)),
        ]
        # At low flow the leak could exceed what passes the bit; size the orifice at a flow that can feed it.
        reference = np.maximum(q, 1.5 * leak_lpm)
        reduced = reference.copy()
        reduced[faces] = reference[faces] - leak_lpm
        _, face_rho = self.densities(np.zeros(g.cells + 1))
        drop = self.losses(reduced, face_rho, viscosity, 0.0, {}) - self.hydrostatic(face_rho)
        root, _ = smooth_sqrt(float(np.sum(drop[faces])))
        return leak_lpm / max(float(root), 0.3)

    def _gas_fraction(self, gas_mass: np.ndarray, p: np.ndarray) -> np.ndarray:
        if not gas_mass.any():
            return np.zeros_like(gas_mass)
        p_abs = (p[self.ann] + ATMOSPHERE_BAR) * PA_PER_BAR
        return np.minimum(gas_mass * self.gas_rt / p_abs / self.ann_volume, MAX_GAS_FRACTION)

    def _step(self, p, q, gas_mass, dt, pump, opening, mu, plugged, packoff, sinks, leaks, injections, B, Bt):
        """One linearly implicit Euler step: (M − dt J) Δy = dt f(y)."""
        g = self.grid
        cn = g.choke_node
        ann = self.ann
        has_gas = bool(injections) or gas_mass.any()
        compliance = self.liquid_compliance.copy()
        source = np.zeros(g.n_nodes)
        jac = np.zeros(g.n_nodes)
        if has_gas:
            p_abs = (p[ann] + ATMOSPHERE_BAR) * PA_PER_BAR
            gas_volume = gas_mass * self.gas_rt / p_abs
            alpha = np.minimum(gas_volume / self.ann_volume, MAX_GAS_FRACTION)
            compliance[ann] = (
                self.liquid_compliance[ann] * (1 - alpha) + gas_volume / p_abs * PA_PER_BAR * LPM_PER_M3S
            )
        else:
            alpha = np.zeros(g.cells + 1)
        node_rho, face_rho = self.densities(alpha)
        losses = self.losses(q, face_rho, mu, plugged, packoff)
        slope = 2.0 * np.abs(losses) / (np.abs(q) + 1e-3)

        source[0] += pump
        coeff = self.choke_coefficient(opening, node_rho[cn])
        root, droot = smooth_sqrt(p[cn] - self.well.choke.downstream_pressure_bar)
        q_choke = coeff * root
        source[cn] -= q_choke
        jac[cn] -= coeff * droot
        off = []
        for node, m in sinks:
            t = np.tanh(max(p[node], 0.0) / LOSS_FADE_BAR)
            source[node] -= m * t
            if p[node] > 0:
                jac[node] -= m * (1 - t * t) / LOSS_FADE_BAR
        for d, a, c in leaks:
            root_w, droot_w = smooth_sqrt(p[d] - p[a])
            source[d] -= c * root_w
            source[a] += c * root_w
            off.append((d, a, c * droot_w))
        if has_gas:
            source[ann] += self._gas_expansion(q, alpha, p_abs, injections, q_choke)

        f_p = B @ q + source
        f_q = -(Bt @ p) + self.hydrostatic(face_rho) - losses
        diag_q = self.inertance + dt * slope
        A = (B / diag_q) @ Bt * (dt * dt)
        A.flat[:: g.n_nodes + 1] += compliance - dt * jac
        for d, a, c in off:
            A[d, d] += dt * c
            A[a, a] += dt * c
            A[d, a] -= dt * c
            A[a, d] -= dt * c
        _, _, dp, info = dgesv(A, dt * f_p + dt * dt * (B @ (f_q / diag_q)), overwrite_a=1, overwrite_b=1)
        if info != 0:
            raise FloatingPointError(f"flow-loop step matrix is singular (LAPACK info {info})")
        dq = (dt * f_q - dt * (Bt @ dp)) / diag_q
        p_new, q_new = p + dp, q + dq
        if has_gas:
            gas_mass = self._transport_gas(gas_mass, q_new, alpha, p_abs, injections, q_choke, dt)
        return p_new, q_new, gas_mass

    def _gas_flux(self, q, alpha, p_abs, q_choke):
        """Gas volume flux through each annulus face and out of the choke (L/min, at the upwind node's
        pressure) by drift flux: q_g = α (C₀ q + v_d A). For flow toward the choke α at the face is the
        upwind value with a minmod-limited slope (second order, no new extrema), so a gas slug is not
        smeared over the whole annulus by 100 m cells; reverse flow uses plain upwind."""
        s = self.settings
        qa = q[self.ann_faces]
        forward = qa >= 0
        behind = np.concatenate([alpha[:1], alpha[:-2]])  # node upstream of each face's upwind node
        left, right = alpha[:-1] - behind, alpha[1:] - alpha[:-1]
        slope = np.where(left * right > 0, np.sign(left) * np.minimum(np.abs(left), np.abs(right)), 0.0)
        a_face = np.where(forward, alpha[:-1] + 0.5 * slope, alpha[1:])
        area = self.grid.face_area_m2[self.ann_faces]
        qg = np.minimum(s.gas_distribution_coefficient * a_face, 1.0) * qa
        qg += np.where(forward, a_face, 0.0) * s.gas_drift_velocity_m_s * area * LPM_PER_M3S
        p_up = np.where(forward, p_abs[:-1], p_abs[1:])
        qg_choke = min(s.gas_distribution_coefficient * alpha[-1], 1.0) * q_choke
        return qg, p_up, forward, qg_choke

    def _gas_expansion(self, q, alpha, p_abs, injections, q_choke) -> np.ndarray:
        """Extra volume source from gas expanding into a node at lower pressure, and from injection."""
        qg, p_up, forward, _ = self._gas_flux(q, alpha, p_abs, q_choke)
        extra = np.zeros(len(alpha))
        into = np.where(forward, np.arange(1, len(alpha)), np.arange(len(alpha) - 1))
        np.add.at(extra, into, np.abs(qg) * (p_up / p_abs[into] - 1.0))
        for n, m in injections:
            extra[n] += m * self.gas_rt / p_abs[n] * LPM_PER_M3S
        return extra

    def _transport_gas(self, gas_mass, q, alpha, p_abs, injections, q_choke, dt) -> np.ndarray:
        qg, p_up, _, qg_choke = self._gas_flux(q, alpha, p_abs, q_choke)
        mdot = qg / LPM_PER_M3S * p_up / self.gas_rt
        change = np.zeros(len(gas_mass))
        change[:-1] -= mdot
        change[1:] += mdot
        change[-1] -= qg_choke / LPM_PER_M3S * p_abs[-1] / self.gas_rt
        for n, m in injections:
            change[n] += m
        return np.maximum(gas_mass + dt * change, 0.0)
