"""Incident signatures: the direction each incident moves Θ_D and Θ_I (Table 1, eq. 17 and 22).

Two sets are offered.

* ``paper``: the ±1/0 tables of eq. 17 (Υ_D) and eq. 22 (Υ_I) as printed.
* ``physics`` (default): derived from a flow split in the quadratic-like friction model, in the common
  scale drilldiag isolates in — *relative* changes of the friction parameters (Δθ/θ₀) and the flow change as
  a fraction of the pump flow (Δq/q_p). An incident of size ε (fraction of the circulating flow that is
  lost, leaked, or — for plugging and pack-off — a unit relative rise) moves those coordinates by ε times
  the signature below. With friction ∝ q^e (e ≈ 2; the observer's fitted exponent), a conduit section that
  carries (1 − ε)q instead of q loses a fraction e·ε of its friction, weighted by the share w of the
  parameter's friction that lies in that section:

  ========================  ==========  ======  ==============  ======
  incident at position j    Δθ_d/θ_d    Δθ_b/θ_b  Δθ_a/θ_a      Δq/q_p
  ========================  ==========  ======  ==============  ======
  lost circulation          0           0       −e·w_above(j)   −1
  drillstring washout       −e·s_j/L_d  −e      −e·w_below(j)   0
  gas influx                0           0       +1              +1
  bit plugging              0           +1      0               0
  pack-off                  0           0       +1              0
  ========================  ==========  ======  ==============  ======

  w_above(j) is the share of annulus friction downstream of the loss (segments above j plus the part of
  j above the loss point), w_below(j) the share upstream of a washout's re-entry point, s_j the leak's
  distance from the bit. Per segment (Θ_I, eq. 22): a loss lowers θ_a,i for every segment above it (and
  part of its own), which agrees with Υ_I(1); a washout lowers θ_a,i for segments *below* it and the
  lower part of its own segment, and leaves segments above unchanged. The paper's Υ_I(2) puts +1 on the
  washout's own segment (and −1 on the segments below, as here); a flow split says that segment's friction
  falls too (the flow is reduced between the bit and the leak, which lies inside it), so the physics set
  differs from eq. 22a there, and from eq. 17 in the
  size of the θ_b change (a washout lowers the bit's flow by the whole leak, so θ_b falls most). Gas
  influx assumes friction-dominated flow in a near-horizontal loop, as the paper does.

Per segment, both sets also give :class:`SegmentSignature`: which segments an incident at position j
changes and in which direction (``fixed``, the segments wholly on its affected side) and how its own
segment joins in (``own``: in proportion to the share f of that segment on the affected side, f ∈ [0, 1],
unknown). A loss at j lowers the friction of every segment above it by the same relative amount
ρ = f_i((1 − ε)q)/f_i(q) − 1 (f_i the segment's friction characteristic, ε the lost fraction of the
flow), and of its own segment by f·ρ; a washout the segments below it and f·ρ of its own; a pack-off
raises its own segment only, by the extra pressure loss over the segment's H0 friction. A washout
also lowers the drillstring friction θ_d by the share s/L_d of the string below the leak (at distance s
from the bit) — measured across p_p − p_d, whose friction is ten times a segment's, this places a
washout more sharply than the segments do, so it enters the washout's signature too. The size
ε (or the pack-off's pressure) is known from Θ_D by the time the position is asked, so the localization
rule (:func:`drilldiag.detection.isolation.isolate_segments`) compares positions at that size.
The paper's set: Υ_I of eq. 22 as ``fixed``, ``own`` zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from drilldiag.vocabulary import INCIDENT_TYPES, LOCALIZED_TYPES
from drilldiag.well import WellConfig

#: eq. 17, columns lost circulation, washout, gas influx, bit plugging, pack-off; rows θ_d, θ_b, θ_a, Δq.
PAPER_UPSILON_D = np.array(
    [
        [0, -1, 0, 0, 0],
        [0, -1, 0, 1, 0],
        [-1, -1, 1, 0, 1],
        [-1, 0, 1, 0, 0],
    ],
    dtype=float,
)
#: eq. 18 with the print's slip mended (θ_a, not θ_d, in the text): relative changes of θ_d, θ_b, θ_a
#: taken as equal and the flow change 1000 times larger in the paper's units. In drilldiag's common scale
#: (relative friction change, Δq / q_p) the four coordinates are already comparable, so K_D = I here.
PAPER_K_D = np.diag([1.0, 1.0, 1.0, 1.0])


def paper_upsilon_i(incident: str, n_annulus: int) -> np.ndarray:
    """Υ_I of eq. 22 for loss (22a left), washout (22a right) and pack-off (22b); columns are positions."""
    n = n_annulus
    if incident == "lost_circulation":
        return -np.tril(np.ones((n, n)))
    if incident == "washout":
        return np.eye(n) - np.triu(np.ones((n, n)), 1)
    if incident == "pack_off":
        return np.eye(n)
    raise ValueError(f"no localization signature for {incident!r}")


@dataclass(frozen=True)
class FrictionShares:
    """H0 friction split along the annulus, needed to weight a flow split (from the calibration)."""

    theta_a_segments: tuple[float, ...]
    friction_exponent: float = 2.0

    @property
    def shares(self) -> np.ndarray:
        seg = np.clip(np.asarray(self.theta_a_segments, dtype=float), 1e-12, None)
        return seg / seg.sum()


@dataclass(frozen=True)
class SegmentSignature:
    """How an incident at position j changes the segment frictions θ_a,1..θ_a,N (eq. 22), relative to
    each segment's H0 value, per unit of the incident's per-segment size (module docstring).

    Column j of ``fixed`` (N, N) holds the change of the segments wholly on the incident's affected side
    (±1, 0 elsewhere); column j of ``own`` the change of segment j itself when all of it lies on that
    side; with a share f ∈ [0, 1] of it there, the change is ``fixed[:, j] + f · own[:, j]``. The
    ``drillstring_*`` pair (washout only, None for the others) is θ_d's change at the same f.
    """

    fixed: np.ndarray
    own: np.ndarray
    #: (N,) each: the same for θ_d (relative), with the incident at position j: fixed + f · own.
    drillstring_fixed: np.ndarray | None = None
    drillstring_own: np.ndarray | None = None

    def direction(self, position: int, share: float) -> np.ndarray:
        """The change for an incident at ``position`` (1-based) with ``share`` of its segment affected."""
        return self.fixed[:, position - 1] + share * self.own[:, position - 1]


@dataclass(frozen=True)
class Signatures:
    """Signature directions in the common scale (relative friction changes, Δq / q_p).

    ``detection[type]`` is a (n_pos, 4) array: one Θ_D direction per candidate position (one row for
    types without a position). ``localization[type]`` is (N, N): column j is the Θ_I direction for an
    incident at position j+1 (rows θ_a,1..θ_a,N), for the localized types only, mid-segment (the
    direction eq. 21 compares); ``segments[type]`` the same with the share of the own segment left open
    (:class:`SegmentSignature`, what the likelihood rule compares).
    """

    name: str
    detection: dict[str, np.ndarray]
    localization: dict[str, np.ndarray]
    segments: dict[str, SegmentSignature] = field(default_factory=dict)

    def positions(self, incident: str) -> int:
        return self.detection[incident].shape[0]


def physics_signatures(well: WellConfig, shares: FrictionShares) -> Signatures:
    """Signatures from a flow split (see the module docstring), for incidents mid-segment."""
    # Without annulus sensors the annulus is one stretch with no position (shares must then be (1,)).
    bounds = well.segment_bounds_m or ((0.0, well.annulus.length_m),)
    n = len(bounds)
    e = shares.friction_exponent
    w = shares.shares
    mid = np.array([(a + b) / 2 for a, b in bounds])
    fraction_above_mid = 0.5  # the loss or leak point sits mid-segment: half the segment on each side
    # Loss at j: flow reduced from the loss point to the choke.
    w_above = np.array([w[j + 1 :].sum() + fraction_above_mid * w[j] for j in range(n)])
    # Washout at j: flow reduced between the bit and the re-entry point.
    w_below = np.array([w[:j].sum() + (1 - fraction_above_mid) * w[j] for j in range(n)])
    s_over_l = np.clip(mid / well.drillstring.length_m, 0.0, 1.0)

    detection = {
        "lost_circulation": np.column_stack([np.zeros(n), np.zeros(n), -e * w_above, -np.ones(n)]),
        "washout": np.column_stack([-e * s_over_l, -e * np.ones(n), -e * w_below, np.zeros(n)]),
        "gas_influx": np.array([[0.0, 0.0, 1.0, 1.0]]),
        "bit_plugging": np.array([[0.0, 1.0, 0.0, 0.0]]),
        "pack_off": np.array([[0.0, 0.0, 1.0, 0.0]]),
    }
    # Per-segment relative changes for Θ_I (each θ_a,i relative to its own H0 value).
    loss = np.zeros((n, n))
    washout = np.zeros((n, n))
    for j in range(n):
        loss[j + 1 :, j] = -e
        loss[j, j] = -e * fraction_above_mid
        washout[:j, j] = -e
        washout[j, j] = -e * (1 - fraction_above_mid)
    localization = {"lost_circulation": loss, "washout": washout, "pack_off": np.eye(n)}
    return Signatures(
        "physics", detection, localization, flow_split_segments(bounds, well.drillstring.length_m)
    )


def flow_split_segments(
    bounds: tuple[tuple[float, float], ...], drillstring_m: float
) -> dict[str, SegmentSignature]:
    """Per-segment signatures from a flow split (module docstring): a loss lowers the segments above
    it, a washout those below it, each with the affected share of its own segment, and θ_d by the
    share of the string below the leak; a pack-off raises its own segment. ``bounds``: each segment's
    (start, end) distance from the bit."""
    n = len(bounds)
    below = np.triu(np.ones((n, n)), 1)  # [i, j] = 1 for segment i below position j
    lo, hi = np.array(bounds, dtype=float).T
    washout = SegmentSignature(-below, -np.eye(n), -lo / drillstring_m, -(hi - lo) / drillstring_m)
    return {
        "lost_circulation": SegmentSignature(-below.T, -np.eye(n)),
        "washout": washout,
        "pack_off": SegmentSignature(np.eye(n), np.zeros((n, n))),
    }


def paper_signatures(n_annulus: int) -> Signatures:
    """Eq. 16-18 and 22 as printed (K_D as in :data:`PAPER_K_D`, K_I = I)."""
    detection = {t: (PAPER_K_D @ PAPER_UPSILON_D[:, i])[None, :] for i, t in enumerate(INCIDENT_TYPES)}
    localization = {t: paper_upsilon_i(t, n_annulus) for t in LOCALIZED_TYPES}
    zero = np.zeros((n_annulus, n_annulus))
    segments = {t: SegmentSignature(d, zero) for t, d in localization.items()}
    return Signatures("paper", detection, localization, segments)


def true_over_calibrated(nominal: Sequence[float], calibrated: Sequence[float]) -> np.ndarray:
    """Per annulus segment, its true H0 friction over its calibrated θ̄_i, for a flow split's prediction.

    θ̄_i holds the zero offsets of the segment's two transmitters, which a calibration at one flow cannot
    tell from friction (:mod:`drilldiag.pipeline.reference`); on a segment of 0.1-0.4 bar, offsets of
    ±0.02 bar are 7-30 % of it. A flow split changes the segment's *true* friction by ρ, so the residual,
    taken relative to θ̄_i, moves by ρ · θ_true,i / θ̄_i. The annulus total between p_a1 and p_c carries
    only the offsets of those two (2-4 % of it), so θ_true,i is read as the geometry's share of the
    calibrated total: (nominal_i / Σ nominal) · Σ θ̄ / θ̄_i (docs/method.md "Localization: where the
    evidence went"). ``nominal``: each segment's friction from the well's geometry (same units).
    """
    nominal_ = np.asarray(nominal, dtype=float)
    calibrated_ = np.asarray(calibrated, dtype=float)
    return nominal_ / nominal_.sum() * calibrated_.sum() / calibrated_
