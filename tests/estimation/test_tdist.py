"""ECME multivariate-t fit: known truths, an independent ML oracle, and properties of the MLE."""

import numpy as np
import pytest
from scipy import optimize, stats

from drilldiag.errors import CalibrationError
from drilldiag.estimation.tdist import fit_multivariate_t, nu_score


def _truth(p: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    a = rng.normal(size=(p, p))
    return rng.normal(size=p), a @ a.T / p + np.eye(p)


@pytest.mark.parametrize("p", [4, 8])
@pytest.mark.parametrize("nu, nu_rel_tol", [(3, 0.15), (5, 0.15), (10, 0.35)])
def test_recovers_known_parameters(p, nu, nu_rel_tol):
    # Tolerances: μ and S within 4.5 asymptotic standard errors, elementwise. For a t law the Fisher
    # information of μ is (ν+p)/(ν+p+2)·S⁻¹ per sample, so SE(μ_c) = sqrt(S_cc·c/n), c = (ν+p+2)/(ν+p);
    # for S we use the Wishart-like sqrt((S_ii S_jj + S_ij²)·c/n). Over 8 seeds per case the largest
    # z was 3.6 (of up to 64 elements). ν: the relative spread of ν̂ over 8 seeds was 2.3-3.5 % at
    # ν = 3, 5 and 6.5-8 % at ν = 10; the tolerances are about 4 of those standard deviations.
    rng = np.random.default_rng(1000 + 10 * p + nu)
    mu, S = _truth(p, rng)
    n = 5000
    x = stats.multivariate_t(mu, S, df=nu).rvs(n, random_state=rng)
    fit = fit_multivariate_t(x)
    assert fit.converged
    c = (nu + p + 2) / (nu + p)
    assert np.all(np.abs(fit.mu - mu) <= 4.5 * np.sqrt(np.diag(S) * c / n))
    se_S = np.sqrt((np.outer(np.diag(S), np.diag(S)) + S**2) * c / n)
    assert np.all(np.abs(fit.S - S) <= 4.5 * se_S)
    assert abs(fit.nu / nu - 1) <= nu_rel_tol


def _bfgs_oracle(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """ML by BFGS directly on scipy's logpdf over (μ, Cholesky of S with log diagonal, ln ν)."""
    p = x.shape[1]
    tril = np.tril_indices(p)
    diag = tril[0] == tril[1]

    def unpack(theta):
        mu = theta[:p]
        lower = np.zeros((p, p))
        vals = theta[p:-1].copy()
        vals[diag] = np.exp(vals[diag])
        lower[tril] = vals
        return mu, lower @ lower.T, np.exp(theta[-1])

    def nll(theta):
        mu, S, nu = unpack(theta)
        return -np.mean(stats.multivariate_t(mu, S, df=nu).logpdf(x))

    chol0 = np.linalg.cholesky(np.cov(x, rowvar=False))
    start = chol0[tril].copy()
    start[diag] = np.log(start[diag])
    theta0 = np.concatenate((x.mean(axis=0), start, [np.log(5.0)]))
    res = optimize.minimize(nll, theta0, method="BFGS", options={"gtol": 1e-9, "maxiter": 5000})
    return unpack(res.x)


def test_agrees_with_direct_likelihood_maximisation():
    rng = np.random.default_rng(7)
    mu, S = _truth(3, rng)
    x = stats.multivariate_t(mu, S, df=4).rvs(600, random_state=rng)
    fit = fit_multivariate_t(x)
    mu_o, S_o, nu_o = _bfgs_oracle(x)
    assert np.allclose(fit.mu, mu_o, rtol=0, atol=1e-4)
    assert np.allclose(fit.S, S_o, rtol=1e-4, atol=1e-4)
    assert fit.nu == pytest.approx(nu_o, rel=1e-4)
    oracle_ll = np.sum(stats.multivariate_t(mu_o, S_o, df=nu_o).logpdf(x))
    assert fit.log_likelihood >= oracle_ll - 1e-7


def test_stationarity_conditions_at_the_fit():
    rng = np.random.default_rng(3)
    mu, S = _truth(4, rng)
    x = stats.multivariate_t(mu, S, df=5).rvs(3000, random_state=rng)
    fit = fit_multivariate_t(x)
    d = fit.mahalanobis(x)
    w = (fit.nu + 4) / (fit.nu + d)
    # The S fixed point gives trace(S⁻¹ Σwᵢrᵢrᵢᵀ/n) = mean(w·d) = p; since w·d = (ν+p) − ν·w this
    # is mean(w) = 1. ν = 5 is interior, so the ν score vanishes; the μ equation is Σwᵢrᵢ = 0.
    assert np.mean(w) == pytest.approx(1.0, abs=1e-6)
    assert nu_score(d, fit.nu, 4) / len(x) == pytest.approx(0.0, abs=1e-8)
    assert np.allclose(w @ (x - fit.mu), 0.0, atol=1e-6 * len(x))


def test_affine_equivariance():
    rng = np.random.default_rng(5)
    mu, S = _truth(3, rng)
    x = stats.multivariate_t(mu, S, df=4).rvs(2000, random_state=rng)
    A = np.array([[2.0, 0.3, 0.0], [0.1, -1.0, 0.5], [0.0, 0.2, 3.0]])
    b = np.array([10.0, -4.0, 0.5])
    f1 = fit_multivariate_t(x)
    f2 = fit_multivariate_t(x @ A.T + b)
    assert np.allclose(f2.mu, A @ f1.mu + b, atol=1e-6)
    assert np.allclose(f2.S, A @ f1.S @ A.T, rtol=1e-6, atol=1e-6)
    assert f2.nu == pytest.approx(f1.nu, rel=1e-5)


def test_gaussian_data_goes_to_the_upper_bound():
    rng = np.random.default_rng(11)
    x = rng.normal(size=(4000, 3)) @ np.array([[1.0, 0.0, 0.0], [0.5, 2.0, 0.0], [0.0, 0.3, 0.7]])
    fit = fit_multivariate_t(x, nu_bounds=(1.0, 1000.0))
    assert fit.converged
    assert fit.nu == 1000.0
    # At ν = 1000 the weights are (ν+p)/(ν+d) = 1 + O(1/ν), so S differs from the ML covariance by
    # O(1/ν) relative: 1 % is a generous bound for that.
    ml_cov = np.cov(x, rowvar=False, bias=True)
    assert np.allclose(fit.S, ml_cov, rtol=0.01, atol=0.01 * np.abs(ml_cov).max())
    assert np.allclose(fit.mu, x.mean(axis=0), atol=0.01)


def test_logpdf_agrees_with_scipy():
    rng = np.random.default_rng(2)
    mu, S = _truth(4, rng)
    x = stats.multivariate_t(mu, S, df=6).rvs(500, random_state=rng)
    fit = fit_multivariate_t(x)
    ref = stats.multivariate_t(fit.mu, fit.S, df=fit.nu).logpdf(x)
    assert np.allclose(fit.logpdf(x), ref, rtol=1e-12, atol=1e-10)
    assert fit.log_likelihood == pytest.approx(ref.sum(), rel=1e-12)


@pytest.mark.parametrize(
    "x, words",
    [
        (np.ones((3, 3)), "need at least 4"),
        (np.array([[0.0, 1.0], [np.nan, 2.0], [3.0, 1.0], [2.0, 2.0]]), "row 1"),
        (np.column_stack([np.arange(50.0), 2 * np.arange(50.0)]), "singular"),
        (np.arange(10.0), "(n, p)"),
    ],
)
def test_bad_input_is_a_calibration_error(x, words):
    with pytest.raises(CalibrationError, match=words.replace("(", r"\(").replace(")", r"\)")):
        fit_multivariate_t(x)
