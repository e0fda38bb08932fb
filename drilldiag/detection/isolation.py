"""Which incident (eq. 16-19) and where (eq. 20-21): choosing among signature directions.

Both rules compare the change seen over the detector's best window [j*, k] with candidate directions
(a type, or a type at a position). Directions are given in the residual coordinates the detectors read
(see :mod:`drilldiag.pipeline.reference`).

* ``paper`` — eq. 19 / 21: the least-squares magnitude of the window's mean change along each unit
  direction, v_i = D_iᵀ(μ̂₁ − μ₀) / D_iᵀD_i; the largest wins. It ignores how noisy each coordinate is.
* ``likelihood`` — for each direction d, the multivariate-t log-likelihood of the *whitened* window,
  maximised over a non-negative magnitude v, with the mean the whitening filter turns a step v·d at j*
  into (the onset passes whole, later samples are scaled by the filter's step response); the best gain
  over v = 0 wins. It weighs coordinates by their noise (S) and down-weights outliers (ν), which matters
  because Δq̂ and the friction parameters have very different spreads.

Where (eq. 20-22) the likelihood rule compares positions at the size Θ_D already gave
(:func:`isolate_segments`): the mean change of Θ_I over the window since the onset, against what each
position's flow split (or pack-off) predicts at that size, with the share of its own segment unknown
(integrated over) and each coordinate's prediction known only to a relative model error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import logsumexp

from drilldiag.detection import line_fit

IRLS_ITERATIONS = 30


@dataclass(frozen=True)
class Candidate:
    """One hypothesis: an incident type (and position, 1-based, or None) with its direction."""

    incident: str
    position: int | None
    direction: np.ndarray


@dataclass(frozen=True)
class Choice:
    """The winning candidate, its score (rule-dependent), its magnitude along the direction, the
    runner-up's score (−inf when there is a single candidate), and every type by its best score, highest
    first (``ranked``: what an event's alternatives are ordered by)."""

    incident: str
    position: int | None
    score: float
    magnitude: float
    runner_up: float = -np.inf
    ranked: tuple[str, ...] = ()

    @property
    def margin(self) -> float:
        return self.score - self.runner_up


def isolate_paper(mean_change: np.ndarray, candidates: list[Candidate]) -> Choice:
    """Eq. 19 (and 21): argmax over unit directions D_i of D_iᵀ(μ̂₁ − μ₀) / D_iᵀD_i."""
    units = np.array([c.direction / np.linalg.norm(c.direction) for c in candidates])
    v = units @ mean_change / np.einsum("ij,ij->i", units, units)
    return _choice(candidates, v, v)


#: Shares f of the own segment on the incident's affected side that the segment rule integrates over
#: (0.05 apart).
SHARE_GRID = np.linspace(0.0, 1.0, 21)
#: Trapezoid weights of :data:`SHARE_GRID` for the mean over a uniform f on [0, 1] (they sum to 1).
SHARE_WEIGHTS = np.r_[0.5, np.ones(len(SHARE_GRID) - 2), 0.5] / (len(SHARE_GRID) - 1)


def isolate_segments(
    mean_change: np.ndarray,
    mean_cov: np.ndarray,
    fixed: np.ndarray,
    own: np.ndarray,
    size_sd: float,
    incident: str,
    model_sd: float = 0.0,
) -> Choice:
    """Which position explains the window's mean change of Θ_I, at the size Θ_D gave (eq. 20-22).

    ``fixed`` and ``own`` (N, C): column c is the mean change the incident at position c+1 makes at its
    estimated size (:class:`~drilldiag.detection.signatures.SegmentSignature` times the per-segment size,
    in residual coordinates): μ_c(f, s) = s·(fixed_c + f·own_c), with f ∈ [0, 1] the unknown share of
    the own segment on the affected side and s ≥ 0 a scale on the size with a Gaussian prior N(1, size_sd²)
    (the size is known from Θ_D only as well as the friction characteristic is). Each coordinate's
    predicted change is itself known only to a relative ``model_sd`` (how well the observer's segment
    estimates follow a flow split, independently per coordinate), so the mean is compared with the
    prediction under Σ = C + model_sd²·diag(μ²), C = ``mean_cov`` the H0 covariance of the window mean.
    Per share f and scale s the Gaussian log-likelihood gain over no change is

        gain(f, s) = s·μᵀΣ⁻¹m − ½ s²·μᵀΣ⁻¹μ − ½ mᵀ(Σ⁻¹ − C⁻¹)m − ½ log(|Σ|/|C|) − ½ (s − 1)² / size_sd²,

    μ = fixed_c + f·own_c (Σ = C, and the two middle terms vanish, with ``model_sd`` 0), maximised over
    s in closed form (the size is known to ``size_sd``, a nuisance). The share f is not known at all:
    each position scores its *marginal* likelihood over f, uniform on [0, 1] (the incident is equally
    likely anywhere in its segment), ``log ∫₀¹ exp(max_s gain(f, s)) df`` by the trapezoid rule on
    :data:`SHARE_GRID`. So the margin between two positions is the log Bayes factor of "somewhere in
    segment j" against "somewhere in segment k". A profile maximum over f instead ties two neighbours
    whenever the best share of either lies at the sensor between them (f = 1 of one is f = 0 of the
    other: the same point), however much of the likelihood lies inside one segment. With the size
    known, no change at all is evidence too: a washout just above the bit, or a loss just below the
    choke, changes no segment, and every other position predicts a change that is not there.
    ``magnitude`` is the most likely f.
    """
    mu = fixed.T[:, None, :] + SHARE_GRID[None, :, None] * own.T[:, None, :]  # (C, F, N)
    sigma = mean_cov + model_sd**2 * (mu[..., :, None] ** 2 * np.eye(len(mean_change)))  # (C, F, N, N)
    inv = np.linalg.inv(sigma)
    a = np.einsum("cfi,cfij,j->cf", mu, inv, mean_change)
    b = np.einsum("cfi,cfij,cfj->cf", mu, inv, mu)
    # What the model error costs the data's fit (0 without it): ½ mᵀ(C⁻¹ − Σ⁻¹)m − ½ log(|Σ|/|C|).
    quad = np.einsum("i,cfij,j->cf", mean_change, inv, mean_change)
    quad0 = mean_change @ np.linalg.solve(mean_cov, mean_change)
    logdet = np.linalg.slogdet(sigma)[1] - np.linalg.slogdet(mean_cov)[1]
    prior = 1.0 / size_sd**2
    scale = np.maximum((a + prior) / (b + prior), 0.0)
    gain = (
        scale * a
        - 0.5 * scale**2 * b
        - 0.5 * prior * (scale - 1.0) ** 2
        + 0.5 * (quad0 - quad)
        - 0.5 * logdet
    )
    best = np.argmax(gain, axis=1)
    score = logsumexp(gain + np.log(SHARE_WEIGHTS), axis=1)
    candidates = [Candidate(incident, c + 1, fixed[:, c]) for c in range(fixed.shape[1])]
    return _choice(candidates, score, SHARE_GRID[best])


def step_profile(step_response: np.ndarray, length: int) -> np.ndarray:
    """(length, p): what the whitening filter makes of a unit step starting at the window's first sample.

    ``step_response`` is (m, p): row r is the filter's output r samples after a unit step onset; rows past
    the end repeat the last (the steady gain 1 − Σaᵢ).
    """
    rows = np.minimum(np.arange(length), len(step_response) - 1)
    return step_response[rows]


def isolate_likelihood(
    whitened: np.ndarray,
    mu0: np.ndarray,
    scale_inv_chol: np.ndarray,
    nu: float,
    profile: np.ndarray,
    candidates: list[Candidate],
) -> Choice:
    """Best t log-likelihood gain along each direction, magnitude v ≥ 0 (see the module docstring).

    whitened: (m, p) whitened residuals of the window; profile: (m, p) step profile (:func:`step_profile`);
    scale_inv_chol: L with S⁻¹ = L Lᵀ. The 1-D maximisation in v is iteratively reweighted least squares,
    the EM update for a t location along a line (monotone in the likelihood), run for all candidates at
    once: with yᵢ and sᵢ the S-whitened sample and step, |yᵢ − v sᵢ|² = yᵢ·yᵢ − 2v sᵢ·yᵢ + v² sᵢ·sᵢ
    (compiled: :func:`drilldiag.detection.line_fit.t_line_fits`).
    """
    directions = np.array([c.direction for c in candidates], dtype=float)  # (C, p)
    gain, v = line_fit.t_line_fits(
        *(np.ascontiguousarray(a, dtype=float) for a in (whitened, mu0, scale_inv_chol)),
        float(nu),
        np.ascontiguousarray(profile, dtype=float),
        directions,
        IRLS_ITERATIONS,
    )
    return _choice(candidates, gain, v)


def _choice(candidates: list[Candidate], score: np.ndarray, magnitude: np.ndarray) -> Choice:
    order = np.argsort(score)[::-1]
    best = candidates[order[0]]
    runner_up = float(score[order[1]]) if len(order) > 1 else -np.inf
    ranked = tuple(dict.fromkeys(candidates[i].incident for i in order))
    return Choice(
        best.incident, best.position, float(score[order[0]]), float(magnitude[order[0]]), runner_up, ranked
    )
