"""Bending-wave front travel against the finite-element beam's own dispersion."""
import math

import numpy as np
import pytest

from racket_impact_ros.model.bending_wave import (WaveTravel, dispersion_coefficient_m2ps, group_velocity_mps)
from racket_impact_ros.sim.beam import assemble_bending, free_modes


def test_group_velocity_matches_finite_element_dispersion():
    """Group velocity d omega / d k from the consecutive free-free modes of a long FE beam
    (k_n spaced pi/L apart) equals 2 (EI/mu)^(1/4) sqrt(omega) from 1 to 20 kHz."""
    ei, mu, length, n_el = 280.0, 0.5, 4.0, 800
    nodes = np.linspace(0.0, length, n_el + 1)
    k, m = assemble_bending(nodes, [ei] * n_el, [mu] * n_el)
    omega = free_modes(k, m)[0][2:]            # flexible modes, ascending
    c = dispersion_coefficient_m2ps(ei, mu)
    f = omega / (2 * math.pi)
    checked = 0
    for i in range(1, omega.shape[0] - 1):
        if not 1000.0 <= f[i] <= 20000.0:
            continue
        c_fe = (omega[i + 1] - omega[i - 1]) / (2 * math.pi / length)
        assert c_fe == pytest.approx(group_velocity_mps(c, f[i]), rel=0.01), f[i]
        checked += 1
    assert checked > 30


def test_delay_uses_the_slower_of_bandwidth_and_sampling():
    w = WaveTravel(distance_m=0.3, spread_m=0.1, coefficient_m2ps=20.0, bandwidth_hz=10000.0)
    assert w.front_frequency_hz(50000.0) == 10000.0
    assert w.front_frequency_hz(5000.0) == pytest.approx(2250.0)
    # the front of a narrower band travels slower: sqrt(10 kHz / 2.25 kHz) times later
    assert w.delay_s(5000.0) / w.delay_s(50000.0) == pytest.approx(math.sqrt(10000.0 / 2250.0))
    assert 0 < w.sigma_s(20000.0) < w.delay_s(20000.0)


@pytest.mark.parametrize('field, value', [('distance_m', -0.1), ('coefficient_m2ps', 0.0), ('bandwidth_hz', math.nan),
                                          ('spread_m', True)])
def test_invalid_wave_travel_names_field(field, value):
    args = dict(distance_m=0.3, spread_m=0.1, coefficient_m2ps=20.0, bandwidth_hz=10000.0)
    args[field] = value
    with pytest.raises(ValueError, match=field):
        WaveTravel(**args)
