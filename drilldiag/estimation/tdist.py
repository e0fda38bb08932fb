"""Maximum-likelihood fit of a multivariate t-distribution (μ, S, ν) by ECME (Liu & Rubin 1995).

The paper models the whitened parameter estimates Θ under H0 as multivariate t with location μ₀,
scale matrix S and ν degrees of freedom; eq. 14 needs all three. Neither scipy nor statsmodels fits
this law, so it is done here:

- E-step: dᵢ = (xᵢ−μ)ᵀS⁻¹(xᵢ−μ), wᵢ = (ν+p)/(ν+dᵢ).
- CM-1: μ = Σwᵢxᵢ/Σwᵢ, S = (1/n)Σwᵢ(xᵢ−μ)(xᵢ−μ)ᵀ.
- CM-2 (the "E" of ECME): ν maximises the *observed* log-likelihood with μ, S fixed, a 1-D root of the
  ν score, bounded to ``nu_bounds``.

Iteration stops on the change of the parameters, not of the log-likelihood: the likelihood is so flat
in ν that a likelihood-based stop leaves ν visibly off. For Gaussian data the ν score stays positive,
ν sits at its upper bound and μ, S approach the sample mean and the ML covariance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, special

from drilldiag.errors import CalibrationError


@dataclass(frozen=True)
class MultivariateT:
    """A fitted multivariate t-distribution: location ``mu`` (p,), scale matrix ``S`` (p, p), ``nu``."""

    mu: np.ndarray
    S: np.ndarray
    nu: float
    n_iter: int
    converged: bool
    log_likelihood: float

    def mahalanobis(self, x: np.ndarray) -> np.ndarray:
        """(x−μ)ᵀS⁻¹(x−μ) for each row of x (n, p) → (n,)."""
        return _mahalanobis(np.atleast_2d(np.asarray(x, dtype=float)), self.mu, _cholesky(self.S))

    def logpdf(self, x: np.ndarray) -> np.ndarray:
        """Log density of each row of x (n, p) → (n,)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        chol = _cholesky(self.S)
        return _logpdf(_mahalanobis(x, self.mu, chol), self.nu, len(self.mu), _log_det(chol))


def fit_multivariate_t(
    x: np.ndarray,
    *,
    nu_bounds: tuple[float, float] = (1.0, 1000.0),
    tol: float = 1e-9,
    max_iter: int = 2000,
) -> MultivariateT:
    """Fit (μ, S, ν) to the rows of x (n, p) by maximum likelihood (ECME).

    ``tol`` bounds the relative change per iteration of μ (in units of the scale), of S (Frobenius,
    relative) and of ln ν. Raises CalibrationError for fewer than p+1 rows, non-finite values or
    data that do not span p dimensions.
    """
    x = _checked(x)
    n, p = x.shape
    lo, hi = float(nu_bounds[0]), float(nu_bounds[1])
    if not 0 < lo < hi:
        raise CalibrationError(f"nu_bounds must satisfy 0 < lower < upper, got {nu_bounds}")
    mu = x.mean(axis=0)
    S = np.cov(x, rowvar=False, bias=True).reshape(p, p)
    nu = min(max(10.0, lo), hi)
    converged = False
    n_iter = 0
    for n_iter in range(1, max_iter + 1):  # noqa: B007 (n_iter is reported)
        d = _mahalanobis(x, mu, _cholesky(S))
        w = (nu + p) / (nu + d)
        mu_new = w @ x / w.sum()
        r = x - mu_new
        S_new = (r * w[:, None]).T @ r / n
        nu_new = _maximise_nu(_mahalanobis(x, mu_new, _cholesky(S_new)), p, lo, hi)
        scale = np.sqrt(np.diag(S_new))
        change = max(
            float(np.max(np.abs(mu_new - mu) / scale)),
            float(np.linalg.norm(S_new - S) / np.linalg.norm(S_new)),
            abs(np.log(nu_new / nu)),
        )
        mu, S, nu = mu_new, S_new, nu_new
        if change < tol:
            converged = True
            break
    chol = _cholesky(S)
    ll = float(np.sum(_logpdf(_mahalanobis(x, mu, chol), nu, p, _log_det(chol))))
    return MultivariateT(mu=mu, S=S, nu=float(nu), n_iter=n_iter, converged=converged, log_likelihood=ll)


def nu_score(d: np.ndarray, nu: float, p: int) -> float:
    """∂/∂ν of the observed t log-likelihood at fixed μ, S, given the Mahalanobis distances d."""
    n = len(d)
    return float(
        0.5 * n * (special.digamma((nu + p) / 2) - special.digamma(nu / 2) - p / nu)
        - 0.5 * np.sum(np.log1p(d / nu))
        + 0.5 * (nu + p) * np.sum(d / (nu * (nu + d)))
    )


def _maximise_nu(d: np.ndarray, p: int, lo: float, hi: float) -> float:
    """CM-2: the ν in [lo, hi] maximising the observed likelihood (root of the score in ln ν)."""
    score_lo, score_hi = nu_score(d, lo, p), nu_score(d, hi, p)
    if score_hi >= 0:
        return hi
    if score_lo <= 0:
        return lo
    root = optimize.brentq(lambda t: nu_score(d, np.exp(t), p), np.log(lo), np.log(hi), xtol=1e-13)
    return float(np.exp(root))


def _checked(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 2:
        raise CalibrationError(f"t-fit: expected an (n, p) array of samples, got shape {x.shape}")
    n, p = x.shape
    if n < p + 1:
        raise CalibrationError(f"t-fit: {n} samples of {p} channels; need at least {p + 1}")
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        raise CalibrationError(
            f"t-fit: {int(bad.sum())} rows contain NaN or infinite values "
            f"(first at row {int(np.argmax(bad))})"
        )
    cov = np.cov(x, rowvar=False, bias=True).reshape(p, p)
    eig = np.linalg.eigvalsh(cov)
    if eig[0] <= 1e-12 * max(eig[-1], np.finfo(float).tiny):
        raise CalibrationError(
            "t-fit: the samples do not span all channels (singular covariance); "
            "a channel is constant or a linear combination of others"
        )
    return x


def _cholesky(S: np.ndarray) -> np.ndarray:
    try:
        return linalg.cholesky(S, lower=True)
    except linalg.LinAlgError as exc:
        raise CalibrationError("t-fit: scale matrix S became singular") from exc


def _mahalanobis(x: np.ndarray, mu: np.ndarray, chol: np.ndarray) -> np.ndarray:
    # np.linalg.inv of the small factor: scipy's solve_triangular costs milliseconds here (BLAS threads).
    chol_inv = np.linalg.inv(chol)
    z = (x - mu) @ chol_inv.T
    return np.einsum("ni,ni->n", z, z)


def _log_det(chol: np.ndarray) -> float:
    return float(2.0 * np.sum(np.log(np.diag(chol))))


def _logpdf(d: np.ndarray, nu: float, p: int, log_det: float) -> np.ndarray:
    return (
        special.gammaln((nu + p) / 2)
        - special.gammaln(nu / 2)
        - 0.5 * p * np.log(nu * np.pi)
        - 0.5 * log_det
        - 0.5 * (nu + p) * np.log1p(d / nu)
    )
