"""Isolation rules (eq. 19 and the likelihood rule) and the signature tables (eq. 17, 22)."""

import numpy as np
import pytest

from drilldiag.detection import isolation, signatures
from drilldiag.well import load_well

WELL = load_well()


def _candidates():
    shares = signatures.FrictionShares((0.2, 0.15, 0.2, 0.3))
    sig = signatures.physics_signatures(WELL, shares)
    out = []
    for kind, rows in sig.detection.items():
        for r, d in enumerate(rows):
            out.append(isolation.Candidate(kind, r + 1 if rows.shape[0] > 1 else None, d))
    return sig, out


def test_paper_tables_match_eq_17_and_22():
    sig = signatures.paper_signatures(4)
    assert sig.detection["lost_circulation"].tolist() == [[0, 0, -1, -1]]
    assert sig.detection["washout"].tolist() == [[-1, -1, -1, 0]]
    assert sig.detection["gas_influx"].tolist() == [[0, 0, 1, 1]]
    assert sig.detection["bit_plugging"].tolist() == [[0, 1, 0, 0]]
    assert sig.detection["pack_off"].tolist() == [[0, 0, 1, 0]]
    # Eq. 22a: loss at j lowers θ_a,i for i >= j; washout: +1 at j, -1 below (rows i < j read columns).
    loss = sig.localization["lost_circulation"]
    assert loss[:, 1].tolist() == [0, -1, -1, -1]
    washout = sig.localization["washout"]
    assert washout[:, 2].tolist() == [-1, -1, 1, 0]
    assert np.array_equal(sig.localization["pack_off"], np.eye(4))


def test_physics_signatures_follow_a_flow_split():
    sig, _ = _candidates()
    loss = sig.localization["lost_circulation"]
    washout = sig.localization["washout"]
    # A loss at position 2 leaves the segment below it untouched and lowers every segment above.
    assert loss[0, 1] == 0 and loss[1, 1] < 0 and np.all(loss[2:, 1] < 0)
    # A washout at position 3 lowers the segments below it and its own, never the ones above.
    assert np.all(washout[:2, 2] < 0) and washout[2, 2] < 0 and washout[3, 2] == 0
    # Washout: the bit carries the whole leak less, so θ_b falls by e·ε (e = 2).
    assert sig.detection["washout"][2][1] == pytest.approx(-2.0)


def test_paper_rule_picks_the_direction_of_a_clean_change():
    _, cands = _candidates()
    for c in cands:
        choice = isolation.isolate_paper(0.05 * c.direction, cands)
        # Directions that are positive multiples of each other cannot be told apart; all others can.
        winner = next(d for d in cands if d.incident == choice.incident and d.position == choice.position)
        cos = winner.direction @ c.direction / np.linalg.norm(winner.direction) / np.linalg.norm(c.direction)
        assert cos == pytest.approx(1.0, abs=1e-9) or choice.incident == c.incident


def test_likelihood_rule_recovers_type_and_magnitude_under_noise():
    rng = np.random.default_rng(3)
    _, cands = _candidates()
    p, m, nu = 4, 150, 5.0
    scale = np.diag([0.01, 0.01, 0.01, 0.01]) ** 2
    l_inv = np.linalg.cholesky(np.linalg.inv(scale))
    profile = np.ones((m, p))
    hits = 0
    for c in cands:
        v_true = 0.05
        noise = rng.standard_t(nu, size=(m, p)) * 0.01
        w = v_true * c.direction * profile + noise
        choice = isolation.isolate_likelihood(w, np.zeros(p), l_inv, nu, profile, cands)
        hits += choice.incident == c.incident
        if choice.incident == c.incident and choice.position == c.position:
            # v̂ has standard error ~ 0.01 / sqrt(m) / |d| per coordinate: within 5 of those.
            se = 0.01 / np.sqrt(m) / np.linalg.norm(c.direction)
            assert choice.magnitude == pytest.approx(v_true, abs=5 * se)
    assert hits == len(cands)


def test_likelihood_magnitude_is_the_t_mle_along_the_line():
    """Brute force: the IRLS v equals the grid maximiser of the t log-likelihood along d (v >= 0)."""
    rng = np.random.default_rng(7)
    p, m, nu = 3, 60, 4.0
    d = np.array([0.0, 1.0, -0.5])
    w = 0.3 * d + rng.standard_t(nu, size=(m, p))
    cand = [isolation.Candidate("x", None, d)]
    choice = isolation.isolate_likelihood(w, np.zeros(p), np.eye(p), nu, np.ones((m, p)), cand)
    grid = np.linspace(0, 1.5, 30001)
    ll = [-(nu + p) / 2 * np.log1p(np.sum((w - v * d) ** 2, axis=1) / nu).sum() for v in grid]
    assert choice.magnitude == pytest.approx(grid[int(np.argmax(ll))], abs=1e-4)


def test_step_profile_repeats_the_steady_gain():
    resp = np.array([[1.0, 1.0], [0.5, 0.4], [0.2, 0.1]])
    prof = isolation.step_profile(resp, 5)
    assert prof.shape == (5, 2)
    assert prof[-1].tolist() == [0.2, 0.1] and prof[0].tolist() == [1.0, 1.0]
