"""The inverse fit's one-call sensor model (``surrogate_kernel.sensor_model``) against the
same model made step by step, the speed bracket and location cells in Python (bisect over
the speed nodes, the Lagrange weights written out), then ``surrogate_bands`` and
``projected_sensor_model``: the same numbers, bit for bit, for split and unsplit sensors,
over the face, the speed range and the nuisances' bounds (including the ends of the speed
bracket table)."""
import bisect
import math

import numpy as np
import pytest

from racket_impact_ros.pipeline import ImpactPipeline
from racket_impact_ros.signal.surrogate_kernel import projected_sensor_model, surrogate_bands


@pytest.fixture(scope='module')
def estimator():
    return ImpactPipeline().estimator


def _cell(sur, x):
    fx = (x - sur.xf0) / sur.dxf
    j = min(max(int(math.floor(fx)), 0), sur.nf - 2)
    return j, fx - j


def _bands(est, s, t, x, v, shift, alpha, beta, modal_shift):
    """The bands as the estimator made them in Python before its one-call kernel."""
    sur = est.surrogate
    tab = sur.tables[s]
    un = [float(u) for u in sur.u_nodes]
    u = math.log(v)
    i0 = min(max(bisect.bisect_left(un, u) - 2, 0), len(un) - 4)
    d0, d1, d2, d3 = u - un[i0], u - un[i0 + 1], u - un[i0 + 2], u - un[i0 + 3]
    k0, k1, k2, k3 = sur.lag_den[i0]
    w = np.array([d1 * d2 * d3 * k0, d0 * d2 * d3 * k1, d0 * d1 * d3 * k2, d0 * d1 * d2 * k3])
    dw = np.array([(d2 * d3 + d1 * d3 + d1 * d2) * k0, (d2 * d3 + d0 * d3 + d0 * d2) * k1,
                   (d1 * d3 + d0 * d3 + d0 * d1) * k2, (d1 * d2 + d0 * d2 + d0 * d1) * k3])
    j, fr = _cell(sur, x)
    rel = t - shift
    if s in sur.split:
        scales = np.array([beta, alpha])
        jm, frm = _cell(sur, x + modal_shift)
        cells, fracs = np.array([j, jm]), np.array([fr, frm])
    else:
        scales = np.array([alpha])
        cells, fracs = np.array([j]), np.array([fr])
    bands = surrogate_bands(tab.gather_all, tab.cd, cells, fracs, i0, w, dw, float(v), rel, scales, sur.t0,
                            sur.inv_dt, sur.nt, sur.u_nodes.size)
    return bands, rel, scales


def _stepwise(est, name, t, q, theta, i, ns):
    """The model as _sensor_model made it before the one-call kernel."""
    bands, rel, scales = _bands(est, name, t, theta[0], theta[1], theta[2], theta[3], theta[4],
                                float(theta[5 + 2 * ns]))
    np.testing.assert_array_equal(bands, est.surrogate.bands(name, t, theta[0], theta[1], theta[2], theta[3],
                                                             theta[4], float(theta[5 + 2 * ns]))[0])
    split = scales.size == 2
    modal_scale = math.exp(theta[5 + ns + i]) if split else 1.0
    return projected_sensor_model(bands, rel, scales, float(theta[1]), math.exp(theta[5 + i]), modal_scale,
                                  q, theta.size, 5 + i, 5 + ns + i if split else -1,
                                  5 + 2 * ns if split and est.fit_modal_shift else -1)


def test_one_call_sensor_model_is_the_stepwise_model(estimator):
    est = estimator
    assert est.surrogate.split, 'the default estimator has a split sensor (rigid and modal bands)'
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
