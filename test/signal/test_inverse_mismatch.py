"""Inverse estimate when the data come from a *different* structure than the
estimator's forward model -- the situation of a real racket. Both models are
written in the test (inverse_synth.py): the estimator fits the nominal model,
the data come from the same family with the hand-held frame's modes 8 % / 5 %
lower and 1.6x more damped, the modal response at the sensors 1.8x larger, a
contact 6 % shorter, and a wrist sensor 0.6x as sensitive (soft tissue).

Demanded: graceful behaviour -- bounded bias (stated below, a few times the
self-consistent precision, far below the face length) and honest
uncertainties (most errors within 3 sigma, or the estimate flagged)."""
import functools
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import inverse_synth as S  # noqa: E402

from racket_impact_ros.signal.inverse import ImpactEstimator  # noqa: E402

OTHER = dict(freq_scale=(0.92, 0.95), modal_scale=1.8 * S.MODAL_SCALE, contact_scale=0.94, damping_scale=1.6,
             gains={'wrist': 0.6})
#: both sensors' modal parts may be scaled: this forward model's rigid part is known at both
MODAL = {'grip': 0.7, 'wrist': 0.7}


@pytest.fixture(scope='module')
def robust():
    return ImpactEstimator(S.waveforms, S.FACE, rigid_forward=S.rigid_waveforms, modal_scale_prior_sigma=MODAL)


@pytest.fixture(scope='module')
def rows(robust):
    truth = functools.partial(S.waveforms, **OTHER)
    rng = np.random.default_rng(31)
    out = []
    for _ in range(30):
        x = rng.uniform(S.FACE[0] + 0.02, S.FACE[1] - 0.03)
        v = rng.uniform(15.0, 45.0)
        times, acc, fs, _ = S.measure(x, v, rng, noise=5.0, forward=truth)
        out.append((x, v, robust.estimate(times, acc, fs)))
    return out


def _flagged(e):
    return bool(set(e.flags) & {'ill_conditioned', 'high_residual', 'multimodal', 'inconsistent_sensors'}) or not e.ok


def test_mismatch_speed_bias_bounded(rows):
    """Speed rests on the impulse (the grip's velocity step), which the
    structural mismatch leaves alone."""
    dv = np.array([(e.relative_speed_mps - v) / v for x, v, e in rows])
    assert all(np.isfinite(dv))
    assert np.sqrt(np.mean(dv ** 2)) < 0.05


def test_mismatch_speed_uncertainty_honest(rows):
    zv = np.array([abs(e.relative_speed_mps - v) / e.relative_speed_sigma_mps for x, v, e in rows])
    assert np.mean((zv < 3) | np.array([_flagged(e) for _, _, e in rows])) >= 0.9


@pytest.mark.xfail(strict=False, reason='known weakness: a mismatch of the modes that a common time scale cannot '
                   'absorb (modes shifted by different factors, a different contact spectrum) biases the location '
                   'by a few cm; see the module docstring of signal/inverse.py')
def test_mismatch_location_bias_bounded(rows):
    dx = np.array([e.location_m - x for x, v, e in rows])
    assert all(np.isfinite(dx))
    assert np.sqrt(np.mean(dx ** 2)) < 0.015      # m, the face is 0.32 m long


def test_mismatch_location_uncertainty_honest(rows):
    """The location sigma contains the bias the mismatch leaves (or the estimate is flagged):
    the modal location shift's 35 mm prior lets the modal part see its own node (an xfail
    while that prior was 15 mm)."""
    zx = np.array([abs(e.location_m - x) / e.location_sigma_m for x, v, e in rows])
    assert np.mean((zx < 3) | np.array([_flagged(e) for _, _, e in rows])) >= 0.8


def test_mismatch_nuisances_move_the_right_way(rows):
    """The fitted nuisances absorb the mismatch in the direction it was made:
    longer modal time constants (lower modes) and a larger modal response.
    (The contact-time scale is not asserted: a shorter contact also changes
    the modal excitation, and the fit trades the two.)"""
    alpha = np.median([e.nuisance['time_scale'] for _, _, e in rows])
    kappa = np.median([e.nuisance['modal_scale:grip'] for _, _, e in rows])
    assert alpha < 1.0
    assert kappa > 1.2


def test_nominal_estimator_is_worse_on_mismatch():
    """The same data through the estimator without nuisances (the old method):
    the robust one must do better on location or speed."""
    plain = ImpactEstimator(S.waveforms, S.FACE, domain='acceleration', window_pre_s=0.003,
                            max_time_scale_deviation=0.0, gain_prior_sigma={'*': 0.0, 'grip': 0.0, 'wrist': 0.0},
                            rigid_forward=None, validate_surrogate=False)
    robust = ImpactEstimator(S.waveforms, S.FACE, rigid_forward=S.rigid_waveforms, modal_scale_prior_sigma=MODAL,
                             validate_surrogate=False)
    truth = functools.partial(S.waveforms, **OTHER)
    rng = np.random.default_rng(32)
    err = {'plain': [], 'robust': []}
    for _ in range(12):
        x = rng.uniform(S.FACE[0] + 0.02, S.FACE[1] - 0.03)
        v = rng.uniform(15.0, 45.0)
        data = S.measure(x, v, rng, noise=5.0, forward=truth)[:3]
        for name, est in (('plain', plain), ('robust', robust)):
            e = est.estimate(*data)
            err[name].append(((e.location_m - x) / 0.01, (e.relative_speed_mps - v) / v / 0.01))
    p = np.sqrt(np.mean(np.square(err['plain']), axis=0))
    r = np.sqrt(np.mean(np.square(err['robust']), axis=0))
    assert r[0] < p[0] or r[1] < p[1]



@pytest.fixture(scope='module')
def shift_pair():
    """The robust estimator with (default) and without the modal location shift."""
    kw = dict(rigid_forward=S.rigid_waveforms, modal_scale_prior_sigma=MODAL, validate_surrogate=False)
    return (ImpactEstimator(S.waveforms, S.FACE, **kw),
            ImpactEstimator(S.waveforms, S.FACE, modal_location_shift_prior_sigma_m=0.0, **kw))


def _shift_runs(pair, shift_m, seed):
    """12 hits on data whose modes are excited as by a hit shift_m (m) further out than
    the rigid-body part's (inverse_synth's own beam, not the estimator's surrogate):
    per hit the true x, both estimates."""
    forward = functools.partial(S.waveforms, modal_location_shift_m=shift_m)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(12):
        x = rng.uniform(S.FACE[0] + 0.03, S.FACE[1] - 0.04)
        data = S.measure(x, rng.uniform(15.0, 45.0), rng, noise=5.0, forward=forward)[:3]
        out.append((x, pair[0].estimate(*data), pair[1].estimate(*data)))
    return out


def test_modal_location_shift_takes_up_a_moved_face_node(shift_pair):
    """Held, the frame's face node moves: with the modes of a hit 15 mm further out (one
    prior sigma), the fitted shift has the sign of the move and the location error is
    smaller than without that nuisance, which can only move the location."""
    runs = _shift_runs(shift_pair, 0.015, 33)
    rms = [float(np.sqrt(np.mean([(es[k].location_m - x) ** 2 for x, *es in runs]))) for k in (0, 1)]
    fitted = np.array([e.nuisance['modal_location_shift_m'] for _, e, _ in runs])
    assert all('modal_location_shift_m' not in e0.nuisance for *_, e0 in runs)
    assert rms[0] < rms[1] - 0.002, rms
    assert fitted.mean() > 0.003 and fitted.max() > 0.0075, fitted


def test_modal_location_shift_costs_precision_that_its_sigma_states(shift_pair):
    """Where the model's node is right, the free shift makes the location less precise
    (near the centre of percussion the rigid-body part barely fixes it); the reported
    sigma grows with it, so the errors stay within 3 sigma."""
    runs = _shift_runs(shift_pair, 0.0, 33)
    z = np.array([abs(e.location_m - x) / e.location_sigma_m for x, e, _ in runs])
    assert np.all(z < 3.0), z
    sig = np.array([[e.location_sigma_m, e0.location_sigma_m] for _, e, e0 in runs])
    assert np.median(sig[:, 0] / sig[:, 1]) > 1.0
