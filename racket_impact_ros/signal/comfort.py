"""Comfort figures of one shock waveform: ISO 5349-1 W_h weighting, band
energy, decay of the residual vibration and its dominant frequency.

Pure numpy/scipy (no ROS imports); every function works on the last axis of
an array and is vectorised over the leading axes. Inputs are accelerations in
m/s^2 sampled at ``fs`` Hz; they must be finite (``compare.py`` cleans NaNs).

W_h (ISO 5349-1:2001 Annex A, exact parameters of ISO 8041-1 Table 3)
---------------------------------------------------------------------
H(s) = H_h(s) H_l(s) H_t(s) with

* band-limiting high-pass, 2nd-order Butterworth:
  H_h = s^2 / (s^2 + w1 s / Q1 + w1^2),  f1 = 10^0.8 = 6.3096 Hz, Q1 = 1/sqrt(2)
* band-limiting low-pass, 2nd-order Butterworth:
  H_l = w2^2 / (s^2 + w2 s / Q2 + w2^2), f2 = 10^3.1 = 1258.9 Hz, Q2 = 1/sqrt(2)
* acceleration-velocity transition (the weighting proper):
  H_t = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2),
  f3 = f4 = 100/(2 pi) = 15.915 Hz, Q4 = 0.64, K = 1 (no upward step).

ISO 5349-1 prints f1, f2, f3, f4 rounded to 5 significant figures and Q1 as
0.71; the exact values above are the ones ISO 8041-1 states.

Digital weighting. ``wh_filter`` gives the causal response with zero state
before the first sample. The 6.31 Hz high-pass (the slowest pole, decaying
as exp(-28 t)) runs as a pre-warped bilinear IIR section: its corner is so
far below Nyquist that it matches the analog section to 1e-5 at any fs >=
2.5 kHz. The low-pass and the transition are applied in the frequency
domain: the waveform is zero-padded by ``WH_PAD_S`` seconds, its rfft
multiplied by the analog H_l H_t at every bin and transformed back (the
impulse response left past the pad, exp(-78 t), is 1e-5 of its start, so
the circular wrap-around is negligible). Magnitude and phase are therefore
exact at every frequency up to Nyquist, with no bilinear warping, at any
sample rate; against a 5 s-padded all-frequency-domain reference the
weighted RMS agrees to 1e-6 and every sample to 1e-5 of the weighted peak
at 20 kHz, 4e-4 at 2.5 kHz. At 2.5 kHz the 1250 Hz band is still weighted
by 0.00894. Below 2.5 kHz the bands above fs/2 are simply absent from the
signal (what the acquisition aliased into lower bands is weighted as if it
were there); W_h above 1 kHz is below 0.0135, so the weighted RMS is little
affected unless the content is dominated by those bands. Because H is cut
at Nyquist, the digital impulse response has a small acausal ringing of
the size of |H(fs/2)| (about 1e-4 at 20 kHz, 9e-3 at 2.5 kHz).

``wh_sos(fs)`` gives an all-IIR alternative for streaming (bilinear
transform, each section pre-warped at its own corner frequency). Its
magnitude is within 0.2 % of H up to 1250 Hz at 50 kHz, 1.3 % at 20 kHz,
5 % at 10 kHz, 21 % at 5 kHz, and it is unusable at 2.5 kHz (the bilinear
transform sends fs/2 to infinite frequency, where H is 0); prefer
``wh_filter`` for finite windows.

The callers subtract the pre-impact baseline (gravity) before weighting: a
constant then corresponds to a filter in its steady state, whereas a
constant offset fed to a zero-state filter produces a step transient.
"""
from __future__ import annotations

import math
from functools import lru_cache
from typing import TYPE_CHECKING, NamedTuple, Sequence, Tuple

import numpy as np
from scipy import fft as sfft
from scipy import signal as ssig

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    'WH_F1_HZ', 'WH_F2_HZ', 'WH_F3_HZ', 'WH_F4_HZ', 'WH_Q1', 'WH_Q2', 'WH_Q4',
    'WH_K', 'WH_PAD_S', 'DEFAULT_BANDS_HZ',
    'wh_response', 'wh_filter', 'wh_sos', 'wh_weighted_rms', 'wh_metrics',
    'WhMetrics', 'band_energy', 'decay_time', 'DecayFit', 'dominant_frequency',
]

WH_F1_HZ = 10.0 ** 0.8            # 6.3096 Hz, band-limiting high-pass
WH_F2_HZ = 10.0 ** 3.1            # 1258.9 Hz, band-limiting low-pass
WH_Q1 = 1.0 / math.sqrt(2.0)
WH_Q2 = 1.0 / math.sqrt(2.0)
WH_F3_HZ = 100.0 / (2.0 * math.pi)  # 15.915 Hz
WH_F4_HZ = 100.0 / (2.0 * math.pi)  # 15.915 Hz
WH_Q4 = 0.64
WH_K = 1.0

#: Zero padding (s) behind a window before the frequency-domain part of the
#: weighting (low-pass and transition; the high-pass runs as an IIR). Its
#: slowest pole (15.9 Hz, Q 0.64) decays as exp(-78 t).
WH_PAD_S = 0.15

DEFAULT_BANDS_HZ: Tuple[Tuple[float, float], ...] = (
    (5.0, 50.0), (50.0, 300.0), (300.0, 1000.0), (1000.0, 5000.0))

_LN10 = math.log(10.0)


# --------------------------------------------------------------------------
# W_h
# --------------------------------------------------------------------------
def wh_response(f_hz: ArrayLike) -> np.ndarray:
    """Complex analog W_h transfer function at frequencies ``f_hz`` (Hz).

    Hermitian: ``wh_response(-f) == conj(wh_response(f))``; 0 at DC.
    Returns a complex ndarray of the shape of ``f_hz`` (0-d for a scalar).
    """
    f = np.asarray(f_hz, dtype=np.float64)
    s = 2j * np.pi * f
    w1 = 2.0 * np.pi * WH_F1_HZ
    w2 = 2.0 * np.pi * WH_F2_HZ
    w3 = 2.0 * np.pi * WH_F3_HZ
    w4 = 2.0 * np.pi * WH_F4_HZ
    hh = s * s / (s * s + s * (w1 / WH_Q1) + w1 * w1)
    hl = (w2 * w2) / (s * s + s * (w2 / WH_Q2) + w2 * w2)
    ht = (1.0 + s / w3) / (1.0 + s / (WH_Q4 * w4) + (s / w4) ** 2)
    return WH_K * hh * hl * ht


def _wh_lt_response(f_hz) -> np.ndarray:
    """H_l * H_t (the low-pass and the transition), analog."""
    s = 2j * np.pi * np.asarray(f_hz, dtype=np.float64)
    w2 = 2.0 * np.pi * WH_F2_HZ
    w3 = 2.0 * np.pi * WH_F3_HZ
    w4 = 2.0 * np.pi * WH_F4_HZ
    hl = (w2 * w2) / (s * s + s * (w2 / WH_Q2) + w2 * w2)
    ht = (1.0 + s / w3) / (1.0 + s / (WH_Q4 * w4) + (s / w4) ** 2)
    return WH_K * hl * ht


@lru_cache(maxsize=64)
def _wh_bins(nfft: int, fs: float) -> np.ndarray:
    h = _wh_lt_response(sfft.rfftfreq(nfft, 1.0 / fs))
    h.setflags(write=False)
    return h


@lru_cache(maxsize=64)
def _wh_hp_sos(fs: float) -> np.ndarray:
    w1 = 2.0 * fs * math.tan(math.pi * WH_F1_HZ / fs)   # pre-warped
    bz, az = ssig.bilinear([1.0, 0.0, 0.0], [1.0, w1 / WH_Q1, w1 * w1], fs)
    return np.concatenate([bz / az[0], az / az[0]])[None, :]


def _nfft(n: int, fs: float, pad_s: float) -> int:
    return sfft.next_fast_len(n + int(math.ceil(pad_s * fs)), real=True)


def wh_filter(x: ArrayLike, fs: float, pad_s: float = WH_PAD_S) -> np.ndarray:
    """W_h-weighted acceleration (m/s^2), same shape as ``x`` (last axis = time).

    The causal response with zero filter state before the first sample:
    the 6.31 Hz high-pass as a pre-warped bilinear IIR section (exact to
    1e-5 at fs >= 2.5 kHz, its corner being far below Nyquist), then the
    low-pass and the transition in the frequency domain with ``pad_s``
    seconds of zero padding, exact in magnitude and phase up to Nyquist
    (see the module docstring).
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    if n == 0:
        return x.copy()
    fs = float(fs)
    y = ssig.sosfilt(_wh_hp_sos(fs).copy(), x, axis=-1)
    nfft = _nfft(n, fs, pad_s)
    spec = sfft.rfft(y, n=nfft, axis=-1)
    spec *= _wh_bins(nfft, fs)
    return sfft.irfft(spec, n=nfft, axis=-1)[..., :n]


def wh_sos(fs: float) -> np.ndarray:
    """W_h as second-order sections for ``scipy.signal.sosfilt`` (streaming).

    Bilinear transform with each section pre-warped at its own corner
    frequency; see the module docstring for its accuracy (fine at fs >= 20
    kHz, not near Nyquist at low rates).
    """
    fs = float(fs)

    def warp(f):
        return 2.0 * fs * math.tan(math.pi * min(f, 0.49 * fs) / fs)

    w1, w2, w4 = warp(WH_F1_HZ), warp(WH_F2_HZ), warp(WH_F4_HZ)
    w3 = w4 * WH_F3_HZ / WH_F4_HZ
    sections = [
        ([1.0, 0.0, 0.0], [1.0, w1 / WH_Q1, w1 * w1]),
        ([0.0, 0.0, w2 * w2], [1.0, w2 / WH_Q2, w2 * w2]),
        ([0.0, WH_K * w4 * w4 / w3, WH_K * w4 * w4], [1.0, w4 / WH_Q4, w4 * w4]),
    ]
    sos = []
    for b, a in sections:
        bz, az = ssig.bilinear(b, a, fs)
        bz = np.concatenate([np.zeros(3 - len(bz)), bz]) if len(bz) < 3 else bz
        sos.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.asarray(sos)


class WhMetrics(NamedTuple):
    """W_h figures over a window of duration T (arrays over leading axes).

    rms_mps2: sqrt(mean(a_w^2)); peak_mps2: max |a_w|;
    rmq_mps2: root-mean-quad (mean(a_w^4))^(1/4);
    vdv_mps175: vibration dose (integral a_w^4 dt)^(1/4), m/s^1.75;
    energy_m2ps3: integral a_w^2 dt, (m/s^2)^2 s;
    crest_factor: peak / rms; duration_s: T.
    """
    rms_mps2: np.ndarray
    peak_mps2: np.ndarray
    rmq_mps2: np.ndarray
    vdv_mps175: np.ndarray
    energy_m2ps3: np.ndarray
    crest_factor: np.ndarray
    duration_s: float


def wh_metrics(x: ArrayLike, fs: float, start_index: int = 0,
               pad_s: float = WH_PAD_S) -> WhMetrics:
    """Weight the whole of ``x`` (samples before ``start_index`` act as the
    filter's lead-in) and give the W_h figures over ``x[..., start_index:]``."""
    aw = wh_filter(x, fs, pad_s)[..., int(start_index):]
    n = aw.shape[-1]
    if n == 0:
        nan = np.full(aw.shape[:-1], np.nan)
        return WhMetrics(nan, nan, nan, nan, nan, nan, 0.0)
    a2 = aw * aw
    s2 = a2.sum(axis=-1)
    s4 = (a2 * a2).sum(axis=-1)
    rms = np.sqrt(s2 / n)
    peak = np.abs(aw).max(axis=-1)
    with np.errstate(invalid='ignore', divide='ignore'):
        crest = np.where(rms > 0, peak / rms, np.nan)
    return WhMetrics(rms_mps2=rms, peak_mps2=peak, rmq_mps2=(s4 / n) ** 0.25,
                     vdv_mps175=(s4 / fs) ** 0.25, energy_m2ps3=s2 / fs,
                     crest_factor=crest, duration_s=n / float(fs))


def wh_weighted_rms(x: ArrayLike, fs: float, start_index: int = 0,
                    pad_s: float = WH_PAD_S) -> np.ndarray:
    """W_h-weighted RMS (m/s^2) over ``x[..., start_index:]``; the samples
    before ``start_index`` only settle the filter."""
    return wh_metrics(x, fs, start_index, pad_s).rms_mps2


# --------------------------------------------------------------------------
# Band energy
# --------------------------------------------------------------------------
def band_energy(x: ArrayLike, fs: float,
                bands: Sequence[Tuple[float, float]] = DEFAULT_BANDS_HZ
                ) -> np.ndarray:
    """Energy integral a^2 dt ((m/s^2)^2 s = m^2/s^3) per band, by Parseval.

    A bin at frequency f belongs to band (lo, hi) when lo <= f < hi (the
    Nyquist bin is included in a band reaching past fs/2). Bands are clipped
    at Nyquist; a band starting at or above fs/2 gives NaN. The window is
    rectangular: sum over all bins == sum(x^2)/fs exactly. Returns shape
    ``x.shape[:-1] + (len(bands),)``.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    edges = np.asarray(bands, dtype=np.float64).reshape(-1, 2)
    out_shape = x.shape[:-1] + (edges.shape[0],)
    if n == 0:
        return np.full(out_shape, np.nan)
    spec = sfft.rfft(x, axis=-1)
    p = spec.real ** 2 + spec.imag ** 2
    w = np.full(p.shape[-1], 2.0)
    w[0] = 1.0
    if n % 2 == 0:
        w[-1] = 1.0
    p *= w / (n * float(fs))
    cs = np.concatenate([np.zeros(p.shape[:-1] + (1,)), np.cumsum(p, axis=-1)],
                        axis=-1)
    freqs = sfft.rfftfreq(n, 1.0 / fs)
    nyq = fs / 2.0
    hi_edge = np.where(edges[:, 1] > nyq, np.inf, edges[:, 1])
    i_lo = np.searchsorted(freqs, edges[:, 0], side='left')
    i_hi = np.searchsorted(freqs, hi_edge, side='left')
    e = cs[..., i_hi] - cs[..., i_lo]
    e[..., edges[:, 0] >= nyq] = np.nan
    return e


@lru_cache(maxsize=32)
def _window(name: str, n: int) -> np.ndarray:
    w = ssig.get_window(name, n, fftbins=False)
    w.setflags(write=False)
    return w


# --------------------------------------------------------------------------
# Dominant frequency
# --------------------------------------------------------------------------
def dominant_frequency(x: ArrayLike, fs: float, fmin: float = 5.0,
                       fmax: float | None = None, pad_factor: int = 4,
                       window: str = 'hann') -> np.ndarray:
    """Frequency (Hz) of the largest spectral peak within [fmin, fmax].

    Mean removed, window (Hann by default, for steady tones; ``'boxcar'``
    for a decaying transient, whose strongest part a Hann window would
    suppress), zero padding to ``pad_factor`` times the length, then
    quadratic interpolation of the log magnitude around the largest bin
    (exact for a Gaussian peak; the Hann main lobe is close: bias below
    0.001 bin). NaN for an all-zero or too short signal. Shape
    ``x.shape[:-1]``.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    lead = x.shape[:-1]
    if n < 4:
        return np.full(lead, np.nan)
    xw = (x - x.mean(axis=-1, keepdims=True)) * _window(window, n)
    nfft = sfft.next_fast_len(max(n, int(pad_factor) * n), real=True)
    mag = np.abs(sfft.rfft(xw, n=nfft, axis=-1))
    df = fs / nfft
    k_lo = max(1, int(math.ceil(fmin / df)))
    k_hi = mag.shape[-1] - 1 if fmax is None else min(mag.shape[-1] - 1,
                                                       int(math.floor(fmax / df)))
    if k_hi - k_lo < 2:
        return np.full(lead, np.nan)
    sub = mag[..., k_lo:k_hi + 1].reshape(-1, k_hi - k_lo + 1)
    rows = np.arange(sub.shape[0])
    k = np.argmax(sub, axis=-1)
    kc = np.clip(k, 1, sub.shape[-1] - 2)
    tiny = np.finfo(np.float64).tiny
    ym = np.log(sub[rows, kc - 1] + tiny)
    y0 = np.log(sub[rows, kc] + tiny)
    yp = np.log(sub[rows, kc + 1] + tiny)
    den = ym - 2.0 * y0 + yp
    with np.errstate(divide='ignore', invalid='ignore'):
        delta = np.where(den < 0, 0.5 * (ym - yp) / den, 0.0)
    delta = np.where(k == kc, np.clip(delta, -0.5, 0.5), 0.0)
    f = ((k_lo + k + delta) * df).reshape(lead)
    peak = sub[rows, k].reshape(lead)
    return np.where(peak > 0, f, np.nan)


# --------------------------------------------------------------------------
# Decay of the residual vibration
# --------------------------------------------------------------------------
class DecayFit(NamedTuple):
    """Exponential fit env(t) = A exp(-rate t) of the Hilbert envelope.

    decay_time_s: time for the fitted envelope to fall by ``drop_db``
    (= drop_db ln10 / (20 rate)); decay_rate_per_s: rate (1/s; zeta*omega_n
    for a single mode); envelope_peak: A at the start of the fit (m/s^2);
    n_fit: samples used. NaN where no decay could be fitted.
    """
    decay_time_s: np.ndarray
    decay_rate_per_s: np.ndarray
    envelope_peak: np.ndarray
    n_fit: np.ndarray


def _analytic_envelope(x2: np.ndarray, fs: float, fc: np.ndarray | None,
                       band_octaves: float | None) -> np.ndarray:
    """|analytic signal| of each row of ``x2`` (M, n), zero padded to >= 2n.

    With ``band_octaves`` the analytic spectrum 2 X(f) (f > 0) is weighted by
    a raised cosine in log2(f / fc) reaching zero ``band_octaves`` either side
    of ``fc`` (half power at +-band_octaves/2): a zero-phase band-pass Hilbert
    transformer. It keeps the exponential decay rate of a mode (e^{(i w - s) t}
    is an eigenfunction of any linear filter) and removes what makes a plain
    Hilbert envelope of a transient fail: content near 0 Hz gives it an
    algebraic 1/t tail (of size integral(x dt) / (pi t)) that swamps an
    exponentially decaying envelope after a few tens of dB, and other modes
    make it beat.
    """
    m, n = x2.shape
    nfft = sfft.next_fast_len(2 * n)
    spec = sfft.fft(x2, n=nfft, axis=-1)
    if band_octaves is None:
        k = np.arange(nfft)
        pos = (k > 0) & (k < (nfft + 1) // 2)
        w = np.where(pos, 2.0, 0.0)[None, :]
        if nfft % 2 == 0:
            w = w.copy()
            w[:, nfft // 2] = 1.0
        w = np.broadcast_to(w, (m, nfft))
    else:
        w = np.zeros((m, nfft))
        df = fs / nfft
        kmax = (nfft + 1) // 2 - 1
        for j in range(m):
            k0 = max(1, int(fc[j] * 2.0 ** -band_octaves / df))
            k1 = min(kmax, int(math.ceil(fc[j] * 2.0 ** band_octaves / df)))
            if k1 < k0:
                continue
            kk = np.arange(k0, k1 + 1)
            u = np.minimum(np.abs(np.log2(kk * df / fc[j])) / band_octaves, 1.0)
            w[j, k0:k1 + 1] = 2.0 * np.cos(0.5 * np.pi * u) ** 2
    return np.abs(sfft.ifft(spec * w, axis=-1)[:, :n])


def _robust_line(t: np.ndarray, y: np.ndarray, iterations: int):
    """Slope and intercept of y(t) by IRLS with Tukey biweights (c = 4.685
    MAD-scaled residuals); None if degenerate."""
    n = y.size
    w = np.ones(n)
    slope = icpt = float('nan')
    for _ in range(max(1, int(iterations))):
        sw = w.sum()
        if not sw > 0:
            return None
        tb = float(np.dot(w, t)) / sw
        yb = float(np.dot(w, y)) / sw
        dt = t - tb
        wdt = w * dt
        sxx = float(np.dot(wdt, dt))
        if not sxx > 0:
            return None
        slope = float(np.dot(wdt, y)) / sxx
        icpt = yb - slope * tb
        r = np.abs(y - (icpt + slope * t))
        med = float(np.partition(r, n // 2)[n // 2])
        u = r * (1.0 / (4.685 * max(1.4826 * med, 1e-6)))
        w = 1.0 - u * u
        w *= w
        w[u >= 1.0] = 0.0
    return slope, icpt


def decay_time(x: ArrayLike, fs: float, start_index: int = 0, drop_db: float = 20.0,
               fit_range_db: float = 40.0, noise_rms: ArrayLike = 0.0,
               band_octaves: float | None = 2.0, settle_periods: float = 1.0,
               trim_periods: float = 2.0, iterations: int = 3,
               frequency_hz: ArrayLike | None = None) -> DecayFit:
    """Decay of the residual vibration ``x[..., start_index:]``.

    ``x`` is the whole waveform (quiet lead-in, impact, residual) with its
    baseline removed. Envelope: magnitude of the analytic (Hilbert) signal of
    all of ``x``, band-limited to +-``band_octaves`` around the residual's
    dominant frequency (``band_octaves=None``: the plain full-band Hilbert
    envelope), see ``_analytic_envelope``. The window end truncates a still
    ringing signal, which disturbs the envelope over the last cycles, so
    ``trim_periods`` periods of the dominant frequency are left out at the
    end (and one at the very start of ``x``). The fit runs from the
    envelope maximum at or after ``start_index`` to the first sample where
    the envelope falls below max(maximum - ``fit_range_db``,
    3 x ``noise_rms``): log(envelope) against time by iteratively reweighted
    least squares (Tukey biweight on MAD-scaled residuals), which discounts
    beating and noise spikes. ``frequency_hz``: the residual's dominant
    frequency if already known (else estimated, boxcar window). Vectorised
    over the leading axes.
    """
    xa = np.asarray(x, dtype=np.float64)
    lead = xa.shape[:-1]
    n = xa.shape[-1]
    s0 = int(start_index)
    nanr = np.full(lead, np.nan)
    if n - s0 < 16 or s0 < 0:
        return DecayFit(nanr, nanr, nanr, np.zeros(lead, dtype=int))
    x2 = xa.reshape(-1, n)
    m = x2.shape[0]
    if frequency_hz is None:
        fdom = np.asarray(dominant_frequency(x2[:, s0:], fs, pad_factor=2,
                                             window='boxcar')).reshape(m)
    else:
        fdom = np.broadcast_to(np.asarray(frequency_hz, dtype=np.float64),
                               lead).reshape(m)
    good_f = np.isfinite(fdom) & (fdom > 0)
    fc = np.where(good_f, fdom, 0.25 * fs)
    env = _analytic_envelope(x2, float(fs), fc, band_octaves)
    period = np.where(good_f, fs / fc, 3.0)
    lim = max(3, (n - s0) // 3)
    trim_end = np.clip(np.ceil(trim_periods * period), 3, lim).astype(int)
    first = np.maximum(s0 + np.ceil(settle_periods * period).astype(int),
                       np.clip(np.ceil(period), 3, lim).astype(int))
    first = np.minimum(first, n - trim_end - 8)
    noise = np.broadcast_to(np.asarray(noise_rms, dtype=np.float64), lead).reshape(m)
    rate = np.full(m, np.nan)
    a0 = np.full(m, np.nan)
    n_fit = np.zeros(m, dtype=int)
    floor_db = 10.0 ** (-fit_range_db / 20.0)
    for j in range(m):
        lo, hi = int(first[j]), int(n - trim_end[j])
        if not good_f[j] or hi - lo < 8:
            continue
        e = env[j, lo:hi]
        k_pk = int(np.argmax(e))
        thr = max(e[k_pk] * floor_db, 3.0 * float(noise[j]))
        below = np.flatnonzero(e[k_pk:] < thr)
        e = e[k_pk:k_pk + (int(below[0]) if below.size else e.size - k_pk)]
        if e.size < 8 or not np.all(e > 0):
            continue
        # the band-limited envelope is smooth: <= 256 points carry the fit
        step = max(1, e.size // 256)
        ts = np.arange(0, e.size, step) / float(fs)
        fit = _robust_line(ts, np.log(e[::step]), iterations)
        if fit is None or not fit[0] < 0:
            continue
        rate[j] = -fit[0]
        a0[j] = math.exp(fit[1])
        n_fit[j] = e.size
    t_drop = drop_db * _LN10 / 20.0 / rate
    return DecayFit(t_drop.reshape(lead), rate.reshape(lead), a0.reshape(lead),
                    n_fit.reshape(lead))
