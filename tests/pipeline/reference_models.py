"""A small H0 reference model for the reference-tracker tests, with known numbers."""

from __future__ import annotations

from drilldiag.pipeline.reference import ReferenceModel


def flat_reference_model(short_sigma: float) -> ReferenceModel:
    """θ̄ = (θ_d, θ_b, θ_a, Δq, θ_a1) in bar at 1000 L/min; calibrated at q̄ = 1000 L/min, f(q) = (q/1000)²;
    every channel's H0 spread of a short mean is ``short_sigma``."""
    return ReferenceModel(
        theta_bar=(2.0, 4.0, 0.6, -2.0, 0.15),
        flow_channel=3,
        q_bar=1000.0,
        dq_per_q=-0.002,
        friction_exponent=2.0,
        short_sigma=(short_sigma,) * 5,
        step_spread=(1.0,) * 5,
    )
