"""Canonical log columns of docs/contracts.md §1 (a fixed contract: other tools read it)."""

from __future__ import annotations

TIME = "time_s"
PUMP_FLOW = "q_p_lpm"
BACKPRESSURE_PUMP_FLOW = "q_bpp_lpm"
CHOKE_OPENING = "u_c_pct"
PUMP_PRESSURE = "p_p_bar"
CHOKE_PRESSURE = "p_c_bar"
CHOKE_FLOW = "q_c_lpm"
BIT_PRESSURE = "p_d_bar"
REFERENCE_PREFIX = "ref_"

#: Columns every log must carry (q_bpp is optional: 0 when absent; the downhole pressures p_d and
#: p_a1..p_aN are optional: which of them a log has is its sensor layout, drilldiag.logs.layout).
REQUIRED = (TIME, PUMP_FLOW, CHOKE_OPENING, PUMP_PRESSURE, CHOKE_PRESSURE, CHOKE_FLOW)
OPTIONAL = (BACKPRESSURE_PUMP_FLOW, BIT_PRESSURE)


def annulus_pressure(i: int) -> str:
    """Column of p_a,i (1 just downstream the bit, N nearest the choke)."""
    return f"p_a{i}_bar"


def annulus_pressures(n_annulus: int) -> tuple[str, ...]:
    return tuple(annulus_pressure(i) for i in range(1, n_annulus + 1))


def canonical(n_annulus: int) -> tuple[str, ...]:
    """All canonical columns in their documented order."""
    return (
        TIME,
        PUMP_FLOW,
        BACKPRESSURE_PUMP_FLOW,
        CHOKE_OPENING,
        PUMP_PRESSURE,
        CHOKE_PRESSURE,
        CHOKE_FLOW,
        BIT_PRESSURE,
        *annulus_pressures(n_annulus),
    )


def pressures(n_annulus: int) -> tuple[str, ...]:
    return (PUMP_PRESSURE, CHOKE_PRESSURE, BIT_PRESSURE, *annulus_pressures(n_annulus))


def flows() -> tuple[str, ...]:
    return (PUMP_FLOW, BACKPRESSURE_PUMP_FLOW, CHOKE_FLOW)
