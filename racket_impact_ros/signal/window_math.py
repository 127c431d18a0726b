"""Small numerical helpers of the inverse estimate on sampled windows: integration,
sample rates, runs of a mask, residual correlation time (compiled by numba, cached on
disk), the zero-phase low-pass. No ROS imports."""
from __future__ import annotations

import math
from typing import Any, List, Tuple

import numpy as np
import scipy.signal as sps
from numba import njit


def cumtrapz(a: np.ndarray, dt) -> np.ndarray:
    """Cumulative trapezoidal integral along the last axis, starting at 0
    (dt: a scalar step or the (N-1,) steps)."""
    a = np.asarray(a, dtype=float)
    out = np.zeros_like(a)
    out[..., 1:] = np.cumsum(0.5 * (a[..., 1:] + a[..., :-1]) * dt, axis=-1)
    return out


def valid_rate(fs_hz: Any) -> bool:
    """Whether ``fs_hz`` is a usable sample rate (a finite number > 0 Hz)."""
    try:
        fs = float(fs_hz)
    except (TypeError, ValueError):
        return False
    return math.isfinite(fs) and fs > 0


def sample_rate_hz(fs_given: Any, times_s: np.ndarray) -> float:
    """The given rate (Hz) if usable, else the inverse median spacing of the finite
    ``times_s`` (s); NaN when neither gives one."""
    if valid_rate(fs_given):
        return float(fs_given)
    steps = np.diff(times_s[np.isfinite(times_s)])
    dt = float(np.median(steps)) if steps.size else math.nan
    return 1.0 / dt if dt > 0 else math.nan


def true_runs(mask: np.ndarray) -> List[Tuple[int, int]]:
    """(start, stop) index pairs of the True runs of a boolean array."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.nonzero(d == 1)[0].tolist(), np.nonzero(d == -1)[0].tolist()))


@njit(cache=True, nogil=True)
def autocorr_time(r: np.ndarray) -> float:
    """Integrated autocorrelation time in samples: 1 + 2 * sum of the
    initial positive autocorrelations (Geyer's initial positive sequence), over
    the lags below n / 2, at most n / 4. The sums are direct (the sequence
    usually ends within a few dozen lags of a window of some 70 residuals: this
    is cheaper than the transform, and compiled, as the fit calls it about ten
    times per impact)."""
    n = r.size
    if n < 8:
        return 1.0
    mean = 0.0
    for i in range(n):
        mean += r[i]
    mean /= n
    d = r - mean
    var = 0.0
    for i in range(n):
        var += d[i] * d[i]
    if var <= 0:
        return 1.0
    total = 1.0
    for lag in range(1, n // 2):
        acc = 0.0
        for i in range(n - lag):
            acc += d[i] * d[i + lag]
        if acc <= 0:
            break
        total += 2.0 * acc / var
    return min(max(total, 1.0), n / 4.0)


def zero_phase_filter(sos: np.ndarray, zi: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, x)`` of a 1-D ``x`` (its default odd extension of
    3 x the filter's taps at each end) with the steady-state initial conditions ``zi`` =
    ``scipy.signal.sosfilt_zi(sos)`` given, so that a filter used on every window computes
    them once: the same steps and calls as sosfiltfilt, hence the same numbers (about half
    of its time was zi and argument checks). ValueError when x is not longer than the
    extension, as sosfiltfilt."""
    n_sections = sos.shape[0]
    edge = 3 * (2 * n_sections + 1 - min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0))))
    if x.shape[0] <= edge:
        raise ValueError(f'The length of the input vector x must be greater than padlen, which is {edge}.')
    ext = np.concatenate((2 * x[:1] - x[edge:0:-1], x, 2 * x[-1:] - x[-2:-(edge + 2):-1]))
    zi = zi.reshape(n_sections, 2)
    y, _ = sps.sosfilt(sos, ext, zi=zi * ext[:1])
    y, _ = sps.sosfilt(sos, y[::-1], zi=zi * y[-1:])
    return y[::-1][edge:-edge]
