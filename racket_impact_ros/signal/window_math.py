"""Small numerical helpers of the inverse estimate on sampled windows: integration,
sample rates, runs of a mask, residual correlation time. No ROS imports."""
from __future__ import annotations

import math
from typing import Any, List, Tuple

import numpy as np
import scipy.signal as sps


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


def autocorr_time(r: np.ndarray) -> float:
    """Integrated autocorrelation time in samples: 1 + 2 * sum of the
    initial positive autocorrelations (Geyer's initial positive sequence)."""
    n = r.size
    if n < 8:
        return 1.0
    r = r - r.mean()
    var = float(np.dot(r, r))
    if var <= 0:
        return 1.0
    nfft = 1 << int(math.ceil(math.log2(2 * n)))
    spec = np.fft.rfft(r, nfft)
    acf = np.fft.irfft(spec * np.conj(spec), nfft)[:n // 2] / var
    lags = acf[1:]
    ended = lags <= 0
    initial = lags[:int(np.argmax(ended))] if ended.any() else lags   # up to the first non-positive lag
    total = 1.0 + 2.0 * float(np.sum(initial))
    return float(min(max(total, 1.0), n / 4.0))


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
