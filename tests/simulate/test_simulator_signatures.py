"""Signatures from physics (docs/simulator.md): directions of the steady-state change of Θ_D and Θ_I."""

from __future__ import annotations

import pytest

from drilldiag.simulate.signatures import incident_signature

TOL = 0.01  # relative change below 1 % counts as "unchanged"


def sign(x: float) -> int:
    return 0 if abs(x) < TOL else (1 if x > 0 else -1)


def pattern(sig, names):
    return [sign(sig.relative_change[n]) for n in names]


THETA_D = ["theta_d", "theta_b", "theta_a", "dq"]
THETA_I = ["theta_a1", "theta_a2", "theta_a3", "theta_a4"]


@pytest.mark.parametrize(
    ("kind", "position", "theta_d", "theta_i"),
    [
        # Table 1 / eq. 17 and eq. 22a: a loss lowers friction in and above its segment, not below
        ("lost_circulation", 2, [0, 0, -1, -1], [0, -1, -1, -1]),
        # washout: less flow below the leak (drillstring, bit, annulus); eq. 22a has +1 for the segment
        # holding the leak, the simulator gives −1 there (flow below the leak point is reduced)
        ("washout", 3, [-1, -1, -1, 0], [-1, -1, -1, 0]),
        ("pack_off", 2, [0, 0, 1, 0], [0, 1, 0, 0]),  # eq. 22b
        ("bit_plugging", None, [0, 1, 0, 0], [0, 0, 0, 0]),
    ],
)
def test_signature_directions(kind, position, theta_d, theta_i):
    sig = incident_signature(kind, position, settle_s=90.0)
    assert pattern(sig, THETA_D) == theta_d
    assert pattern(sig, THETA_I) == theta_i


def test_loss_flow_signature_is_the_loss():
    sig = incident_signature("lost_circulation", 4, magnitude=260.0, settle_s=90.0)
    assert sig.relative_change["dq"] == pytest.approx(-260.0 / 1300.0, rel=1e-3)
