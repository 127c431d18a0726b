"""Per-impact comparison of a predicted and a measured shock waveform.

Pure numpy/scipy, no ROS imports. Both waveforms are 1-D shock-axis
accelerations (m/s^2) at the same sample rate ``fs``, aligned on the impact
onset, which lies ``pre_trigger_s`` after their first sample (onset index
i0 = round(pre_trigger_s * fs)). Waveforms of unequal length are cut to the
shorter one.

Processing
----------
* Baseline: the median of the pre-trigger samples (gravity, bias) of each
  waveform is subtracted before everything except the peak values, which
  are taken from the waveforms as given (like the truth record's
  ``peak_accel_mps2``).
* NaN samples (dropouts) are filled by linear interpolation when they are at
  most ``max_nan_fraction`` of a waveform; a waveform that is None, empty,
  all NaN or has more NaNs counts as missing. With one waveform missing the
  figures of the other are still given, every comparison field is None and
  ``reason`` says why.
* Post-onset window: samples i0 .. end. Residual vibration: from
  onset + ``contact_s`` (6 ms by default: after ball contact) to the end.

Schema (``compare_waveforms`` returns this dict; plain floats, ints, bools,
lists or None, ready for ``json.dumps``; every non-finite number is None)
------------------------------------------------------------------------
schema, version            'racket_impact/comparison', 1
ok                         bool, all comparison fields computed
reason                     str or None, why something is None
fs_hz                      sample rate
n_samples                  samples compared (after cutting to equal length)
pre_trigger_s              onset time after the first sample
window_s                   post-onset window duration
contact_s                  residual start after onset
baseline_{p,m}_mps2        subtracted pre-trigger median
nan_fraction_{p,m}         fraction of samples that were NaN (filled)
peak_{p,m}_mps2            signed sample value of max |a| after onset
time_of_peak_{p,m}_s       its time after onset
peak_error_mps2            |peak_p| - |peak_m| (> 0: prediction too high)
peak_error_rel             peak_error_mps2 / |peak_m|
peak_sign_match            bool, both peaks of the same sign
time_of_peak_error_s       time_of_peak_p - time_of_peak_m
lag_s                      lag maximising the cross-correlation, |lag| <=
                           max_lag_s, sub-sample (parabolic); > 0: the
                           prediction is late, p(t) ~ m(t - lag)
lag_at_bound               bool, the maximum is at +-max_lag_s (not refined)
xcorr_coefficient          cross-correlation at lag / sqrt(E_p E_m)
nrmse                      after aligning p by lag (4-point Lagrange
                           fractional delay): RMS(p - m) / RMS(m) over the
                           post-onset window (minus the few edge samples
                           the shift leaves undefined)
correlation                Pearson correlation of aligned p and m, same window
decay_time_{p,m}_s         fitted time for the residual envelope to fall
                           20 dB (see comfort.decay_time)
decay_rate_{p,m}_per_s     fitted exponential decay rate (zeta*omega for a mode)
dominant_frequency_{p,m}_hz  spectral peak of the residual (boxcar window,
                           2x zero padding, log-parabolic interpolation)
wh_rms_{p,m}_mps2          ISO 5349-1 W_h weighted RMS over the post-onset
                           window (pre-trigger as filter lead-in)
wh_peak_{p,m}_mps2         max |a_w| over that window
wh_rmq_{p,m}_mps2          root-mean-quad of a_w
wh_vdv_{p,m}_mps175        (integral a_w^4 dt)^(1/4), m/s^1.75
wh_energy_{p,m}_m2ps3      integral a_w^2 dt, (m/s^2)^2 s
band_edges_hz              [[lo, hi], ...]
band_energy_{p,m}_m2ps3    [integral a^2 dt per band] over the post-onset window

({p,m} stands for ``predicted`` / ``measured``, e.g. ``peak_measured_mps2``.)
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Dict, Mapping, Optional, Sequence, Tuple

import numpy as np
from scipy import fft as sfft

from . import comfort

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = ['compare_waveforms', 'compare_impact', 'comparison_keys', 'SCHEMA', 'VERSION',
           'DEFAULT_CONTACT_S', 'fractional_shift', 'xcorr_lag']

SCHEMA = 'racket_impact/comparison'
VERSION = 1
DEFAULT_CONTACT_S = 0.006
_SIDES = ('predicted', 'measured')
_SIDE_FIELDS = ('baseline_{}_mps2', 'nan_fraction_{}', 'peak_{}_mps2',
                'time_of_peak_{}_s', 'decay_time_{}_s', 'decay_rate_{}_per_s',
                'dominant_frequency_{}_hz', 'wh_rms_{}_mps2', 'wh_peak_{}_mps2',
                'wh_rmq_{}_mps2', 'wh_vdv_{}_mps175', 'wh_energy_{}_m2ps3',
                'band_energy_{}_m2ps3')
_PAIR_FIELDS = ('peak_error_mps2', 'peak_error_rel', 'peak_sign_match',
                'time_of_peak_error_s', 'lag_s', 'lag_at_bound',
                'xcorr_coefficient', 'nrmse', 'correlation')
_META_FIELDS = ('schema', 'version', 'ok', 'reason', 'fs_hz', 'n_samples',
                'pre_trigger_s', 'window_s', 'contact_s', 'band_edges_hz')


def comparison_keys() -> Tuple[str, ...]:
    """Every key of a comparison record, in schema order."""
    side = tuple(f.format(s) for f in _SIDE_FIELDS for s in _SIDES)
    return _META_FIELDS + side + _PAIR_FIELDS


def _num(v) -> Optional[float]:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def _clean(x, name: str, max_nan_fraction: float):
    """(array or None, nan_fraction or None, reason or None)."""
    if x is None:
        return None, None, f'{name} waveform missing'
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 1:
        a = np.squeeze(a)
        if a.ndim != 1:
            return None, None, f'{name} waveform is not 1-D'
    if a.size == 0:
        return None, None, f'{name} waveform empty'
    bad = ~np.isfinite(a)
    nbad = int(bad.sum())
    frac = nbad / a.size
    if nbad == a.size:
        return None, 1.0, f'{name} waveform all NaN'
    if frac > max_nan_fraction:
        return None, frac, f'{name} waveform {frac:.0%} NaN'
    if nbad:
        a = a.copy()
        good = np.flatnonzero(~bad)
        a[bad] = np.interp(np.flatnonzero(bad), good, a[good])
    return a, frac, None


def xcorr_lag(p: np.ndarray, m: np.ndarray, max_lag: int) -> Tuple[float, float, bool]:
    """Lag (samples, float) in [-max_lag, max_lag] maximising
    r[k] = sum_n m[n] p[n + k], parabolically refined; also r at the lag
    normalised by sqrt(sum p^2 sum m^2) and whether it sits at a bound.
    > 0: ``p`` is late with respect to ``m``. Vectorised over leading axes
    is not needed here: 1-D inputs of equal length."""
    n = p.shape[-1]
    max_lag = int(max(0, min(max_lag, n - 1)))
    nfft = sfft.next_fast_len(n + max_lag + 1, real=True)
    r_full = sfft.irfft(np.conj(sfft.rfft(m, nfft)) * sfft.rfft(p, nfft), nfft)
    r = np.concatenate([r_full[nfft - max_lag:], r_full[:max_lag + 1]]) if max_lag else r_full[:1]
    k = int(np.argmax(r))
    at_bound = max_lag > 0 and (k == 0 or k == r.size - 1)
    delta = 0.0
    rk = r[k]
    if 0 < k < r.size - 1:
        den = r[k - 1] - 2.0 * r[k] + r[k + 1]
        if den < 0:
            delta = float(np.clip(0.5 * (r[k - 1] - r[k + 1]) / den, -0.5, 0.5))
            rk = r[k] - 0.25 * (r[k - 1] - r[k + 1]) * delta
    norm = math.sqrt(float(p @ p) * float(m @ m))
    coef = rk / norm if norm > 0 else float('nan')
    return (k - max_lag) + delta, float(coef), bool(at_bound)


def fractional_shift(p: np.ndarray, lag: float) -> Tuple[np.ndarray, np.ndarray]:
    """q[n] = p(n + lag) by 4-point (cubic) Lagrange interpolation.

    Returns (q, valid) where ``valid`` is the boolean mask of samples whose
    taps lie inside ``p`` (q is 0 elsewhere); an integer lag is an exact
    shift."""
    n = p.shape[-1]
    k = int(math.floor(lag))
    mu = float(lag) - k
    if mu == 0.0:
        taps, coef = (0,), (1.0,)
    else:
        taps = (-1, 0, 1, 2)
        coef = (-mu * (mu - 1.0) * (mu - 2.0) / 6.0,
                (mu + 1.0) * (mu - 1.0) * (mu - 2.0) / 2.0,
                -(mu + 1.0) * mu * (mu - 2.0) / 2.0,
                (mu + 1.0) * mu * (mu - 1.0) / 6.0)
    b = abs(k) + 2
    pp = np.zeros(n + 2 * b)
    pp[b:b + n] = p
    q = np.zeros(n)
    for t, c in zip(taps, coef):
        q += c * pp[b + k + t:b + k + t + n]
    idx = np.arange(n) + k
    valid = (idx + taps[0] >= 0) & (idx + taps[-1] <= n - 1)
    q[~valid] = 0.0
    return q, valid


def _side_figures(a2: np.ndarray, raw2: np.ndarray, fs: float, i0: int,
                  r0: int, bands, noise) -> Dict[str, list]:
    """Figures of each row (waveform) of the baseline-removed ``a2`` (k, n)."""
    k, n = a2.shape
    post = raw2[:, i0:]
    ip = np.argmax(np.abs(post), axis=1)
    out: Dict[str, list] = {
        'peak': [float(post[j, ip[j]]) for j in range(k)],
        'time_of_peak': [float(ip[j] / fs) for j in range(k)],
    }
    whm = comfort.wh_metrics(a2, fs, start_index=i0)
    out['wh_rms'] = list(whm.rms_mps2)
    out['wh_peak'] = list(whm.peak_mps2)
    out['wh_rmq'] = list(whm.rmq_mps2)
    out['wh_vdv'] = list(whm.vdv_mps175)
    out['wh_energy'] = list(whm.energy_m2ps3)
    be = comfort.band_energy(a2[:, i0:], fs, bands)
    out['band_energy'] = [[_num(v) for v in row] for row in be]
    if n - r0 >= 16:
        fd = comfort.dominant_frequency(a2[:, r0:], fs, window='boxcar',
                                       pad_factor=2)
        dec = comfort.decay_time(a2, fs, start_index=r0, noise_rms=noise,
                                 frequency_hz=fd)
        out['decay_time'] = list(dec.decay_time_s)
        out['decay_rate'] = list(dec.decay_rate_per_s)
        out['dominant_frequency'] = list(fd)
    else:
        out['decay_time'] = out['decay_rate'] = out['dominant_frequency'] = [None] * k
    return out


class _Prepared:
    """One impact's cleaned waveforms, ready for the figures."""
    __slots__ = ('rec', 'reasons', 'sides', 'raw2', 'a2', 'base', 'noise',
                 'i0', 'r0', 'max_lag_s')


def _prepare(predicted, measured, fs, pre_trigger_s, max_lag_s, contact_s,
             bands, max_nan_fraction):
    """(_Prepared, None) or (None, finished record)."""
    rec: Dict[str, Any] = {key: None for key in comparison_keys()}
    rec.update(schema=SCHEMA, version=VERSION, ok=False, fs_hz=fs,
               pre_trigger_s=float(pre_trigger_s), contact_s=float(contact_s),
               band_edges_hz=[[float(lo), float(hi)] for lo, hi in bands])
    reasons = []
    arrays = {}
    for side, x in zip(_SIDES, (predicted, measured)):
        a, frac, why = _clean(x, side, max_nan_fraction)
        rec[f'nan_fraction_{side}'] = _num(frac)
        if why:
            reasons.append(why)
        else:
            arrays[side] = a
    if not (fs > 0 and math.isfinite(fs)):
        rec['reason'] = 'invalid sample rate'
        return None, rec
    if not arrays:
        rec['reason'] = '; '.join(reasons)
        return None, rec
    n = min(a.size for a in arrays.values())
    i0 = int(round(pre_trigger_s * fs))
    rec['n_samples'] = n
    if i0 < 0 or i0 >= n:
        rec['reason'] = '; '.join(reasons + ['pre-trigger outside the waveform'])
        return None, rec
    rec['window_s'] = (n - i0) / fs
    pr = _Prepared()
    pr.rec, pr.reasons, pr.i0, pr.max_lag_s = rec, reasons, i0, max_lag_s
    pr.sides = [s for s in _SIDES if s in arrays]
    pr.raw2 = np.stack([arrays[s][:n] for s in pr.sides])
    if i0 > 0:
        pr.base = np.median(pr.raw2[:, :i0], axis=1)
        pr.noise = pr.raw2[:, :i0].std(axis=1)
    else:
        pr.base = np.zeros(len(pr.sides))
        pr.noise = np.zeros(len(pr.sides))
    pr.a2 = pr.raw2 - pr.base[:, None]
    pr.r0 = i0 + int(round(contact_s * fs))
    return pr, None


_SIDE_UNITS = (('peak', 'mps2'), ('time_of_peak', 's'), ('decay_time', 's'),
               ('decay_rate', 'per_s'), ('dominant_frequency', 'hz'),
               ('wh_rms', 'mps2'), ('wh_peak', 'mps2'), ('wh_rmq', 'mps2'),
               ('wh_vdv', 'mps175'), ('wh_energy', 'm2ps3'))


def _finish(pr: _Prepared, fig: Dict[str, list], row0: int, fs: float) -> Dict[str, Any]:
    rec = pr.rec
    sides = pr.sides
    for j, side in enumerate(sides):
        rec[f'baseline_{side}_mps2'] = _num(pr.base[j])
        for name, unit in _SIDE_UNITS:
            rec[f'{name}_{side}_{unit}'] = _num(fig[name][row0 + j])
        rec[f'band_energy_{side}_m2ps3'] = fig['band_energy'][row0 + j]
    if len(sides) < 2:
        rec['reason'] = '; '.join(pr.reasons)
        return rec
    pk_p, pk_m = fig['peak'][row0], fig['peak'][row0 + 1]
    if pk_m != 0.0:
        rec['peak_error_rel'] = _num((abs(pk_p) - abs(pk_m)) / abs(pk_m))
    rec['peak_error_mps2'] = _num(abs(pk_p) - abs(pk_m))
    rec['peak_sign_match'] = bool(np.sign(pk_p) == np.sign(pk_m))
    rec['time_of_peak_error_s'] = _num(fig['time_of_peak'][row0]
                                       - fig['time_of_peak'][row0 + 1])
    p, m = pr.a2[0], pr.a2[1]
    max_lag = int(math.floor(max(0.0, pr.max_lag_s) * fs))
    lag, coef, at_bound = xcorr_lag(p, m, max_lag)
    rec['lag_s'] = _num(lag / fs)
    rec['lag_at_bound'] = at_bound
    rec['xcorr_coefficient'] = _num(coef)
    q, valid = fractional_shift(p, lag)
    valid[:pr.i0] = False
    mm, qq = m[valid], q[valid]
    why = None
    if mm.size < 2:
        why = 'post-onset window too short'
    else:
        rms_m = math.sqrt(float(mm @ mm) / mm.size)
        d = qq - mm
        if rms_m > 0:
            rec['nrmse'] = _num(math.sqrt(float(d @ d) / mm.size) / rms_m)
        else:
            why = 'measured waveform is flat after onset'
        qc = qq - qq.mean()
        mc = mm - mm.mean()
        den = math.sqrt(float(qc @ qc) * float(mc @ mc))
        if den > 0:
            rec['correlation'] = _num(float(qc @ mc) / den)
    rec['ok'] = why is None
    rec['reason'] = why
    return rec


def compare_waveforms(predicted: Optional[ArrayLike], measured: Optional[ArrayLike],
                      fs: float, pre_trigger_s: float,
                      max_lag_s: float = 0.002,
                      contact_s: float = DEFAULT_CONTACT_S,
                      bands: Sequence[Tuple[float, float]] = comfort.DEFAULT_BANDS_HZ,
                      max_nan_fraction: float = 0.2) -> Dict[str, Any]:
    """Compare one impact's predicted and measured shock waveforms.

    Returns the record documented in the module docstring (all keys always
    present; unavailable values are None and ``reason`` says why).
    """
    fs = float(fs)
    pr, done = _prepare(predicted, measured, fs, pre_trigger_s, max_lag_s,
                        contact_s, bands, max_nan_fraction)
    if pr is None:
        return done
    fig = _side_figures(pr.a2, pr.raw2, fs, pr.i0, pr.r0, bands, pr.noise)
    return _finish(pr, fig, 0, fs)


def compare_impact(waveforms: Mapping[str, Tuple[Any, Any]], fs: float,
                   pre_trigger_s: float, max_lag_s: float = 0.002,
                   contact_s: float = DEFAULT_CONTACT_S,
                   bands: Sequence[Tuple[float, float]] = comfort.DEFAULT_BANDS_HZ,
                   max_nan_fraction: float = 0.2) -> Dict[str, Dict[str, Any]]:
    """``compare_waveforms`` for several sensors of one impact at once.

    ``waveforms`` maps a sensor name to (predicted, measured). The records
    are identical to per-sensor ``compare_waveforms`` calls; waveforms of
    equal length go through the weighting, spectra and envelope fits as one
    batch, which saves most of the per-call overhead.
    """
    fs = float(fs)
    out: Dict[str, Dict[str, Any]] = {}
    groups: Dict[int, list] = {}
    for name, (pred, meas) in waveforms.items():
        pr, done = _prepare(pred, meas, fs, pre_trigger_s, max_lag_s,
                            contact_s, bands, max_nan_fraction)
        if pr is None:
            out[name] = done
        else:
            groups.setdefault(pr.a2.shape[1], []).append((name, pr))
    for items in groups.values():
        a2 = np.concatenate([pr.a2 for _, pr in items])
        raw2 = np.concatenate([pr.raw2 for _, pr in items])
        noise = np.concatenate([pr.noise for _, pr in items])
        pr0 = items[0][1]
        fig = _side_figures(a2, raw2, fs, pr0.i0, pr0.r0, bands, noise)
        row = 0
        for name, pr in items:
            out[name] = _finish(pr, fig, row, fs)
            row += len(pr.sides)
    return {name: out[name] for name in waveforms}
