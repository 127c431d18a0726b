"""The departure threshold's false-alarm rate, checked by Monte Carlo on Gaussian noise.

The onset picker fits a line to a baseline of n_b samples, takes a MAD sigma of
its residuals and calls a departure at the first run of m scanned samples
beyond k sigma_hat sqrt(1 + leverage). ``departure_sigma`` chooses k for a
wanted false-departure rate per scan; here the rate is counted on simulated
noise, the same test the picker runs, with nothing from the threshold's
derivation (chi approximation of the MAD, run averaging) reused.
"""
import numpy as np
import pytest

from racket_impact_ros.signal.run_threshold import departure_sigma
from racket_impact_ros.signal.window_math import autocorr_time


def _false_run_rate(k: float, n_b: int, n_scan: int, run: int, noise: np.ndarray) -> float:
    """Fraction of noise rows (n_b baseline + n_scan scanned samples each) with a false departure."""
    x = np.arange(n_b + n_scan, dtype=float)
    xb = x[:n_b]
    base = noise[:, :n_b]
    slope = ((base - base.mean(1, keepdims=True)) @ (xb - xb.mean())) / np.sum((xb - xb.mean()) ** 2)
    line = base.mean(1, keepdims=True) + slope[:, None] * (x - xb.mean())
    resid = noise - line
    rb = resid[:, :n_b]
    sigma = 1.4826 * np.median(np.abs(rb - np.median(rb, 1, keepdims=True)), 1)
    lev = 1.0 / n_b + (x[n_b:] - xb.mean()) ** 2 / np.sum((xb - xb.mean()) ** 2)
    beyond = np.abs(resid[:, n_b:]) > k * sigma[:, None] * np.sqrt(1.0 + lev)
    runs = np.ones((noise.shape[0], n_scan - run + 1), bool)
    for j in range(run):
        runs &= beyond[:, j:n_scan - run + 1 + j]
    return float(np.mean(runs.any(1)))


@pytest.mark.parametrize('n_b, n_scan, run', [(20, 13, 2), (80, 52, 2), (200, 130, 5)])
def test_white_noise_false_rate_is_the_wanted_one(n_b, n_scan, run):
    """5, 20 and 50 kHz picker geometry at a wanted rate of 1 %: the counted rate is within
    a factor of 1.6 of it (50 000 scans: the count's own spread is about 4.5 %)."""
    rng = np.random.default_rng(7)
    k = departure_sigma(n_scan, run, n_b, 0.01)
    rate = _false_run_rate(k, n_b, n_scan, run, rng.normal(size=(50_000, n_b + n_scan)))
    assert 0.01 / 1.6 < rate < 0.01 * 1.6, (k, rate)


def test_a_fixed_four_sigma_is_not_a_fixed_rate():
    """Why k depends on the baseline's length: at 4 sigma the 5 kHz geometry (a sigma from 20
    samples) departs falsely over ten times as often as the 20 kHz one (80 samples)."""
    rng = np.random.default_rng(8)
    low = _false_run_rate(4.0, 20, 13, 2, rng.normal(size=(50_000, 33)))
    high = _false_run_rate(4.0, 80, 52, 2, rng.normal(size=(50_000, 132)))
    assert low > 10 * high, (low, high)
    assert departure_sigma(13, 2, 20, 1e-4) > departure_sigma(52, 2, 80, 1e-4) + 1.0


def test_correlated_noise_does_not_raise_the_rate():
    """An oversampled sensor: AR(1) noise, phi = 0.6 (correlation time 4 samples), the 50 kHz
    geometry. Neighbours cross together: the white-noise k departs falsely far more often
    than wanted; with the measured correlation time the rate is at most the wanted 1 %
    (the effective-sample rule is conservative here: some 1e-4)."""
    rng = np.random.default_rng(9)
    n_b, n_scan, run, phi = 200, 130, 5, 0.6
    e = rng.normal(size=(30_000, n_b + n_scan + 200))
    ar = np.empty_like(e)
    ar[:, 0] = e[:, 0]
    for j in range(1, e.shape[1]):      # test-side generator only
        ar[:, j] = phi * ar[:, j - 1] + np.sqrt(1 - phi ** 2) * e[:, j]
    noise = ar[:, 200:]
    tau = float(np.median([autocorr_time(np.ascontiguousarray(r[:n_b])) for r in noise[:400]]))
    rate = _false_run_rate(departure_sigma(n_scan, run, n_b, 0.01, tau), n_b, n_scan, run, noise)
    white = _false_run_rate(departure_sigma(n_scan, run, n_b, 0.01), n_b, n_scan, run, noise)
    assert 2.5 < tau < 6.0, tau
    assert rate <= 0.01, (tau, rate)
    assert white > 5 * 0.01, (white, rate)


def test_correlation_time_matches_the_estimators_kernel_and_the_ar1_closed_form():
    """The numpy correlation time (detection) equals the compiled one of the estimator on the
    same data, and on long AR(1) noise approaches (1 + phi) / (1 - phi)."""
    from racket_impact_ros.signal.run_threshold import correlation_time
    rng = np.random.default_rng(10)
    for n in (8, 40, 201):
        x = rng.normal(size=n).cumsum() * 0.1 + rng.normal(size=n)
        assert correlation_time(x) == pytest.approx(autocorr_time(x), rel=1e-12)
    phi, e = 0.5, rng.normal(size=8_000)
    ar = np.empty_like(e)
    ar[0] = e[0]
    for j in range(1, e.size):
        ar[j] = phi * ar[j - 1] + e[j]
    assert correlation_time(ar) == pytest.approx((1 + phi) / (1 - phi), rel=0.1)


@pytest.mark.parametrize('n_b', [4, 6, 10])
def test_a_baseline_of_a_few_samples_gets_the_strictest_threshold(n_b):
    """With a handful of baseline samples the MAD sigma can be near zero, and no k in the
    bracket reaches 1e-4 false departures: the threshold is the bracket's top, not an error,
    and it does not fall as the baseline shrinks."""
    k = departure_sigma(100, 2, n_b, 1e-4)
    assert np.isfinite(k) and k == departure_sigma(100, 2, 4, 1e-4)
    assert k >= departure_sigma(100, 2, 20, 1e-4)
