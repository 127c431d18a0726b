"""Small numerical helpers of the inverse estimate on sampled windows: integration,
sample rates, runs of a mask, residual correlation time (compiled by numba, cached on
disk), the zero-phase low-pass. No ROS imports."""
from __future__ import annotations

import math
from typing import Any, Callable, Dict, List, Tuple, Union

import numpy as np
import scipy.signal as sps
from numba import njit


def cumtrapz(a: np.ndarray, dt: Union[float, np.ndarray]) -> np.ndarray:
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


def clipped_samples(a: np.ndarray, good: np.ndarray, saturation_run: int) -> np.ndarray:
    """Samples clipped at the sensor's range (bool per sample of ``a``, m/s^2; ``good``: the
    finite ones): the window's extreme value, standing far above the window's typical level,
    taken by at least ``saturation_run`` samples (a clipped signal sits exactly on the rail;
    a real peak is reached once). At low rates a clipped peak may be a single sample, so the
    samples need not be consecutive. Windows of fewer than 16 good samples: none."""
    out = np.zeros(a.size, dtype=bool)
    ag = a[good]
    if ag.size < 16:
        return out
    runs = []
    for extreme in (float(ag.max()), float(ag.min())):
        tol = 1e-6 * abs(extreme) + 1e-12
        at = good & (np.abs(a - extreme) <= tol)
        if int(at.sum()) >= saturation_run:
            runs.append((extreme, at))
    if not runs:
        return out     # no extreme is held: nothing is clipped (the medians are not needed)
    med = float(np.median(ag))
    head = ag[:max(8, ag.size // 8)]  # the quiet lead-in (a window can be mostly clipped)
    spread = min(float(np.median(np.abs(ag - med))), float(np.median(np.abs(head - np.median(head))))) + 1e-12
    for extreme, at in runs:
        if abs(extreme - med) >= 5.0 * spread:
            out |= at
    return out


def sampled_band_limited(model: Callable[[np.ndarray], Dict[str, np.ndarray]], t_s: np.ndarray, rate_hz: float,
                         pass_fraction: float, order: int = 4, oversampling: int = 40,
                         pad_s: float = 0.05) -> Dict[str, np.ndarray]:
    """A continuous-time model's outputs as a sensor sampling at ``rate_hz`` records them:
    ``model(t) -> {name: values}`` (t in s) evaluated ``oversampling`` times finer than the
    rate over ``t_s`` padded by ``pad_s`` (s) either side, low-passed (zero-phase Butterworth
    of ``order``, cut-off ``pass_fraction`` x rate; unit gain at DC keeps a pulse's area),
    then interpolated at ``t_s`` (s). Sampling the model directly would fold its content
    above the band (frame modes of several hundred Hz at 500 Hz) into the samples."""
    t = np.asarray(t_s, dtype=np.float64)
    fine_rate = oversampling * float(rate_hz)
    fine = np.arange(t[0] - pad_s, t[-1] + pad_s, 1.0 / fine_rate)
    sos = sps.butter(int(order), pass_fraction * float(rate_hz), fs=fine_rate, output='sos')
    return {name: np.interp(t, fine, sps.sosfiltfilt(sos, np.asarray(values, dtype=np.float64)))
            for name, values in model(fine).items()}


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
    them once. The passes are compiled (``_filtfilt``) with scipy's own recursion (direct
    form II transposed, the same operations in the same order), hence the same numbers;
    scipy's argument checks and copies had been most of its time on a window of some 650
    samples. ValueError when x is not longer than the extension, as sosfiltfilt."""
    n_sections = sos.shape[0]
    edge = 3 * (2 * n_sections + 1 - min(int(np.sum(sos[:, 2] == 0)), int(np.sum(sos[:, 5] == 0))))
    if x.shape[0] <= edge:
        raise ValueError(f'The length of the input vector x must be greater than padlen, which is {edge}.')
    sections = np.ascontiguousarray(sos, dtype=np.float64)
    state = np.ascontiguousarray(zi, dtype=np.float64).reshape(n_sections, 2)
    return _filtfilt(sections, state, np.ascontiguousarray(x, dtype=np.float64), edge)


@njit(cache=True, nogil=True)
def _sos_pass(sos: np.ndarray, state: np.ndarray, x: np.ndarray, reverse: bool) -> np.ndarray:
    """One pass of the second-order sections over x (forwards, or backwards with the output
    in x's order), from ``state`` (n_sections, 2; modified): scipy's ``_sosfilt`` step."""
    n = x.size
    y = np.empty(n)
    for j in range(n):
        i = n - 1 - j if reverse else j
        x_cur = x[i]
        for s in range(sos.shape[0]):
            x_new = sos[s, 0] * x_cur + state[s, 0]
            state[s, 0] = sos[s, 1] * x_cur - sos[s, 4] * x_new + state[s, 1]
            state[s, 1] = sos[s, 2] * x_cur - sos[s, 5] * x_new
            x_cur = x_new
        y[i] = x_cur
    return y


@njit(cache=True, nogil=True)
def _filtfilt(sos: np.ndarray, zi: np.ndarray, x: np.ndarray, edge: int) -> np.ndarray:
    """sosfiltfilt's steps: odd extension by ``edge`` samples at each end, a forward pass
    from zi x the first extended sample, a backward pass from zi x the last output, the
    extension cut off."""
    n = x.size
    ext = np.empty(n + 2 * edge)
    for i in range(edge):
        ext[i] = 2.0 * x[0] - x[edge - i]
        ext[edge + n + i] = 2.0 * x[n - 1] - x[n - 2 - i]
    ext[edge:edge + n] = x
    y = _sos_pass(sos, zi * ext[0], ext, False)
    y = _sos_pass(sos, zi * y[y.size - 1], y, True)
    return y[edge:edge + n].copy()
