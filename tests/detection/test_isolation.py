"""Isolation rules (eq. 19 and the likelihood rule) and the signature tables (eq. 17, 22)."""

import numpy as np
import pytest
from scipy import integrate, stats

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


# ------------------------------------------------------------------ positions at the size Θ_D gives
BOUNDS = WELL.segment_bounds_m  # (2, 350), (350, 600), (600, 900), (900, 1400)


def _segment_friction(q_by_length, exponents):
    """Friction of each segment of a uniform annulus as ∫ q(x)^e dx over the segment (per unit length
    and coefficient): the flow split's truth, with a per-segment exponent."""
    return np.array([np.mean(q**e) for q, e in zip(q_by_length, exponents, strict=True)])


@pytest.mark.parametrize("exponents", [(1.75, 1.8, 1.85, 1.9), (1.9, 1.75, 1.9, 1.75)])
@pytest.mark.parametrize(("kind", "distance_m"), [("lost_circulation", 480.0), ("lost_circulation", 1200.0),
                                                  ("washout", 100.0), ("washout", 760.0)])  # fmt: skip
def test_segment_signatures_are_the_flow_split_under_power_law_friction(kind, distance_m, exponents):
    """Closed form: with friction ∝ q^e per segment (e 1.75-1.9), a loss (washout) of a fraction ε of
    the flow at distance x changes segment i by (∫ over the segment of ((1 − ε·[x above/below]) q)^e)
    / (∫ q^e) − 1, which the signature gives as ρ_i · (fixed + f · own) with ρ_i = 1 − (1 − ε)^e_i and
    f the share of the incident's segment on its affected side."""
    eps, q = 0.2, 1300.0
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)[kind]
    reduced = []
    for lo, hi in BOUNDS:
        x = np.linspace(lo, hi, 200001)
        affected = x > distance_m if kind == "lost_circulation" else x < distance_m
        reduced.append(np.where(affected, (1 - eps) * q, q))
    truth = _segment_friction(reduced, exponents) / _segment_friction([np.full(3, q)] * 4, exponents) - 1
    j = 1 + int(np.searchsorted([b[0] for b in BOUNDS], distance_m, side="right")) - 1
    lo, hi = BOUNDS[j - 1]
    share = (hi - distance_m) / (hi - lo) if kind == "lost_circulation" else (distance_m - lo) / (hi - lo)
    rho = 1 - (1 - eps) ** np.array(exponents)
    assert rho * sig.direction(j, share) == pytest.approx(truth, abs=1e-4)
    if kind == "washout":
        # θ_d: the string below the leak (distance x of L_d) carries the leak less.
        d = sig.drillstring_fixed[j - 1] + share * sig.drillstring_own[j - 1]
        assert d == pytest.approx(-distance_m / WELL.drillstring.length_m, rel=1e-12)


def _brute_force_segments(m, cov, fixed, own, size_sd, model_sd=0.0):
    """Per position: log ∫₀¹ max_s exp(gain(f, s)) df, the gain from scipy's multivariate normal, the
    maximum over s on a grid 0.0005 apart, the integral over f by the trapezoid rule on a grid four
    times finer than the rule's (so both grids' error, not only the rule's algebra, is tested)."""
    scales = np.linspace(0.0, 2.0, 4001)
    shares = np.linspace(0.0, 1.0, 81)
    h0 = stats.multivariate_normal(np.zeros(len(m)), cov).logpdf(m)
    out = []
    for c in range(fixed.shape[1]):
        gains = []
        for f in shares:
            mu = fixed[:, c] + f * own[:, c]
            sigma = cov + model_sd**2 * np.diag(mu**2)
            fit = stats.multivariate_normal(np.zeros(len(m)), sigma).logpdf(m - scales[:, None] * mu)
            gains.append(np.max(fit - h0 - (scales - 1) ** 2 / 2 / size_sd**2))
        top = max(gains)
        out.append(top + np.log(integrate.trapezoid(np.exp(np.array(gains) - top), shares)))
    return np.array(out)


def test_segment_rule_is_the_marginal_likelihood_over_the_share_at_the_best_size():
    """Brute force: per position the closed-form s and the share grid give the log of the mean over a
    uniform share f of the best (over s) Gaussian log-likelihood gain with the size prior N(1, sd²);
    the margin is best − next (a log Bayes factor between segments)."""
    rng = np.random.default_rng(5)
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)["washout"]
    fixed = np.vstack([sig.drillstring_fixed, sig.fixed]) * 0.1
    own = np.vstack([sig.drillstring_own, sig.own]) * 0.1
    a = rng.standard_normal((5, 5))
    cov = (a @ a.T + 5 * np.eye(5)) * 1e-4
    m = 1.1 * (fixed[:, 2] + 0.3 * own[:, 2]) + rng.multivariate_normal(np.zeros(5), cov)
    choice = isolation.isolate_segments(m, cov, fixed, own, 0.05, "washout")
    gains = _brute_force_segments(m, cov, fixed, own, 0.05)
    order = np.argsort(gains)[::-1]
    assert choice.position == 1 + order[0]
    # s is exact in closed form; the tolerance is the two share grids' trapezoid error on this case.
    assert choice.score == pytest.approx(gains[order[0]], abs=0.05)
    assert choice.margin == pytest.approx(gains[order[0]] - gains[order[1]], abs=0.05)


def test_a_loss_inside_a_segment_near_its_sensor_is_placed_where_the_profile_abstained():
    """A loss 30 % of its segment's length above the sensor below it (f = 0.7 of segment 2 above the
    loss), noise-free mean, a wholly affected segment's change 12 standard deviations, 10 % model
    error: the best share of the segment below (f = 0, "at the sensor") is the same point as f = 1 of
    segment 2, and a profile maximum over f led by 2.6 nats, under the margin (the rule before); the
    marginal likelihood weighs how much of each segment fits and places the loss by 3.5."""
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)["lost_circulation"]
    fixed, own = sig.fixed * 0.12, sig.own * 0.12
    cov = np.eye(4) * 0.01**2
    m = fixed[:, 1] + 0.7 * own[:, 1]
    choice = isolation.isolate_segments(m, cov, fixed, own, 0.05, "lost_circulation", 0.1)
    assert choice.position == 2
    assert choice.margin >= 3.0
    assert choice.magnitude == pytest.approx(0.7, abs=1e-9)  # the most likely share


def test_with_a_model_error_the_rule_is_the_gaussian_likelihood_with_the_predictions_own_spread():
    """Brute force (scipy's multivariate normal): with ``model_sd`` each coordinate's prediction carries
    a relative spread, Σ = C + model_sd²·diag(μ²), and the gain is log N(m; sμ, Σ) − log N(m; 0, C)
    less the size prior, maximised over s and averaged over f."""
    rng = np.random.default_rng(6)
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)["lost_circulation"]
    fixed, own = sig.fixed * 0.1, sig.own * 0.1
    a = rng.standard_normal((4, 4))
    cov = (a @ a.T + 5 * np.eye(4)) * 1e-4
    m = fixed[:, 1] + 0.4 * own[:, 1] + rng.multivariate_normal(np.zeros(4), cov)
    choice = isolation.isolate_segments(m, cov, fixed, own, 0.05, "lost_circulation", 0.1)
    gains = _brute_force_segments(m, cov, fixed, own, 0.05, 0.1)
    order = np.argsort(gains)[::-1]
    assert choice.position == 1 + order[0]
    assert choice.score == pytest.approx(gains[order[0]], abs=0.05)
    assert choice.margin == pytest.approx(gains[order[0]] - gains[order[1]], abs=0.05)


def test_with_a_model_error_segments_off_their_prediction_rarely_place_a_loss_wrongly():
    """Monte Carlo, 400 losses at random positions and shares: each segment's change off its flow-split
    prediction by a factor N(1, 0.2²) — twice the spread measured on simulations (docs/method.md) —
    with noise that puts a fully affected segment's change 4-40 standard deviations out (bit to
    choke, as on the flow loop after a minute of a 250 L/min loss). Without the model error the
    likelihood is overconfident and places about 6 % in a wrong segment by 3 nats or more (binomial
    sd 1.2 %); with ``model_sd`` 0.1 at most 1 % (expected 0.25-0.5 %), at a cost of under 15 % of the
    right placements."""
    rng = np.random.default_rng(12)
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)["lost_circulation"]
    fixed, own = sig.fixed * 0.1, sig.own * 0.1
    sd = 0.1 / np.array([4.0, 8.0, 18.0, 40.0])
    cov = np.diag(sd**2)
    wrong, right, trials = {0.0: 0, 0.1: 0}, {0.0: 0, 0.1: 0}, 400
    for _ in range(trials):
        true = int(rng.integers(1, 5))
        mu = fixed[:, true - 1] + rng.uniform(0.1, 0.9) * own[:, true - 1]
        m = mu * rng.normal(1.0, 0.2, 4) + rng.normal(0, sd)
        for model_sd in wrong:
            choice = isolation.isolate_segments(m, cov, fixed, own, 0.05, "lost_circulation", model_sd)
            wrong[model_sd] += choice.position != true and choice.margin >= 3.0
            right[model_sd] += choice.position == true and choice.margin >= 3.0
    assert wrong[0.0] >= 0.03 * trials
    assert wrong[0.1] <= 0.01 * trials
    assert right[0.1] >= 0.85 * right[0.0]


@pytest.mark.parametrize("kind", ["lost_circulation", "washout"])
def test_with_the_size_known_a_change_that_is_absent_places_the_incident(kind):
    """A loss just below the choke or a washout just above the bit changes no segment; with the size
    from Θ_D every other position predicts a change that is not there, so the rule places it (the
    free-magnitude window-mean rule it replaced scored every position 0 there)."""
    rng = np.random.default_rng(11)
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)[kind]
    size, sd = 0.12, 0.02
    fixed, own = sig.fixed * size, sig.own * size
    cov = np.eye(4) * sd**2
    end = 4 if kind == "lost_circulation" else 1
    placed = 0
    for _ in range(200):
        m = fixed[:, end - 1] + 0.05 * own[:, end - 1] + rng.normal(0, sd, 4)
        choice = isolation.isolate_segments(m, cov, fixed, own, 0.05, kind)
        placed += choice.position == end and choice.margin >= 3.0
        assert choice.position == end or choice.margin < 3.0  # never placed elsewhere with confidence
    assert placed >= 190


def test_a_segments_true_friction_is_the_geometrys_share_of_the_calibrated_total():
    """Closed form: calibrated θ̄_i = true_i + b_i − b_(i+1) (each transmitter's zero offset b, p_c's
    last), so the offsets cancel in the annulus total except p_a1's and p_c's; the ratio the rule reads
    is then true_i / θ̄_i up to that total's relative offset, and exactly so when p_a1 and p_c carry none.
    """
    true = np.array([0.20, 0.14, 0.17, 0.28])  # bar: the flow loop's segments at 1000 L/min
    offsets = np.array([0.0, 0.03, -0.02, 0.025, 0.0])  # p_a1..p_a4, p_c
    calibrated = true + offsets[:-1] - offsets[1:]
    got = signatures.true_over_calibrated(true * 7.0, calibrated)  # the geometry's units do not matter
    assert got == pytest.approx(true / calibrated, rel=1e-12)
    assert abs(calibrated[1] / true[1] - 1) > 0.3  # what the old prediction was off by on segment 2


@pytest.mark.parametrize("factor", [1e-3, -0.5, 40.0])
def test_the_segment_rule_does_not_depend_on_the_scale_of_a_coordinate(factor):
    """A segment's residual is its change over θ̄_i, and the prediction carries true_over_calibrated ∝
    1/θ̄_i, so a θ̄_i near zero (transmitter offsets the size of the segment's friction) or below it
    rescales that coordinate's data, noise and prediction alike. The Gaussian gain is invariant under
    any nonzero rescaling D of the coordinates (m → Dm, μ → Dμ, C → DCD, so Σ → DΣD with the
    relative model error, and |Σ|/|C| is unchanged): scores and margin stay the same to rounding."""
    sig = signatures.flow_split_segments(BOUNDS, WELL.drillstring.length_m)["lost_circulation"]
    fixed, own = sig.fixed * 0.1, sig.own * 0.1
    # Neighbouring segments share a transmitter, so their noise is anticorrelated.
    cov = (np.diag([2.0, 3.0, 2.5, 1.5]) - 0.6 * (np.eye(4, k=1) + np.eye(4, k=-1))) * 1e-4
    noise = np.random.default_rng(7).multivariate_normal(np.zeros(4), cov)
    m = fixed[:, 2] + 0.6 * own[:, 2] + noise
    d = np.array([1.0, factor, 1.0, 1.0])
    base = isolation.isolate_segments(m, cov, fixed, own, 0.05, "lost_circulation", 0.1)
    scaled = isolation.isolate_segments(
        d * m, cov * np.outer(d, d), fixed * d[:, None], own * d[:, None], 0.05, "lost_circulation", 0.1
    )
    assert scaled.position == base.position
    assert scaled.score == pytest.approx(base.score, abs=1e-6)
    assert scaled.margin == pytest.approx(base.margin, abs=1e-6)
