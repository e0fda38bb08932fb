"""What a sensor layout can tell apart: the signatures of eq. 17/22 seen through the layout's channels.

A reduced layout (drilldiag.logs.layout) estimates one friction scale factor per *group* of friction
parts (θ_d, θ_b, θ_a) that no measured pressure separates. The group's relative change is the friction-
weighted mean of its members' relative changes: with shares w_j = θ_j f_j(q̄) / Σ_{k∈group} θ_k f_k(q̄),

    Δκ/κ = Σ_{j∈group} w_j Δθ_j/θ_j,

so a signature d = (Δθ_d/θ_d, Δθ_b/θ_b, Δθ_a/θ_a, Δq/q_p) becomes P d with P the (groups + 1) × 4
matrix of those shares (and 1 for Δq). Two incident types stay distinguishable when no direction of
one is a non-negative multiple of a direction of the other (the isolation rules fit a magnitude v ≥ 0
along each direction, so collinear directions give the same fit whatever the data); a type whose
projected direction is zero is not detectable at all. Positions exist where the layout has segments
(two or more annulus pressures).

:func:`identifiability` computes the table docs/method.md prints (layout → parameters → types that stay
distinguishable → positions); tests/detection/test_identifiability.py checks the two agree.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from drilldiag.detection.signatures import FrictionShares, Signatures, physics_signatures
from drilldiag.hydraulics.model import nominal_theta
from drilldiag.logs.layout import FRICTION_PARTS, SensorLayout, keep_first_sensors
from drilldiag.vocabulary import INCIDENT_TYPES
from drilldiag.well import WellConfig

#: Directions whose cosine is at least this are the same direction (exact collinearity up to rounding).
COLLINEAR_COSINE = 1.0 - 1e-9


def part_shares(layout: SensorLayout, friction_at_q_bar: Sequence[float]) -> tuple[float, ...]:
    """w_j of each friction part (θ_d, θ_b, θ_a) within its group; ``friction_at_q_bar``: θ_j f_j(q̄) of
    each part (bar). 1 for a part measured on its own."""
    shares = [1.0] * len(FRICTION_PARTS)
    for group in layout.friction_groups:
        if len(group) > 1:
            total = sum(friction_at_q_bar[j] for j in group)
            for j in group:
                shares[j] = friction_at_q_bar[j] / total
    return tuple(shares)


def projection(layout: SensorLayout, shares: Sequence[float]) -> np.ndarray:
    """P of the module docstring: (groups + 1, 4) from the full Θ_D coordinates to the layout's."""
    groups = layout.friction_groups
    p = np.zeros((len(groups) + 1, len(FRICTION_PARTS) + 1))
    for g, group in enumerate(groups):
        for j in group:
            p[g, j] = shares[j]
    p[-1, -1] = 1.0
    return p


def project(sig: Signatures, layout: SensorLayout, shares: Sequence[float]) -> Signatures:
    """The signatures in the layout's Θ_D coordinates (unchanged for a layout that measures every part)."""
    if layout.is_full:
        return sig
    p = projection(layout, shares)
    return replace(sig, detection={t: d @ p.T for t, d in sig.detection.items()})


def _same_direction(a: np.ndarray, b: np.ndarray) -> bool:
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    return na > 0 and nb > 0 and float(a @ b) / (na * nb) >= COLLINEAR_COSINE


def confusable(sig: Signatures) -> dict[str, tuple[str, ...]]:
    """For each type, the other types the projected signatures cannot exclude (some direction of one is a
    positive multiple of some direction of the other)."""
    out = {}
    for t in sig.detection:
        out[t] = tuple(
            u
            for u in sig.detection
            if u != t and any(_same_direction(a, b) for a in sig.detection[t] for b in sig.detection[u])
        )
    return out


def detectable(sig: Signatures) -> tuple[str, ...]:
    """Types with a non-zero projected direction at every position."""
    return tuple(t for t, d in sig.detection.items() if np.all(np.linalg.norm(d, axis=1) > 0))


@dataclass(frozen=True)
class Identifiability:
    """One row of the identifiability table."""

    layout: str
    parameters: tuple[str, ...]
    distinguishable: tuple[str, ...]
    confused: tuple[tuple[str, ...], ...]
    positions: bool


def identifiability(sig: Signatures, layout: SensorLayout, shares: Sequence[float]) -> Identifiability:
    """The table row of a layout: its Θ_D parameters, the types it tells apart from every other type,
    the sets it cannot tell apart, and whether positions exist."""
    projected = project(sig, layout, shares)
    mixed = confusable(projected)
    alone = tuple(t for t in INCIDENT_TYPES if t in detectable(projected) and not mixed[t])
    sets = sorted({tuple(sorted((t, *mixed[t]), key=INCIDENT_TYPES.index)) for t in mixed if mixed[t]})
    return Identifiability(layout.name, layout.detection_channels, alone, tuple(sets), layout.has_positions)


#: The layouts the table covers: (p_d, number of annulus pressures), as a rig may have them.
TABLE_LAYOUTS = ((True, None), (False, None), (True, 1), (False, 1), (True, 0), (False, 0))


def table(well: WellConfig) -> tuple[Identifiability, ...]:
    """The identifiability table for a well (None in TABLE_LAYOUTS: every annulus sensor of the well),
    with the physics signatures and the well file's nominal friction at REFERENCE_FLOW_LPM (the sets
    do not depend on the shares' values, only on which are positive)."""
    rows = []
    for bit, n in TABLE_LAYOUTS:
        n = well.n_annulus if n is None else n
        reduced = keep_first_sensors(well, n)
        nominal = nominal_theta(reduced)
        layout = SensorLayout(bit_pressure=bit, n_annulus=n)
        shares = FrictionShares(nominal.a_segments or (1.0,))
        sig = physics_signatures(reduced, shares)
        rows.append(identifiability(sig, layout, part_shares(layout, (nominal.d, nominal.b, nominal.a))))
    return tuple(rows)


def markdown(rows: Sequence[Identifiability]) -> str:
    """The table as docs/method.md prints it."""
    lines = [
        "| layout | Θ_D parameters | types told apart | types it cannot tell apart | positions |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        confused = "; ".join(" / ".join(s) for s in r.confused) or "none"
        lines.append(
            f"| {r.layout} | {', '.join(r.parameters)} | {', '.join(r.distinguishable) or 'none'} | "
            f"{confused} | {'segments 1..N' if r.positions else 'none'} |"
        )
    return "\n".join(lines)
