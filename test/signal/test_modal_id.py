"""Modal identification from free-vibration records: damped sinusoids of known poles, and the
simulator's freely suspended frame against its own finite-element eigen-solution."""
import math

import numpy as np
import pytest

from racket_impact_ros.config import resolve
from racket_impact_ros.signal.modal_id import identify_modes, prepare_record, tap_records
from racket_impact_ros.sim import load_sim_parameters, sim_frame, simulate_stroke

FS_HZ = 20000.0
MODES = ((120.0, 0.02), (300.0, 0.03), (650.0, 0.04))     # (Hz, damping ratio)


def _ringing(rng, amplitude_scale=1.0, noise=2.0, seconds=0.2):
    """Sum of the MODES' damped cosines (random amplitudes 20-100 m/s^2, phases) plus white noise."""
    t = np.arange(int(seconds * FS_HZ)) / FS_HZ
    y = rng.normal(0.0, noise, t.size)
    for f, zeta in MODES:
        wd = 2.0 * math.pi * f * math.sqrt(1.0 - zeta * zeta)
        y += amplitude_scale * rng.uniform(20.0, 100.0) * np.exp(-zeta * 2 * math.pi * f * t) \
            * np.cos(wd * t + rng.uniform(0.0, 2 * math.pi))
    return y


def test_damped_sinusoids_give_their_frequencies_and_damping():
    rng = np.random.default_rng(4)
    prepared = [prepare_record(_ringing(rng), FS_HZ, 0, start_s=0.0, length_s=0.15) for _ in range(6)]
    records, rate = [r for r, _ in prepared], prepared[0][1]
    modes = identify_modes(records, rate, 3)
    assert len(modes) == 3
    for mode, (f, zeta) in zip(modes, MODES):
        assert mode.frequency_hz == pytest.approx(f, rel=0.005)
        assert mode.damping_ratio == pytest.approx(zeta, rel=0.1)
        assert mode.records_seen == 6 and 0.0 < mode.frequency_sd_hz < 0.01 * f


def test_a_strong_mode_is_one_mode_however_large_the_subspace():
    """Surplus subspace dimensions split a strong mode into two poles a fraction of a hertz
    apart; they count once, and the second mode asked for is the next real one."""
    rng = np.random.default_rng(5)
    t = np.arange(int(0.2 * FS_HZ)) / FS_HZ
    records = []
    for _ in range(4):
        y = 500.0 * np.exp(-0.03 * 2 * math.pi * 124.0 * t) * np.cos(2 * math.pi * 124.0 * t + rng.uniform(0, 6))
        y += 20.0 * np.exp(-0.02 * 2 * math.pi * 450.0 * t) * np.cos(2 * math.pi * 450.0 * t + rng.uniform(0, 6))
        y *= 1.0 + 0.05 * np.sin(2 * math.pi * 3.0 * t)     # a slow gain wobble: not a pure exponential
        records.append(prepare_record(y + rng.normal(0.0, 1.0, t.size), FS_HZ, 0, start_s=0.0, length_s=0.15)[0])
    modes = identify_modes(records, FS_HZ / 3, 2, order=16)
    assert [round(m.frequency_hz / 10) for m in modes] == [12, 45]


@pytest.mark.parametrize('racket', ['seed_graphite', 'wood_1980s'])
def test_free_frame_modes_match_the_finite_element_eigen_solution(racket):
    """The simulator's freely suspended racket, integrated in time after slow impacts at
    three points, against the eigenvalues of its own beam model (a different computation:
    the generalised eigenproblem of the assembled stiffness and mass), and its damping
    against the frame model's stated modal damping ratio. The time-domain racket carries
    its stringbed on springs, which the eigen-solution lumps at the face: 2.5 % allowed."""
    preset = resolve('racket', racket)
    eigen_hz = sim_frame(preset).bending_modes()[0][2:]
    damping = load_sim_parameters().frame_for(racket).bending_damping_ratio
    records = []
    for x in (0.45, 0.60, 0.66):
        stroke = simulate_stroke(location_m=x, ball_speed_mps=5.0, racket=racket, config='free', window_s=0.2)
        fs = 1.0 / (stroke.response_t[1] - stroke.response_t[0])
        y, rate = prepare_record(stroke.response['grip_z'], fs, 0, start_s=0.01, length_s=0.15)
        records.append(y)
    modes = identify_modes(records, rate, 2)
    assert len(modes) == 2
    for mode, reference in zip(modes, eigen_hz[:2]):
        assert mode.frequency_hz == pytest.approx(reference, rel=0.025)
        assert mode.damping_ratio == pytest.approx(damping, rel=0.15)


def test_tap_records_skip_what_cannot_be_a_free_ringing():
    rng = np.random.default_rng(6)
    n = int(2.0 * FS_HZ)
    times = (np.arange(n) * (1e9 / FS_HZ)).astype(np.int64)
    z = rng.normal(0.0, 1.0, n)
    z[int(0.5 * FS_HZ):int(0.5 * FS_HZ) + int(0.2 * FS_HZ)] += _ringing(rng)
    z[int(1.20 * FS_HZ)] = np.nan
    onsets = [int(0.5e9), int(0.55e9), int(1.15e9), int(1.95e9)]
    records, rate, skipped = tap_records(times, z, onsets)
    assert len(records) == 1 and rate == pytest.approx(FS_HZ / 3)      # the one at 0.55 s
    assert len(skipped) == 3
    assert ['next impact' in skipped[0], 'non-finite' in skipped[1], 'stream ends' in skipped[2]] == [True] * 3
    assert tap_records(times, z, onsets[3:]) == ([], 0.0, skipped[2:])
