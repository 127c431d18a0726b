"""The velocity-step estimate (signal.velocity_step) against closed forms of a rigid body
struck by a half-sine force, sampled the way slow sensors sample it (anti-alias filters,
zero-phase and causal), and against quadrature for the location prior."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from racket_impact_ros.signal.velocity_step import (StepEstimator, StepMeasurement, VelocityStepModel,
                                                    measure_velocity_step)

MASS_KG = 0.6            # a rigid body: its velocity step is J / M, whatever the pulse shape
CONTACT_S = 0.0045


def impulse_per_speed(location_m: float) -> float:
    """N s per m/s: falls off either side of 0.52 m (a made-up, smooth location law)."""
    return 0.08 * (1.0 - 4.0 * (location_m - 0.52) ** 2)


def rigid_forward(location_m: float, speed_mps: float, t_s: np.ndarray) -> dict:
    """Acceleration (m/s^2) of the body under a half-sine force of impulse J = v * j(x)."""
    j = speed_mps * impulse_per_speed(location_m)
    peak = j * math.pi / (2.0 * CONTACT_S)
    force = np.where((t_s >= 0) & (t_s <= CONTACT_S), peak * np.sin(math.pi * np.clip(t_s, 0, CONTACT_S) / CONTACT_S), 0.0)
    return {'grip': force / MASS_KG}


def sampled(speed_mps: float, rate_hz: float, *, zero_phase: bool = True, baseline_mps2: float = 35.0,
            noise_mps2: float = 0.0, seed: int = 0, onset_offset_s: float = 0.0):
    """(times s, shock-axis m/s^2, contact start s) at ``rate_hz`` of a hit at 0.52 m on a
    constant swing baseline, through an 8th-order anti-alias low-pass at 0.4 x rate (zero-phase
    or causal) applied on a 200 kHz grid before decimation. t = 0 is a detector's onset: the
    first sample 2 % of the pulse's peak off the baseline (before the contact when the filter
    is zero-phase), plus ``onset_offset_s``; the window is the detector's, -10 to +50 ms."""
    fine_rate = 200_000.0
    t = np.arange(-0.06, 0.08, 1.0 / fine_rate)
    a = baseline_mps2 + rigid_forward(0.52, speed_mps, t)['grip']
    sos = signal.butter(8, 0.4 * rate_hz, fs=fine_rate, output='sos')
    if zero_phase:
        a = signal.sosfiltfilt(sos, a)
    else:
        a = signal.sosfilt(sos, a, zi=signal.sosfilt_zi(sos) * a[0])[0]
    step = int(round(fine_rate / rate_hz))
    ts, az = t[::step], a[::step]
    off = np.abs(az - baseline_mps2)
    onset = ts[np.argmax(off > 0.02 * off.max())] + onset_offset_s
    if noise_mps2:
        az = az + np.random.default_rng(seed).normal(0.0, noise_mps2, az.size)
    keep = (ts - onset >= -0.010) & (ts - onset <= 0.050)
    return ts[keep] - onset, az[keep], -onset


@pytest.fixture(scope='module')
def model():
    return VelocityStepModel(rigid_forward, np.linspace(0.40, 0.64, 25), [5.0, 20.0, 40.0, 80.0])


def test_the_tabulated_step_and_half_rise_are_the_rigid_bodys_closed_forms(model):
    expected = np.array([impulse_per_speed(x) for x in model.locations_m]) / MASS_KG
    np.testing.assert_allclose(model.step_per_speed, np.repeat(expected[:, None], 4, axis=1), rtol=1e-4)  # trapezoid, 20 us
    # the velocity of a half-sine pulse reaches half its step at half the contact, by symmetry
    np.testing.assert_allclose(model.half_rise_s, CONTACT_S / 2, atol=2.5e-5)


@pytest.mark.parametrize('rate_hz', [500.0, 1000.0, 20000.0])
@pytest.mark.parametrize('onset_offset_s', [-0.003, 0.0])
def test_step_and_contact_start_through_a_zero_phase_anti_alias_filter(model, rate_hz, onset_offset_s):
    """The filter spreads the pulse ahead of the contact: the detector's onset is early."""
    t, a, start = sampled(30.0, rate_hz, onset_offset_s=onset_offset_s)
    if rate_hz == 500.0:
        assert start > 0.0015 - onset_offset_s    # the spread the detector sees begins ahead of the contact
    if onset_offset_s == 0.0 and rate_hz == 20000.0:
        t, a = t - 0.002, a                       # and a detector 2 ms late: the baseline stops before the contact
        start -= 0.002
    m = measure_velocity_step(t, a, CONTACT_S / 2)
    assert m is not None
    # at 500 Hz the five baseline samples hold some of the filter's ringing ahead of the pulse
    assert m.velocity_step_mps == pytest.approx(30.0 * impulse_per_speed(0.52) / MASS_KG,
                                                rel=0.03 if rate_hz == 500.0 else 0.01)
    assert m.contact_start_s == pytest.approx(start, abs=0.05 / rate_hz + 2e-5)
    assert m.contact_start_sigma_s >= 0.2 * CONTACT_S / 2


def test_a_causal_filter_keeps_the_step_and_delays_the_start_by_its_group_delay(model):
    rate = 500.0
    t, a, start = sampled(30.0, rate, zero_phase=False)
    m = measure_velocity_step(t, a, CONTACT_S / 2)
    assert m.velocity_step_mps == pytest.approx(30.0 * impulse_per_speed(0.52) / MASS_KG, rel=0.01)
    # the filter's delay at low frequency: the centroid of its impulse response
    impulse = np.zeros(40_000)
    impulse[0] = 1.0
    h = signal.sosfilt(signal.butter(8, 0.4 * rate, fs=200_000.0, output='sos'), impulse)
    delay = float(np.sum(np.arange(h.size) * h) / np.sum(h)) / 200_000.0
    assert 0.003 < delay < 0.005
    assert m.contact_start_s - start == pytest.approx(delay, abs=0.6e-3)


@pytest.mark.parametrize('zero_phase', [True, False])
def test_the_speed_from_a_noisy_step_is_within_its_sigma(model, zero_phase):
    errors, sigmas = [], []
    for seed in range(40):
        t, a, _ = sampled(25.0, 500.0, noise_mps2=3.0, seed=seed, zero_phase=zero_phase)
        m = measure_velocity_step(t, a, CONTACT_S / 2)
        s = model.speed(m, 0.52, 0.0)
        errors.append(s.speed_mps - 25.0)
        sigmas.append(s.sigma_mps)
    bias, scatter, sigma = float(np.mean(errors)), float(np.std(errors)), float(np.median(sigmas))
    assert abs(bias) < 0.03 * 25.0 and abs(bias) < 2.0 * sigma
    if zero_phase:     # the filter's ringing ahead of the pulse adds to the baseline's scatter: conservative
        assert scatter < 1.5 * sigma
    else:
        assert 0.5 * sigma < scatter < 2.0 * sigma


def test_speed_at_a_location_and_over_a_prior_against_quadrature(model):
    step = 0.9 * 30.0 * impulse_per_speed(0.52) / MASS_KG
    m = StepMeasurement(step, 0.0, 0.0, 0.0, 8)
    exact = model.speed(m, 0.52, 0.0)
    assert exact.speed_mps == pytest.approx(27.0, rel=1e-4) and exact.sigma_mps == 0.0
    off = model.speed(m, 0.60, 0.0)
    assert off.speed_mps == pytest.approx(step * MASS_KG / impulse_per_speed(0.60), rel=1e-3)
    # prior N(0.52, 0.04) truncated to the grid: mean and sd of v(x) = step M / j(x) by quadrature
    x = np.linspace(0.40, 0.64, 4001)
    w = np.exp(-0.5 * ((x - 0.52) / 0.04) ** 2)
    v = step * MASS_KG / np.array([impulse_per_speed(xi) for xi in x])
    mean = float(np.sum(w * v) / np.sum(w))
    sd = float(np.sqrt(np.sum(w * (v - mean) ** 2) / np.sum(w)))
    prior = model.speed(m, 0.52, 0.04)
    assert prior.speed_mps > exact.speed_mps                  # j peaks at 0.52: elsewhere it takes more speed
    assert prior.speed_mps == pytest.approx(mean, rel=2e-3)
    assert prior.sigma_mps == pytest.approx(sd, rel=0.05)


def test_the_estimate_record_is_low_fidelity_with_the_location_prior():
    est = StepEstimator(rigid_forward, 0.52, 0.12)
    t, a, start = sampled(30.0, 500.0)
    e = est.estimate(t, a, flags=['low_sample_rate'])
    assert e.ok and e.method == 'velocity_step'
    assert {'low_sample_rate', 'low_fidelity', 'location_from_prior'} <= set(e.flags)
    assert e.location_m == 0.52 and e.location_sigma_m == pytest.approx(0.04)
    assert e.relative_speed_mps == pytest.approx(30.0, rel=0.04)
    assert abs(e.relative_speed_mps - 30.0) < 2.0 * e.relative_speed_sigma_mps
    assert e.onset_shift_s == pytest.approx(start, abs=2e-4)
    assert np.allclose(np.diag(e.covariance), [0.04 ** 2, e.relative_speed_sigma_mps ** 2, e.onset_shift_sigma_s ** 2])


def test_clipped_too_short_or_empty_windows_give_no_estimate():
    est = StepEstimator(rigid_forward, 0.52, 0.12)
    t, a, _ = sampled(30.0, 500.0)
    clipped = np.clip(a, -157.0, 157.0)                       # a +-16 g sensor: three samples on the rail
    e = est.estimate(t, clipped)
    assert not e.ok and {'saturated:grip', 'insufficient_data'} <= set(e.flags)
    told = est.estimate(t, a, saturated=True)                  # the detector knew the sensor's range
    assert not told.ok and {'saturated:grip', 'insufficient_data'} <= set(told.flags)
    late = t >= 0.004                                          # no sample before the contact
    assert 'insufficient_data' in est.estimate(t[late], a[late]).flags
    short = t <= 0.015                                         # ends before the plateau window
    assert 'insufficient_data' in est.estimate(t[short], a[short]).flags
    assert 'insufficient_data' in est.estimate(np.array([]), np.array([])).flags
    with_nan = a.copy()
    with_nan[1] = np.nan
    assert est.estimate(t, with_nan).ok                        # a baseline sample lost: skipped
    pulse = int(np.argmax(a))
    for lost in (pulse, pulse + 8):                            # the pulse, the plateau window
        keep = np.arange(t.size) != lost
        assert 'insufficient_data' in est.estimate(t[keep], a[keep]).flags
        with_nan = a.copy()
        with_nan[lost] = np.nan
        assert 'insufficient_data' in est.estimate(t, with_nan).flags


def test_model_grid_checks():
    with pytest.raises(ValueError):
        VelocityStepModel(rigid_forward, [0.5], [10.0, 20.0])
    with pytest.raises(ValueError):
        VelocityStepModel(rigid_forward, [0.5, 0.6], [20.0, 10.0])
    with pytest.raises(ValueError):
        VelocityStepModel(lambda x, v, t: {'grip': -rigid_forward(x, v, t)['grip']}, [0.5, 0.6], [10.0, 20.0])
