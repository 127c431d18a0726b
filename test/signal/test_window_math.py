"""The residual correlation time (``window_math.autocorr_time``) against its definition
written out with numpy, and against the closed form of a first-order autoregressive
process; the band-limited sampling of a model (``sampled_band_limited``) on sinusoids and a
half-sine pulse."""
import numpy as np
import pytest

from racket_impact_ros.signal.window_math import autocorr_time, sampled_band_limited


def reference_time(r: np.ndarray) -> float:
    """1 + 2 sum of the autocorrelations up to the first non-positive lag (< n/2), capped at n/4."""
    n = r.size
    d = r - r.mean()
    acf = np.correlate(d, d, 'full')[n - 1:] / (d @ d)
    total = 1.0
    for lag in range(1, n // 2):
        if acf[lag] <= 0:
            break
        total += 2.0 * acf[lag]
    return min(max(total, 1.0), n / 4.0)


def ar1(phi: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0] / np.sqrt(1.0 - phi ** 2)
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    return x


def test_matches_the_definition_on_short_windows():
    for seed in range(6):
        r = ar1(0.15 * seed, 70, seed)
        assert abs(autocorr_time(r) - reference_time(r)) < 1e-12


def test_first_order_autoregression_closed_form():
    # tau = (1 + phi) / (1 - phi) for x_i = phi x_(i-1) + e_i
    for phi in (0.0, 0.5, 0.8):
        estimates = [autocorr_time(ar1(phi, 20000, seed)) for seed in range(8)]
        expected = (1.0 + phi) / (1.0 - phi)
        assert abs(np.mean(estimates) - expected) < 0.1 * expected + 0.05


def test_degenerate_inputs():
    assert autocorr_time(np.ones(50)) == 1.0
    assert autocorr_time(np.arange(5.0)) == 1.0
    # a slow ramp is correlated over the whole window: capped at n / 4
    assert autocorr_time(np.linspace(0.0, 1.0, 64)) == 16.0


def test_sampled_band_limited_keeps_the_band_and_the_area_and_drops_what_would_alias():
    rate = 500.0
    t = np.arange(-0.01, 0.05, 1.0 / rate)

    def model(tt):
        pulse = np.where((tt >= 0) & (tt <= 0.0045), np.sin(np.pi * np.clip(tt, 0, 0.0045) / 0.0045), 0.0)
        return {'slow': np.sin(2 * np.pi * 20.0 * tt), 'fast': np.sin(2 * np.pi * 400.0 * tt), 'pulse': pulse}
    out = sampled_band_limited(model, t, rate, 0.45)
    np.testing.assert_allclose(out['slow'], np.sin(2 * np.pi * 20.0 * t), atol=0.01)   # well inside the band
    assert np.max(np.abs(out['fast'])) < 0.01           # 400 Hz would alias to 100 Hz at 500 Hz
    assert np.max(np.abs(np.sin(2 * np.pi * 400.0 * t))) > 0.5
    # a 4.5 ms pulse keeps its area (2 T / pi) on the coarse samples
    assert np.trapezoid(out['pulse'], t) == pytest.approx(2 * 0.0045 / np.pi, rel=0.02)
