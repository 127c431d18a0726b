"""The tabulated surrogate on its own (racket_impact_ros.signal.surrogate): a forward
model that is exactly low-rank in location is compressed without loss to that rank,
reproduces the forward model off its nodes, and a split sensor's two bands are the
forward model's rigid-body part and its remainder, adding up to the unsplit surrogate."""
import math

import numpy as np
import pytest
from scipy import signal as sps

from racket_impact_ros.signal.surrogate import WaveformSurrogate

FACE = (0.40, 0.68)
SPEEDS = (10.0, 50.0)
SPAN = (-0.012, 0.03)
T_C = 0.0045       # s, contact time of the pulse
F1, Z1 = 140.0, 0.02   # first mode (Hz, damping ratio)


def _pulse(v: float, t: np.ndarray) -> np.ndarray:
    """A half-sine pulse whose duration falls with speed, per unit speed (1/s^2 shape)."""
    tc = T_C * (30.0 / v) ** 0.2
    return np.where((t >= 0) & (t <= tc), np.sin(np.pi * np.clip(t, 0.0, tc) / tc), 0.0)


def _ring(t: np.ndarray) -> np.ndarray:
    w = 2 * np.pi * F1
    return np.where(t >= 0, np.exp(-Z1 * w * t) * np.sin(w * t), 0.0)


def rigid(x: float, v: float, t: np.ndarray) -> dict:
    """Rigid-body part: pulse times a lever linear in x (m/s^2)."""
    return {'grip': v * 900.0 * (1.0 - 1.8 * (x - 0.4)) * _pulse(v, t)}


def forward(x: float, v: float, t: np.ndarray) -> dict:
    """Rigid part plus one mode whose amplitude at the hit point is a cosine in x: rank 2
    at each speed (the rigid lever and the modal amplitude, each times its time shape)."""
    modal = v * 400.0 * math.cos(6.0 * x) * _ring(t)
    return {'grip': rigid(x, v, t)['grip'] + modal}


def _make(**kw) -> WaveformSurrogate:
    return WaveformSurrogate(forward, ('grip',), FACE, SPEEDS, SPAN, domain='acceleration', lowpass_hz=1000.0,
                             n_speed_nodes=12, location_node_step_m=0.02, master_rate_hz=20000.0, **kw)


@pytest.fixture(scope='module')
def whole() -> WaveformSurrogate:
    return _make()


@pytest.fixture(scope='module')
def split() -> WaveformSurrogate:
    return _make(split=('grip',), rigid_forward=rigid)


def test_low_rank_model_keeps_its_rank(whole):
    # at each speed node the table is lever(x) x pulse(t) + cos(6 x) x ring(t): two
    # separable terms, so exactly two singular values above the tolerance
    assert int(whole.tables['grip'].rank.max()) == 2


def test_reproduces_the_filtered_forward_model_off_its_nodes(whole):
    assert whole.relative_error(-0.008, 0.02) < 5e-4
    # one point by hand: the forward model low-passed by scipy, zero-phase
    x, v = 0.517, 23.7
    t_fine = whole.tm
    sos = sps.butter(2, 1000.0, fs=1.0 / whole.dt, output='sos')
    truth = sps.sosfiltfilt(sos, forward(x, v, t_fine)['grip'])
    t = np.linspace(-0.005, 0.02, 400)
    got = whole.value('grip', t, x, v)
    want = np.interp(t, t_fine, truth)
    assert np.sqrt(np.mean((got - want) ** 2)) < 1e-3 * np.sqrt(np.mean(want ** 2))


def test_split_bands_are_rigid_part_and_remainder(whole, split):
    x, v = 0.583, 31.0
    t = np.linspace(-0.004, 0.025, 300)
    bands, _, _ = split.bands('grip', t, x, v, 0.0)
    assert bands.shape == (t.size, 8)
    rigid_band, modal_band = bands[:, 0], bands[:, 4]
    sos = sps.butter(2, 1000.0, fs=1.0 / split.dt, output='sos')
    rig = np.interp(t, split.tm, sps.sosfiltfilt(sos, rigid(x, v, split.tm)['grip']))
    scale = np.abs(rig).max()
    assert np.abs(rigid_band - rig).max() < 1e-3 * scale
    # the remainder rings at the mode and carries the cosine amplitude
    assert np.abs(modal_band).max() > 0.1 * np.abs(rigid_band).max()
    np.testing.assert_allclose(rigid_band + modal_band, whole.value('grip', t, x, v), atol=1e-6 * scale)


def test_split_without_rigid_part_is_refused():
    with pytest.raises(ValueError, match='rigid_forward'):
        _make(split=('grip',))
