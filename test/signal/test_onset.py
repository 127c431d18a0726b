"""The onset picker on a response whose first departure is a small precursor.

A flexural wave is dispersive: at a handle sensor its fastest, high-frequency
components arrive first as a small wiggle, and the main rise (rigid body and
low modes) follows a few tenths of a millisecond later. The contact cannot
have begun after the first sample from which the signal has persistently left
its baseline, however the kink fit over the whole first lobe would place it.
"""
from pathlib import Path

import numpy as np
import pytest

from racket_impact_ros.bag import open_bag
from racket_impact_ros.pipeline import ImpactPipeline
from racket_impact_ros.signal.detect import detect_offline
from racket_impact_ros.signal.onset import pick_onset, shape_spread_s

BAGS = Path(__file__).resolve().parents[2] / 'bags'

FS_HZ = 20000.0


def _precursor_then_rise(onset_s: float, gap_s: float, rng: np.random.Generator):
    """Samples (ns, m/s^2): 40 ms of baseline with noise, a 0.2 ms dip of 5 m/s^2
    from ``onset_s``, flat for ``gap_s``, then a main rise ~ u^2 to -2000 m/s^2."""
    t = np.arange(-0.04, 0.004, 1.0 / FS_HZ)
    z = 1.0 + rng.normal(0.0, 0.2, t.size)
    dip = (t >= onset_s) & (t < onset_s + 2e-4)
    z[dip] -= 5.0 * np.sin(np.pi * (t[dip] - onset_s) / 2e-4)
    u = np.clip(t - onset_s - 2e-4 - gap_s, 0.0, None)
    z -= 2000.0 * np.minimum(u / 1.5e-3, 1.0) ** 2
    return np.round(t * 1e9).astype(np.int64), z


def test_onset_is_not_after_the_first_departure():
    rng = np.random.default_rng(3)
    errors = []
    for k in range(12):
        onset = 1.3e-5 * k             # sub-sample positions of the contact start
        t_ns, z = _precursor_then_rise(onset, 1.5e-4, rng)
        est = pick_onset(t_ns, z, int(1e-3 * 1e9), FS_HZ)
        errors.append(est.onset_ns * 1e-9 - onset)
    errors = np.array(errors) * 1e3
    # the main rise starts 0.35 ms after the contact; the precursor's first
    # sample beyond the noise is within 0.1 ms of it
    assert np.all(errors < 0.1), errors
    assert np.all(errors > -0.15), errors


@pytest.mark.parametrize('bag_name', ['clean_centre_mcap', 'across_face_sqlite3'])
def test_corpus_onsets_at_20khz_within_target(bag_name):
    """Every stroke of the 20 kHz lab-sensor bags, the tip hit that saturates the grip
    included, has its onset within the 0.2 ms target of the contact start. (The tip
    hit's front swings both ways within two samples, so the kink fit cannot settle;
    the onset then falls back to the first departure, not to the main lobe 1 ms on.)"""
    with open_bag(BAGS / bag_name) as bag:
        streams = bag.read_sensor_streams()
        truth = bag.read_truth()
    onsets = np.array([w.onset_ns for w in detect_offline(streams, ImpactPipeline().detector_config)], np.int64)
    assert onsets.size == len(truth)
    for record in truth:
        error_ms = np.min(np.abs(onsets - record['impact_time_ns'])) * 1e-6
        assert error_ms < 0.2, (record['location_from_grip_end_m'], error_ms)


def _power_law_rise(power: float, onset_s: float, sigma: float, rng: np.random.Generator):
    """Samples (ns, m/s^2): baseline with white noise ``sigma`` and a rise
    3000 m/s^2 x min(((t - onset) / 1 ms)^power, 1) from ``onset_s``."""
    t = np.arange(-0.04, 0.004, 1.0 / FS_HZ)
    u = np.clip(t - onset_s, 0.0, None) / 1e-3
    z = 2.0 + rng.normal(0.0, sigma, t.size) + 3000.0 * np.minimum(u, 1.0) ** power
    return np.round(t * 1e9).astype(np.int64), z


def _noisy_steep_rise(sigma: float, rng: np.random.Generator):
    """Samples (ns, m/s^2): baseline with white noise ``sigma`` and a steep rise from t = 0
    (3000 m/s^2 per ms)."""
    return _power_law_rise(1.0, 0.0, sigma, rng)


def test_noise_alone_does_not_make_an_early_departure():
    """1000 baselines with the noisy sensor set's noise (4.5 m/s^2) ahead of a rise at
    t = 0: no onset more than 0.1 ms early (the departure threshold is set for 1e-4 false departures per
    impact; a fixed 3 sigma let 9 in 1000 come 0.7-2 ms early: the sigma from 80 baseline samples is
    itself uncertain)."""
    rng = np.random.default_rng(12)
    onsets = np.array([pick_onset(*_noisy_steep_rise(4.5, rng), int(0.3e-3 * 1e9), FS_HZ).onset_ns
                       for _ in range(1000)])
    assert np.count_nonzero(onsets < -0.1e6) == 0, np.sort(onsets)[:5]


@pytest.mark.parametrize('lead_s', [0.0027, 0.0028, 0.0029, 0.003, 0.004])
def test_a_window_starting_just_before_the_rise_gives_an_onset(lead_s):
    """A stream that starts a few ms before an impact leaves the departure scan a baseline of
    a handful of samples (its MAD sigma may come out near zero): the picker still returns an
    onset near the rise (it used to raise from the threshold's root finder)."""
    rng = np.random.default_rng(5)
    t_ns, z = _noisy_steep_rise(0.5, rng)
    keep = t_ns >= -lead_s * 1e9
    est = pick_onset(t_ns[keep], z[keep], int(0.3e-3 * 1e9), FS_HZ)
    assert est is not None
    assert abs(est.onset_ns * 1e-9) < 0.1e-3, est


@pytest.mark.parametrize('power', [1.5, 2.5])
def test_power_law_onsets_between_the_integer_powers_are_not_early(power):
    """A Hertzian ball contact starts as F ~ t^1.5, a smoothed front steeper still. With the
    kink shapes t^1, t^2, t^3 alone such onsets came 0.09 ms early (the nearest integer
    power's ramp extrapolated back); the picker now fits powers between them."""
    rng = np.random.default_rng(21)
    errors = []
    for _ in range(40):
        onset = rng.uniform(0.0, 5e-5)
        est = pick_onset(*_power_law_rise(power, onset, 0.5, rng), int(0.3e-3 * 1e9), FS_HZ)
        errors.append(est.onset_ns * 1e-9 - onset)
    errors = np.array(errors) * 1e3
    assert abs(errors.mean()) < 0.01, errors
    assert np.sqrt(np.mean(errors ** 2)) < 0.02, errors


@pytest.mark.parametrize('power', [1.5, 2.5])
def test_the_onset_uncertainty_covers_power_law_onsets(power):
    """With noise enough to leave the shape open (5 m/s^2 per sample), the reported
    uncertainty, which includes the spread over the fitted shapes, holds at least 90 % of
    the errors within 3 sigma (all of them here; without the shape term 92 % and 57 %, and
    none with the integer powers alone, whose bias was in no sigma)."""
    rng = np.random.default_rng(22)
    z_scores = []
    for _ in range(60):
        onset = rng.uniform(0.0, 5e-5)
        est = pick_onset(*_power_law_rise(power, onset, 5.0, rng), int(0.3e-3 * 1e9), FS_HZ)
        z_scores.append(abs(est.onset_ns * 1e-9 - onset) / est.uncertainty_s)
    assert np.mean(np.array(z_scores) < 3.0) >= 0.9, np.sort(z_scores)[-10:]


def test_shape_spread_is_the_akaike_weighted_spread_of_the_onsets():
    """Two shapes that fit equally well: half their onsets' difference; a third 20 residual
    variances worse, 0.77 ms away, counts with weight exp(-10) (its share of the variance
    about (e^-10 / 2) (0.77 / 0.03)^2, 1.5 %); 200 variances worse, not at all; a single
    shape: no spread."""
    var = 4.0
    equal = [(100.0, 1.0e-4), (100.0, 1.6e-4)]
    two = shape_spread_s(equal, var)
    assert two == pytest.approx(0.3e-4, rel=1e-12)
    three = shape_spread_s(equal + [(100.0 + 20 * var, 9.0e-4)], var)
    assert 1.005 * two < three < 1.01 * two
    assert shape_spread_s(equal + [(100.0 + 200 * var, 9.0e-4)], var) == pytest.approx(two, rel=1e-12)
    assert shape_spread_s([(100.0, 1.0e-4)], var) == 0.0
