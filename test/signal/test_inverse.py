"""Inverse estimate (racket_impact_ros.signal.inverse) against a forward
model written in the test (inverse_synth.py): recovery within the stated
uncertainty, uncertainty vs noise, flags, bad input."""
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import inverse_synth as S  # noqa: E402

from racket_impact_ros.signal.inverse import Estimate, ImpactEstimator, conditioning_flag  # noqa: E402


#: the nuisance parameters off (the data come from the model itself) and the
#: fit on the low-passed acceleration: the machinery at its sharpest
EXACT = dict(gain_prior_sigma={'grip': 0.0, 'wrist': 0.0, '*': 0.0}, max_time_scale_deviation=0.0,
             domain='acceleration', window_pre_s=0.003, analysis_rate_hz=5000.0)


@pytest.fixture(scope='module')
def est():
    return ImpactEstimator(S.waveforms, S.FACE, **EXACT)


def _run(est, n, seed, noise=5.0, **kw):
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        x = rng.uniform(S.FACE[0] + 0.005, S.FACE[1] - 0.005)
        v = rng.uniform(12.0, 50.0)
        times, acc, fs, _ = S.measure(x, v, rng, noise=noise, **kw)
        e = est.estimate(times, acc, fs)
        rows.append((x, v, e))
    return rows


def test_surrogate_matches_forward(est):
    assert est.surrogate_error < 1e-3
    t = np.arange(-0.002, 0.03, 1e-4)
    got = est.model_waveforms(0.5123, 27.3, t)
    assert set(got) == {'grip', 'wrist'}


def test_recovery_within_stated_uncertainty(est):
    rows = _run(est, 40, seed=11)
    dx = np.array([e.location_m - x for x, v, e in rows])
    dv = np.array([(e.relative_speed_mps - v) / v for x, v, e in rows])
    zx = np.array([(e.location_m - x) / e.location_sigma_m for x, v, e in rows])
    zv = np.array([(e.relative_speed_mps - v) / e.relative_speed_sigma_mps for x, v, e in rows])
    assert all(e.converged and e.ok for _, _, e in rows)
    assert np.sqrt(np.mean(dx ** 2)) < 0.002          # m
    assert np.sqrt(np.mean(dv ** 2)) < 0.01           # relative
    assert np.mean(np.abs(zx) < 3) >= 0.95
    assert np.mean(np.abs(zv) < 3) >= 0.95
    # the uncertainty is not absurdly large either
    sx = np.median([e.location_sigma_m for _, _, e in rows])
    sv = np.median([e.relative_speed_sigma_mps / v for _, v, e in rows])
    assert sx < 0.003 and sv < 0.01
    assert np.sqrt(np.mean(zx ** 2)) > 0.05


def test_onset_shift_recovered(est):
    rng = np.random.default_rng(3)
    times, acc, fs, err = S.measure(0.55, 30.0, rng, onset_error_s=0.6e-3, noise=5.0)
    e = est.estimate(times, acc, fs)
    # the sensor's own low-pass delays the data slightly (3 kHz, 2nd order: ~75 us)
    assert abs(e.onset_shift_s - 0.6e-3) < 0.15e-3


def test_uncertainty_grows_with_noise(est):
    rng = np.random.default_rng(5)
    quiet = est.estimate(*S.measure(0.5, 30.0, rng, noise=1.0, onset_error_s=0.0)[:3])
    rng = np.random.default_rng(5)
    loud = est.estimate(*S.measure(0.5, 30.0, rng, noise=80.0, onset_error_s=0.0)[:3])
    assert loud.location_sigma_m > 3 * quiet.location_sigma_m
    assert loud.relative_speed_sigma_mps > 3 * quiet.relative_speed_sigma_mps
    assert abs(loud.location_m - 0.5) < 4 * loud.location_sigma_m + 1e-3


def test_speed_beyond_bound_flagged(est):
    rng = np.random.default_rng(7)
    e = est.estimate(*S.measure(0.5, 95.0, rng, onset_error_s=0.0)[:3])
    assert 'at_bound' in e.flags
    assert e.relative_speed_mps == pytest.approx(80.0, rel=1e-3)


def test_location_beyond_bound_flagged():
    narrow = ImpactEstimator(S.waveforms, (0.40, 0.55), **EXACT)
    rng = np.random.default_rng(8)
    e = narrow.estimate(*S.measure(0.65, 30.0, rng, onset_error_s=0.0)[:3])
    assert 'at_bound' in e.flags


def test_location_without_information_is_ill_conditioned():
    def blind(x, v, t):
        w = S.waveforms(0.5, v, t)   # ignores the location
        return w
    e_blind = ImpactEstimator(blind, S.FACE, validate_surrogate=False, **EXACT)
    rng = np.random.default_rng(9)
    e = e_blind.estimate(*S.measure(0.5, 30.0, rng, onset_error_s=0.0)[:3])
    assert 'ill_conditioned' in e.flags
    assert not e.ok
    assert not (e.location_sigma_m < 0.05)    # inf or huge, never a small number


@pytest.mark.parametrize('degenerate, sigma, statistical, pinned, expected', [
    (False, (0.020, 2.0), (0.020, 2.0), False, None),                    # an ordinary fit
    (False, (0.080, 2.0), (0.025, 2.0), False, 'wide_uncertainty'),      # the sensors disagree on location
    (False, (0.020, 9.0), (0.020, 3.0), False, 'wide_uncertainty'),      # ... on speed (9 > 30 / 4)
    (False, (0.080, 2.0), (0.080, 2.0), False, 'ill_conditioned'),       # the fit alone is that wide
    (False, (0.080, 2.0), (0.025, 2.0), True, 'ill_conditioned'),        # wide with a parameter at a bound
    (False, (0.020, 2.0), (0.020, 2.0), True, None),                     # at a bound, narrow: at_bound says it
    (True, (0.020, 2.0), (0.020, 2.0), False, 'ill_conditioned'),        # singular information
    (False, (math.inf, 2.0), (0.020, 2.0), False, 'ill_conditioned'),    # a sigma not finite
])
def test_conditioning_flag(degenerate, sigma, statistical, pinned, expected):
    """Location range 0.24 m (wide above 60 mm), speed 30 m/s (wide above 7.5 m/s)."""
    assert conditioning_flag(degenerate, np.array(sigma), np.array(statistical), 30.0, 0.24, pinned) == expected


def _flagged(*flags: str) -> Estimate:
    """A converged estimate at the face centre with these flags."""
    return Estimate(location_m=0.55, location_sigma_m=0.01, relative_speed_mps=30.0, relative_speed_sigma_mps=2.0,
                    onset_shift_s=0.0, onset_shift_sigma_s=1e-4, residual_rms_mps2={}, covariance=np.eye(3),
                    converged=True, n_evaluations=10, method='test', flags=flags)


def test_wide_uncertainty_is_predicted_and_ill_conditioned_is_not():
    assert _flagged('wide_uncertainty').ok
    assert not _flagged('ill_conditioned').ok


def test_a_clipped_sensor_the_model_misfits_gives_no_prediction():
    misfit = _flagged('saturated:grip', 'high_residual', 'high_residual:grip')
    assert misfit.clipped_misfit == ('grip',) and not misfit.ok
    # clipped but explained, or misfit but not clipped (the simulated wrist, always): kept
    assert _flagged('saturated:grip', 'high_residual', 'high_residual:wrist').ok
    assert _flagged('saturated:wrist', 'high_residual:grip').ok


def test_symmetric_model_flagged_multimodal():
    centre = 0.525

    def mirror(x, v, t):
        return S.waveforms(centre + abs(x - centre), v, t)   # x and its mirror image look the same
    e_mirror = ImpactEstimator(mirror, (0.40, 0.65), validate_surrogate=False, **EXACT)
    rng = np.random.default_rng(10)
    e = e_mirror.estimate(*S.measure(0.60, 30.0, rng, forward=mirror, onset_error_s=0.0)[:3])
    assert 'multimodal' in e.flags
    candidates = [e.location_m] + [a['location_m'] for a in e.alternatives]
    assert min(abs(c - 0.60) for c in candidates) < 0.005
    assert min(abs(c - 0.45) for c in candidates) < 0.005


def test_ordinary_impacts_not_multimodal(est):
    rows = _run(est, 15, seed=12)
    assert sum('multimodal' in e.flags for _, _, e in rows) <= 1


def test_all_nan_is_flagged_not_raised(est):
    rng = np.random.default_rng(1)
    times, acc, fs, _ = S.measure(0.5, 30.0, rng)
    for s in acc:
        acc[s][:] = np.nan
    e = est.estimate(times, acc, fs)
    assert isinstance(e, Estimate)
    assert 'insufficient_data' in e.flags and not e.converged and math.isnan(e.location_m)
    json.dumps(e.to_dict())


def test_few_nans_flagged_but_estimated(est):
    rng = np.random.default_rng(2)
    times, acc, fs, _ = S.measure(0.5, 30.0, rng, onset_error_s=0.0)
    acc['grip'][300:305, 2] = np.nan
    e = est.estimate(times, acc, fs)
    assert 'nan_samples' in e.flags
    assert abs(e.location_m - 0.5) < 0.003 and abs(e.relative_speed_mps - 30.0) < 0.5


def test_short_and_empty_windows(est):
    rng = np.random.default_rng(3)
    times, acc, fs, _ = S.measure(0.5, 30.0, rng, t_after=0.003)
    e = est.estimate(times, acc, fs)
    assert 'short_window' in e.flags and 'insufficient_data' in e.flags
    e = est.estimate({'grip': np.array([]), 'wrist': np.array([0.0])},
                     {'grip': np.zeros((0, 3)), 'wrist': np.zeros(1)}, {'grip': 20000.0, 'wrist': 20000.0})
    assert 'insufficient_data' in e.flags
    e = est.estimate({}, {}, {})
    assert 'missing_sensor:grip' in e.flags and 'insufficient_data' in e.flags


def test_missing_sensor_uses_the_other(est):
    rng = np.random.default_rng(4)
    times, acc, fs, _ = S.measure(0.6, 30.0, rng, onset_error_s=0.0)
    e = est.estimate({'grip': times['grip']}, {'grip': acc['grip']}, fs, flags=('saturated:wrist',))
    assert 'missing_sensor:wrist' in e.flags and 'saturated:wrist' in e.flags
    assert e.sensors_used == ('grip',)
    assert math.isfinite(e.location_m)


def test_high_residual_names_the_sensor_the_model_misses():
    """A wrist whose impact response has the opposite sign of the model's (a gain cannot
    flip it) gives high_residual:wrist, while the grip, which the model describes, gets
    no flag of its own: the robust estimator (nuisances on) down-weights the wrist."""
    est = ImpactEstimator(S.waveforms, S.FACE)
    rng = np.random.default_rng(8)
    times, acc, fs, _ = S.measure(0.5, 30.0, rng, onset_error_s=0.0, swing=False)
    clean = est.estimate(times, acc, fs)
    assert not any(f.startswith('high_residual') for f in clean.flags)
    post = times['wrist'] >= 0.0
    acc['wrist'][post, 2] *= -1.0
    e = est.estimate(times, acc, fs)
    assert 'high_residual:wrist' in e.flags and 'high_residual' in e.flags
    assert 'high_residual:grip' not in e.flags
    assert e.relative_residual['wrist'] > est.high_residual_fraction > e.relative_residual['grip']


def test_low_sample_rate_flagged(est):
    rng = np.random.default_rng(6)
    e = est.estimate(*S.measure(0.5, 30.0, rng, fs=2000.0, sensor_bw_hz=800.0, onset_error_s=0.0)[:3])
    assert 'low_sample_rate' in e.flags


def test_bad_forward_model_rejected_at_construction():
    with pytest.raises(ValueError, match='wrist'):
        ImpactEstimator(lambda x, v, t: {'grip': np.zeros_like(t)}, S.FACE)
    with pytest.raises(ValueError, match='finite'):
        ImpactEstimator(lambda x, v, t: {'grip': np.full_like(t, np.nan), 'wrist': t}, S.FACE)
    with pytest.raises(ValueError, match='bounds_location_m'):
        ImpactEstimator(S.waveforms, (0.6, 0.4))


@pytest.mark.parametrize('kw, words', [
    (dict(gain_prior_sigma={'grip': -1.0}), "gain_prior_sigma['grip']"),
    (dict(modal_scale_prior_sigma={'*': math.nan}), "modal_scale_prior_sigma['*']"),
    (dict(rigid_forward='rigid'), "rigid_forward must be 'auto', None or a callable"),
    (dict(rigid_forward=3), 'rigid_forward must be callable'),
])
def test_bad_priors_and_rigid_part_rejected_by_name(kw, words):
    with pytest.raises(ValueError) as err:
        ImpactEstimator(S.waveforms, S.FACE, validate_surrogate=False, **kw)
    assert words in str(err.value)


def test_without_a_rigid_part_no_sensor_is_split():
    e = ImpactEstimator(S.waveforms, S.FACE, validate_surrogate=False, rigid_forward=None,
                        gain_prior_sigma={'wrist': 0.3})
    assert e.modal_scale_prior_sigma == {'grip': 0.0, 'wrist': 0.0} and e.surrogate.split == ()
    assert e.gain_prior_sigma == {'grip': 0.05, 'wrist': 0.3}


def test_estimate_is_json_friendly(est):
    rng = np.random.default_rng(13)
    e = est.estimate(*S.measure(0.5, 30.0, rng)[:3])
    d = json.loads(json.dumps(e.to_dict()))
    assert d['location_m'] == pytest.approx(e.location_m)
    assert len(d['covariance']) == 3


def test_grid_start_is_near_the_truth(est):
    """The tables are per unit speed: the grid's profiled amplitude is the
    start speed (it once was multiplied by the node speed and clipped to the
    upper bound, so every fit started at 80 m/s)."""
    rng = np.random.default_rng(14)
    times, acc, fs, _ = S.measure(0.55, 25.0, rng, onset_error_s=0.0)
    flags = []
    preps = [est._prepare(s, times[s], acc[s], fs[s], flags) for s in est.sensors]
    cost, xg, shifts, speed, yy, alphas = est._grid(preps, {p.name: est._initial_sigma(p) for p in preps})
    best = np.unravel_index(int(np.argmin(cost)), cost.shape)
    assert speed[best] == pytest.approx(25.0, rel=0.15)
    assert abs(xg[best[2]] - 0.55) <= 0.02


def test_estimate_is_cheap(est):
    """Cost guard without wall-clock flakiness: surrogate evaluations per estimate."""
    rows = _run(est, 10, seed=15)
    assert np.median([e.n_evaluations for _, _, e in rows]) <= 40
    assert all(e.n_evaluations < 150 for _, _, e in rows)
