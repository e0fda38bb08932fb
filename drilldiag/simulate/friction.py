"""Darcy–Weisbach pipe friction with the Churchill (1977) friction factor, valid from laminar through
transitional to fully rough turbulent flow, so the simulated friction is not exactly θ q² (eq. 2k).
"""

from __future__ import annotations

import numpy as np

from drilldiag.well import M3S_PER_LPM, PA_PER_BAR


def churchill_friction_factor(reynolds: np.ndarray, relative_roughness: np.ndarray | float) -> np.ndarray:
    """Darcy friction factor f(Re, ε/D) (Churchill 1977); f → 64/Re in laminar flow."""
    re = np.maximum(np.asarray(reynolds, dtype=float), 1e-3)
    a = (2.457 * np.log(1.0 / ((7.0 / re) ** 0.9 + 0.27 * relative_roughness))) ** 16
    b = (37530.0 / re) ** 16
    return 8.0 * ((8.0 / re) ** 12 + (a + b) ** -1.5) ** (1.0 / 12.0)


def pipe_friction_bar(
    q_lpm: np.ndarray,
    length_m: np.ndarray | float,
    diameter_m: np.ndarray | float,
    area_m2: np.ndarray | float,
    roughness_m: np.ndarray | float,
    density_kg_m3: np.ndarray | float,
    viscosity_pa_s: float,
) -> np.ndarray:
    """Signed friction loss Δp = f (L/D) ρ v|v| / 2 in bar for a flow q (L/min)."""
    q = np.asarray(q_lpm, dtype=float) * M3S_PER_LPM
    v = q / area_m2
    reynolds = density_kg_m3 * np.abs(v) * diameter_m / viscosity_pa_s
    f = churchill_friction_factor(reynolds, np.asarray(roughness_m) / diameter_m)
    return f * (length_m / diameter_m) * density_kg_m3 * v * np.abs(v) / 2.0 / PA_PER_BAR


def orifice_loss_bar(
    q_lpm: np.ndarray | float, area_m2: np.ndarray | float, discharge_coefficient: float, density_kg_m3: float
) -> np.ndarray:
    """Signed orifice loss Δp = ρ q|q| / (2 C_d² A²) in bar."""
    q = np.asarray(q_lpm, dtype=float) * M3S_PER_LPM
    return (
        density_kg_m3
        * q
        * np.abs(q)
        / (2.0 * discharge_coefficient**2 * np.asarray(area_m2) ** 2)
        / PA_PER_BAR
    )


def water_viscosity_pa_s(temperature_c: float | np.ndarray) -> np.ndarray:
    """Water viscosity from the Vogel equation μ = A·10^(B/(T − C)), A = 2.414e-5 Pa s, B = 247.8 K,
    C = 140 K (within 2.5 % from 0 to 370 °C)."""
    return 2.414e-5 * 10.0 ** (247.8 / (np.asarray(temperature_c) + 273.15 - 140.0))
