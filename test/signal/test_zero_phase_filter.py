"""``window_math.zero_phase_filter`` (the inverse estimate's low-pass with its initial
conditions computed once per filter) against scipy's own ``sosfiltfilt``: the same numbers,
bit for bit, for the estimator's filters at 1-50 kHz, and the same refusal of a window
shorter than the padding."""
import numpy as np
import pytest
import scipy.signal as sps

from racket_impact_ros.signal.window_math import zero_phase_filter


@pytest.mark.parametrize('fs_hz, fc_hz, order', [(20000.0, 1000.0, 2), (1000.0, 450.0, 2), (5000.0, 1000.0, 4),
                                                  (50000.0, 1000.0, 2), (2000.0, 300.0, 1)])
def test_zero_phase_filter_is_sosfiltfilt(fs_hz, fc_hz, order):
    sos = sps.butter(order, fc_hz, btype='low', fs=fs_hz, output='sos')
    zi = sps.sosfilt_zi(sos)
    rng = np.random.default_rng(int(fs_hz) + order)
    for n in (8, 16, 40, 650, 3000):
        x = rng.normal(size=n).cumsum() + 9.81
        try:
            expected = sps.sosfiltfilt(sos, x)
        except ValueError:
            with pytest.raises(ValueError):
                zero_phase_filter(sos, zi, x)
            continue
        np.testing.assert_array_equal(zero_phase_filter(sos, zi, x), expected)
