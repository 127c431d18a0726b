"""The inverse estimate's compiled fit (``surrogate_kernel.bounded_lm``) against independent numerics: its
Jacobian against central differences of its own residuals, and its solution against
scipy's trust-region least squares (``scipy.optimize.least_squares``, method 'trf') on
the same weighted problem, for windows made by the predictor (not the surrogate the fit
uses) over the face."""
import numpy as np
import pytest
from scipy.optimize import least_squares

from racket_impact_ros.pipeline import ImpactPipeline
from racket_impact_ros.signal.surrogate_kernel import weighted_residuals

RATE_HZ = 20000.0


@pytest.fixture(scope='module')
def pipeline():
    return ImpactPipeline()


def _problem(pipeline, location_m, speed_mps, seed):
    """(estimator, preps, weights, start theta): a predictor-made window with a little noise,
    prepared as the estimator prepares data, weighted by its residuals at the start point."""
    est = pipeline.estimator
    t = np.arange(-0.010, 0.030, 1.0 / RATE_HZ)
    waves = pipeline.predictor.waveforms(location_m, speed_mps, t)
    rng = np.random.default_rng(seed)
    preps = [est._prepare(s, t, waves[s] + rng.normal(0.0, 2.0, t.size), RATE_HZ, []) for s in est.sensors]
    theta0 = np.zeros(6 + 2 * len(preps))
    theta0[:5] = [location_m + 0.02, speed_mps * 0.9, 0.0, 1.0, 1.0]
    sigma, tau = est._start_weights(preps, theta0, [0])
    return est, preps, est._weights(preps, sigma, tau), theta0


@pytest.mark.parametrize('location_m, speed_mps', [(0.47, 25.0), (0.53, 35.0), (0.59, 20.0)])
def test_jacobian_is_the_residuals_derivative(pipeline, location_m, speed_mps):
    est, preps, weights, theta0 = _problem(pipeline, location_m, speed_mps, seed=1)
    problem = est._problem(preps, weights, theta0)
    phi = theta0[problem[1]] + np.array([0.003, 1.0, 2e-5, 0.01, 0.01] + [0.02] * (problem[1].size - 5))
    _, jac, _ = weighted_residuals(phi, *problem)
    # the onset shift and the time scales over a few of the surrogate's time steps: within
    # one step its residuals are linear, while the Jacobian takes the smooth time derivative
    steps = np.array([1e-5, 1e-3, 5e-6, 5e-4, 5e-4] + [1e-5] * (phi.size - 5))
    for k, h in enumerate(steps):
        up, down = phi.copy(), phi.copy()
        up[k] += h
        down[k] -= h
        numeric = (weighted_residuals(up, *problem)[0] - weighted_residuals(down, *problem)[0]) / (2 * h)
        scale = max(np.max(np.abs(numeric)), 1e-12)
        assert np.max(np.abs(jac[:, k] - numeric)) < 3e-2 * scale, k


@pytest.mark.parametrize('location_m, speed_mps', [(0.47, 25.0), (0.53, 35.0), (0.59, 20.0)])
def test_fit_reaches_scipys_least_squares_solution(pipeline, location_m, speed_mps):
    est, preps, weights, theta0 = _problem(pipeline, location_m, speed_mps, seed=2)
    counter = [0]
    res = est._solve(preps, weights, theta0, counter)
    assert res.success and counter[0] == res.nfev > 1
    lb, ub = est._bounds(preps)
    problem = est._problem(preps, weights, theta0)
    free = problem[1]
    ref = least_squares(lambda phi: weighted_residuals(phi, *problem)[0], theta0[free],
                        jac=lambda phi: weighted_residuals(phi, *problem)[1], bounds=(lb[free], ub[free]),
                        method='trf', x_scale='jac', xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=2000)
    cost_lm = float(np.sum(weighted_residuals(res.x, *problem)[0] ** 2))
    cost_ref = 2.0 * ref.cost
    # the fit stops once a step would gain less than chi2_tol (0.01 in chi^2 units)
    assert cost_lm <= cost_ref + 2.0 * est.chi2_tol + 1e-9 * cost_ref
    assert abs(res.theta[0] - ref.x[0]) < 1e-3                 # location, m
    assert abs(res.theta[1] - ref.x[1]) < 5e-3 * ref.x[1]      # speed, m/s
    # and it is near the hit the predictor made (the surrogate and the nuisances allow a few mm)
    assert abs(res.theta[0] - location_m) < 0.015 and abs(res.theta[1] / speed_mps - 1) < 0.05
