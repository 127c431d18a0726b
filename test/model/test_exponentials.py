"""Complex exponentials over a time axis (model.exponentials) against numpy's own
exponential of every rate-time product."""
import numpy as np
import pytest

from racket_impact_ros.model.exponentials import causal_exp_outer, exp_outer, uniform_step_s

#: damped modes from 100 Hz to 5 kHz (damping 0.2-5 %), a tissue pole, a pure oscillation
RATES = np.array([complex(-zeta * w, w * np.sqrt(1 - zeta ** 2))
                  for w, zeta in ((2 * np.pi * 100, 0.05), (2 * np.pi * 600, 0.01), (2 * np.pi * 5000, 0.002))]
                 + [complex(-300.0, 150.0), complex(0.0, 2 * np.pi * 220)])


def _direct(rates, t):
    return np.exp(rates[:, None] * t[None, :])


@pytest.mark.parametrize('t', [np.arange(2000) / 20000.0, np.arange(-200, 1800) / 20000.0,
                               0.003 + np.arange(4000) / 50000.0])
def test_uniform_axis_matches_direct_exponentials(t):
    assert uniform_step_s(t) == pytest.approx(t[1] - t[0], rel=1e-12)
    got = exp_outer(RATES, t)
    # the step is the axis' first interval: its rounding (1e-16 of |t|) enters the phase once per
    # step, about 2e-12 after 2000 steps of a 5 kHz mode
    assert np.abs(got - _direct(RATES, t)).max() < 1e-11


def test_non_uniform_axis_and_growing_rates_are_evaluated_directly():
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 0.05, 500))
    assert uniform_step_s(t) == 0.0
    assert np.abs(exp_outer(RATES, t) - _direct(RATES, t)).max() < 1e-14
    t = np.arange(1000) / 20000.0
    growing = np.array([complex(40.0, 600.0)])
    assert np.array_equal(exp_outer(growing, t), _direct(growing, t))


@pytest.mark.parametrize('t', [np.arange(-300, 1700) / 20000.0, np.arange(1000) / 20000.0,
                               np.arange(-50, 0) / 20000.0,
                               np.random.default_rng(1).permutation(np.arange(-100, 900) / 20000.0)])
def test_causal_exponentials_hold_the_time_at_zero_before_the_start(t):
    got = causal_exp_outer(RATES, t)
    assert np.abs(got - _direct(RATES, np.maximum(t, 0.0))).max() < 1e-12


def test_a_prefix_of_an_axis_gives_the_same_exponentials():
    """Predictions over a shorter horizon reuse the longer one's numbers bit for bit."""
    t = np.arange(2000) / 20000.0
    np.testing.assert_array_equal(exp_outer(RATES, t[:600]), exp_outer(RATES, t)[:, :600])
