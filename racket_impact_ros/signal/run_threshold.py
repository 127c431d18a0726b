"""Constant-false-alarm threshold for a run of samples beyond a noise band.

The onset picker calls a departure from the pre-impact baseline at the first
run of ``run`` consecutive residuals beyond +-k sigma_hat, anywhere among
``n_scan`` scanned samples. Two things make a fixed k (say 4 or 6) give a
false-alarm rate that depends on the sample rate:

- sigma_hat comes from the baseline's own residuals (n_b samples: 80 at
  20 kHz over 4 ms, 20 at 5 kHz). A robust (MAD) sigma from n_b Gaussian
  samples has the spread of a chi variable with about 0.37 n_b degrees of
  freedom (asymptotic relative variance 1.36 / n_b), and the run test's false
  alarms come mostly from the impacts whose sigma_hat happened to be low, where
  every sample of the run is more likely to cross: the probability must be
  averaged over sigma_hat *after* raising it to the run length.
- the residual of a sample beyond the baseline fit has the variance of a
  regression prediction, sigma^2 (1 + h) with h the leverage of the fit; the
  caller scales each sample's threshold by sqrt(1 + h).

``departure_sigma`` returns the k for which the expected number of false runs
per scan is ``false_rate`` for white Gaussian noise: solve
n_scan * E_s[(2 Phi(-k s))^run] = false_rate, s = sigma_hat / sigma.
Correlated noise (an oversampled sensor behind its anti-alias filter) is
counted in independent samples, n / corr_time; this is conservative (an AR(1)
noise of correlation time 4 departs some 100 times less often than asked) but
never optimistic, where a white-noise k would depart many times more often.
"""
from __future__ import annotations

import functools

import numpy as np
from scipy import optimize, special, stats

#: MAD-sigma degrees of freedom per sample (chi approximation, 1 / (2 * 1.36)).
MAD_DOF_PER_SAMPLE = 0.37

#: bracket of the threshold k (sigmas): log_rate falls monotonically over it
K_MIN, K_MAX = 1.0, 60.0

_S_NODES = 801


def correlation_time(x: np.ndarray) -> float:
    """Integrated autocorrelation time of ``x`` in samples: 1 + 2 * the sum of the
    autocorrelations up to the first non-positive lag, over lags below n / 2, at most
    n / 4 (the definition of ``window_math.autocorr_time``, here in numpy, so that
    detection does not load the estimator's compiled kernels)."""
    n = x.shape[0]
    if n < 8:
        return 1.0
    d = x - x.mean()
    var = float(d @ d)
    if var <= 0:
        return 1.0
    acf = np.correlate(d, d, 'full')[n:n + n // 2 - 1] / var    # lags 1 .. n // 2 - 1
    stop = np.flatnonzero(acf <= 0)
    total = 1.0 + 2.0 * float(np.sum(acf[:stop[0] if stop.shape[0] else acf.shape[0]]))
    return min(max(total, 1.0), n / 4.0)


def departure_sigma(n_scan: int, run: int, n_baseline: int, false_rate: float, corr_time: float = 1.0) -> float:
    """Threshold k (in units of the estimated sigma) for ``false_rate`` false runs per scan.

    ``n_scan``: samples scanned; ``run``: consecutive samples a departure needs;
    ``n_baseline``: samples the MAD sigma and the baseline line come from;
    ``false_rate``: expected false departures per scan (dimensionless, 0-1);
    ``corr_time``: the noise's integrated autocorrelation time (samples). Correlated
    noise counts as n / corr_time independent samples and a run as run / corr_time
    of them (at least one): an oversampled sensor's neighbours cross together.
    """
    tau = max(round(float(corr_time), 1), 1.0)
    return _departure_sigma(round(max(n_scan, 1) / tau, 1), round(max(run / tau, 1.0), 2),
                            round(max(n_baseline - 2, 1) / tau, 1), float(false_rate))


@functools.lru_cache(maxsize=1024)
def _departure_sigma(n_scan: float, run: float, n_fit: float, false_rate: float) -> float:
    """k for effective (independent-sample) counts; memoised, a session has few distinct ones."""
    dof = max(MAD_DOF_PER_SAMPLE * n_fit, 1.0)
    # s = sigma_hat / sigma ~ sqrt(chi2_dof / dof): its density on a fine grid (midpoint rule)
    top = 1.0 + 12.0 / np.sqrt(dof)
    s = (np.arange(_S_NODES) + 0.5) * (top / _S_NODES)
    w = stats.chi2.pdf(dof * s ** 2, dof) * 2.0 * dof * s
    w /= w.sum()

    def log_rate(k: float) -> float:
        p = special.erfc(k * s / np.sqrt(2.0)) ** run          # 2 Phi(-k s) = erfc(k s / sqrt 2)
        return float(np.log(n_scan * (w @ p) + 1e-300))

    target = np.log(false_rate)
    if log_rate(K_MIN) <= target:           # even k = K_MIN is rare enough
        return K_MIN
    if log_rate(K_MAX) > target:
        # a baseline of a few samples: its sigma may come out near zero, so that no k in the
        # bracket reaches the wanted rate; the strictest one leaves such a scan to find
        # only departures far beyond any noise
        return K_MAX
    return float(optimize.brentq(lambda k: log_rate(k) - target, K_MIN, K_MAX, xtol=1e-10))
