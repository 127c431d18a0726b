"""The inverse fit's one-call sensor model (``surrogate_kernel.sensor_model``) against the
same model made step by step (``ImpactEstimator._bands``, then ``projected_sensor_model``):
the same numbers, bit for bit, for split and unsplit sensors, over the face, the speed
range and the nuisances' bounds (including the ends of the speed bracket table)."""
import math

import numpy as np
import pytest

from racket_impact_ros.pipeline import ImpactPipeline
from racket_impact_ros.signal.surrogate_kernel import projected_sensor_model


@pytest.fixture(scope='module')
def estimator():
    return ImpactPipeline().estimator


def _stepwise(est, name, t, q, theta, i, ns):
    """The model as _sensor_model made it before the one-call kernel."""
    bands, rel, scales = est._bands(name, t, theta[0], theta[1], theta[2], theta[3], theta[4],
                                    float(theta[5 + 2 * ns]))
    split = scales.size == 2
    modal_scale = math.exp(theta[5 + ns + i]) if split else 1.0
    return projected_sensor_model(bands, rel, scales, float(theta[1]), math.exp(theta[5 + i]), modal_scale,
                                  q, theta.size, 5 + i, 5 + ns + i if split else -1,
                                  5 + 2 * ns if split and est.fit_modal_shift else -1)


def test_one_call_sensor_model_is_the_stepwise_model(estimator):
    est = estimator
    assert est._split, 'the default estimator has a split sensor (rigid and modal bands)'
    names = list(est.sensors)
    ns = len(names)
    rng = np.random.default_rng(5)
    t = np.arange(-0.006, 0.020, 1.0 / 2500.0)
    q, _ = np.linalg.qr(np.vander(np.linspace(-1, 1, t.size), 3, increasing=True))
    lo, hi = est.bounds_location_m
    vlo, vhi = est.bounds_speed_mps
    speeds = [vlo, vlo * 1.0001, vhi * 0.9999, vhi] + list(np.exp(rng.uniform(math.log(vlo), math.log(vhi), 8)))
    compared = 0
    for v in speeds:
        theta = np.zeros(6 + 2 * ns)
        theta[:5] = [rng.uniform(lo, hi), v, rng.uniform(-2e-4, 2e-4), rng.uniform(0.9, 1.05), rng.uniform(0.9, 1.1)]
        theta[5:5 + 2 * ns] = rng.normal(0.0, 0.1, 2 * ns)
        theta[5 + 2 * ns] = rng.uniform(-0.05, 0.05)
        for i, name in enumerate(names):
            p = type('Prep', (), {'name': name, 't': t, 'q': q})
            m, jac = est._sensor_model(p, theta, i)
            m0, jac0 = _stepwise(est, name, t, q, theta, i, ns)
            np.testing.assert_array_equal(m, m0)
            np.testing.assert_array_equal(jac, jac0)
            assert np.all(np.isfinite(m)) and np.any(m != 0.0)
            compared += 1
    assert compared == len(speeds) * ns
