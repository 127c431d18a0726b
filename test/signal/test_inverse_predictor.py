"""Inverse estimate with the real forward model (model.predictor.Predictor):
self-consistent synthetic data (the predictor's own waveforms + swing, bias,
noise, a sensor low-pass and an onset error) must be recovered within the
stated uncertainty."""
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import inverse_synth as S  # noqa: E402

predictor_mod = pytest.importorskip('racket_impact_ros.model.predictor')
from racket_impact_ros import config  # noqa: E402
from racket_impact_ros.signal.inverse import make_estimator  # noqa: E402


@pytest.fixture(scope='module')
def predictor():
    return predictor_mod.Predictor(*(config.resolve(kind) for kind in ('racket', 'ball', 'strings', 'arm', 'layout')))


@pytest.fixture(scope='module')
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp('surrogate_cache')


@pytest.fixture(scope='module')
def est(predictor, cache_dir):
    return make_estimator(predictor, cache_dir=cache_dir)


def test_cache_hit_with_the_predictor(est, predictor, cache_dir):
    """make_estimator derives the cache key from the predictor: a second
    estimator loads the same tables instead of tabulating them."""
    assert est.cache_status in ('miss', 'hit') and est.cache_path.parent == cache_dir
    again = make_estimator(predictor, cache_dir=cache_dir)
    assert again.cache_status == 'hit'
    for s in est.sensors:
        assert np.array_equal(est.surrogate.tables[s].basis, again.surrogate.tables[s].basis)
        assert np.array_equal(est.surrogate.tables[s].coef, again.surrogate.tables[s].coef)
    assert again.surrogate_error == est.surrogate_error


def test_bounds_from_the_racket_face(est, predictor):
    r = predictor.racket
    assert est.bounds_location_m == pytest.approx((r.face_centre_from_grip_end_m - r.face_half_length_m,
                                                   min(r.face_centre_from_grip_end_m + r.face_half_length_m,
                                                       r.length_m)))
    assert est.surrogate_error < 2e-3


def test_recovery_with_predictor(est, predictor):
    rng = np.random.default_rng(21)
    lo, hi = est.bounds_location_m
    rows = []
    for _ in range(25):
        x = rng.uniform(lo + 0.005, hi - 0.005)
        v = rng.uniform(12.0, 50.0)
        times, acc, fs, _ = S.measure(x, v, rng, noise=5.0, forward=predictor.waveforms)
        e = est.estimate(times, acc, fs)
        assert e.converged
        rows.append((e.location_m - x, (e.relative_speed_mps - v) / v,
                     (e.location_m - x) / e.location_sigma_m, (e.relative_speed_mps - v) / e.relative_speed_sigma_mps))
    a = np.array(rows)
    assert np.sqrt(np.mean(a[:, 0] ** 2)) < 0.003
    # the overall amplitude is shared by the speed and the grip's gain nuisance
    # (prior 5 %): the speed is as good as that prior and the contact time allow
    assert np.sqrt(np.mean(a[:, 1] ** 2)) < 0.025
    assert np.mean(np.abs(a[:, 2]) < 3) >= 0.9
    assert np.mean(np.abs(a[:, 3]) < 3) >= 0.9


def test_make_estimator_needs_bounds_without_racket():
    class Bare:
        def waveforms(self, x, v, t):
            return S.waveforms(x, v, t)
    with pytest.raises(ValueError, match='bounds_location_m'):
        make_estimator(Bare())
    est = make_estimator(Bare(), bounds_location_m=S.FACE, validate_surrogate=False)
    assert est.bounds_location_m == S.FACE


def _sensor_prep(est, name, rng):
    """A _Prep on the fit's sample grid with a random orthonormal 3-column baseline."""
    from racket_impact_ros.signal.inverse import _Prep
    t = np.arange(-0.003, 0.025, 1.0 / est.analysis_rate_hz)
    q, _ = np.linalg.qr(np.column_stack([np.ones_like(t), t, rng.normal(size=t.size)]))
    return _Prep(name, t, np.zeros_like(t), q, 1.0, 1.0)


@pytest.mark.parametrize('sensor', ['grip', 'wrist'])
def test_fit_jacobian_matches_central_differences(est, sensor):
    """The fit's analytic Jacobian (compiled kernel) against central differences of its own
    model value, at off-node points with every nuisance away from its prior mean; and the
    model carries no component along the baseline it is projected off."""
    rng = np.random.default_rng(5)
    prep = _sensor_prep(est, sensor, rng)
    i = est.sensors.index(sensor)
    ns = len(est.sensors)
    lo, hi = est.bounds_location_m
    # steps of about one table cell (location, time): the surrogate is linear between its
    # cells while the analytic slopes interpolate the tabulated derivatives, so differences
    # inside one cell would see the chord, not the slope
    assert est.fit_modal_shift
    dxf, dt = est.surrogate.dxf, est.surrogate.dt
    steps = [4 * dxf, 1e-2, dt, 1e-3, 1e-3] + [1e-5] * (2 * ns) + [4 * dxf]
    tolerance = [2e-3, 1e-6, 2e-2, 2e-2, 2e-2] + [1e-6] * (2 * ns) + [2e-3]
    split = sensor in est.surrogate.split
    for _ in range(4):
        theta = np.concatenate([[rng.uniform(lo + 0.03, hi - 0.03), rng.uniform(14.0, 45.0),
                                 rng.uniform(-3e-4, 3e-4), rng.uniform(0.9, 1.1), rng.uniform(0.9, 1.1)],
                                rng.normal(0.0, 0.2, 2 * ns), [rng.uniform(-0.02, 0.02)]])
        m, jac = est._sensor_model(prep, theta, i)
        assert np.abs(prep.q.T @ m).max() < 1e-10 * np.abs(m).max()
        for k, h in enumerate(steps):
            up, down = theta.copy(), theta.copy()
            up[k] += h
            down[k] -= h
            numeric = (est._sensor_model(prep, up, i)[0] - est._sensor_model(prep, down, i)[0]) / (2 * h)
            assert np.abs(jac[:, k] - numeric).max() <= tolerance[k] * np.abs(numeric).max() + 1e-300, k
        # the modal location shift moves only the modal part of a split sensor
        assert np.abs(jac[:, -1]).max() > 0 if split else not jac[:, -1].any()
        other = [k for k in range(5, 5 + 2 * ns) if k not in (5 + i, 5 + ns + i)]
        assert not jac[:, other].any()
