"""Contact-onset estimate on the shock axis of one sensor (pure numpy/scipy).

The grip's response to a half-sine-like contact force starts smoothly from
the pre-impact (swing + gravity) level: rigid-body and modal accelerations
are all proportional to the force at first, so the response leaves the
baseline as a *ramp* (slope F'(0+) times the summed residues), not as a step.
A threshold crossing is therefore late by the time the ramp needs to reach
the threshold (SNR dependent).  The picker instead fits the kink:

1. causal 2nd-order high-pass (``band_low_hz``) of the raw shock axis, noise
   sigma from its MAD before the search region;
2. first-lobe peak near the trigger, coarse onset = last sample before the
   peak below max(10 % of the peak, 5 sigma);
3. least-squares fit, on the *raw* samples from ``fit_pre_s`` before the coarse
   onset up to the first sample reaching ``fit_fraction`` of the peak, of
   ``z = a + b u + c max(0, u - tau)^p`` (linear baseline + kink, see Shapes) over a grid of
   tau at 1/8 sample, refined by a parabola: sub-sample onset; the uncertainty
   is the half-width of the tau interval whose SSE is within one residual
   variance of the minimum, combined with the spread of the onsets the other
   shapes give, weighted by their Akaike weights (``shape_spread_s``: the
   kink's shape is a model choice too). tau is bounded above by the first persistent
   departure from the local baseline (a run of 0.1 ms beyond a threshold set for
   ``depart_false_rate`` false departures per impact, see ``run_threshold``;
   or, without one, by the first sample
   above the 10 % threshold): a dispersive bending-wave front reaches the
   handle as a small wiggle 0.1-0.3 ms before the main rise, and a fit over
   the whole first lobe would otherwise settle on the main rise. When the
   fit cannot settle (a front swinging both ways within two samples), the
   onset is the departure itself, half a sample before the first departed
   sample (method 'departure').

Shapes: the kink is max(0, u - tau)^p with p from 1 (an ideal half-sine force)
to 3 in steps of 0.1 (``RAMP_POWERS``; a Hertzian ball contact starts as
F ~ t^1.5). With p = 1, 2, 3 only, a t^1.5 or t^2.5 onset came about 0.09 ms
early: the nearest shape's fit extrapolates the curve back too far. A response
that is not a power law over the fitted part still leaves a shape bias.  A
sensor's own bandwidth (anti-alias filter) adds its group delay (~1/(2 pi f_c)
per pole).

Below ``low_rate_hz`` (1.5 kHz by default) the first lobe's rise, about half
the contact, holds fewer than about 3 samples: the fit then uses a half-sine
template of duration ``contact_time_s`` up to the first-lobe peak, and the
uncertainty is at least 0.3 sample period. The template takes the handle's
first lobe for the force's half-sine, which a held frame's broader, later lobe
is not: where the rise has samples enough, the kink fit is the better onset
(on the lab simulator at 2-4 kHz: 0.4-0.7 ms RMS against the template's 1.2,
which came 1.1 ms late).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy import signal as sps

from racket_impact_ros.signal.run_threshold import correlation_time, departure_sigma


#: Kink shapes max(0, u - tau)^p fitted, p from 1 (an ideal half-sine force at a rigid point)
#: to 3 in steps of 0.1: a Hertzian contact (F ~ t^1.5) or a smoothed front lies between the
#: integers, and fitting p = 1, 2, 3 alone put such onsets 0.05-0.1 ms early.
RAMP_POWERS = tuple(round(1.0 + 0.1 * k, 1) for k in range(21))
#: the powers are compared on every this many taus of the 1/8-sample grid (a half sample)
POWER_SCAN_STRIDE = 4

#: Methods whose onset is the first arrival of the response (a handle sensor's then lags
#: the contact by the bending-wave front's travel); 'halfsine_fit' fits the main lobe.
FRONT_METHODS = ('ramp_fit', 'departure')


@dataclass
class OnsetEstimate:
    onset_ns: int
    uncertainty_s: float
    method: str            # 'ramp_fit', 'halfsine_fit'; fallbacks 'departure', 'threshold'
    peak_mps2: float       # first-lobe peak of the high-passed shock axis (signed)
    noise_mps2: float      # high-passed noise sigma before the impact


def _fill_nonfinite(z: np.ndarray) -> np.ndarray:
    ok = np.isfinite(z)
    if ok.all():
        return z
    if not ok.any():
        return np.zeros_like(z)
    idx = np.arange(z.shape[0])
    return np.interp(idx, idx[ok], z[ok])


@dataclass
class _Lobe:
    """The high-passed response's first lobe near the trigger (sample indices)."""

    peak_index: int     # its extreme
    peak: float         # its value (m/s^2, signed)
    sign: float         # +1 or -1
    last_below: int     # last sample before the peak below max(10 % of the peak, 5 sigma)


@dataclass
class _FitSpan:
    """Where the kink fit runs and what bounds its onset."""

    last_before: int    # last sample taken to lie before the contact
    fit_end: int        # last sample of the fit
    sign: float         # the departure's sign
    latest_s: float     # the onset is not after this (s, relative to the trigger)
    fallback: OnsetEstimate


def _highpass(z: np.ndarray, u: np.ndarray, fs: float, band_low_hz: float, search_s: float):
    """Causal 2nd-order high-pass of z (m/s^2), the pre-search samples it ends with (at
    most 10 ms, or None) and their MAD sigma (m/s^2, 0 without them)."""
    fc = min(band_low_hz, 0.2 * fs)
    sos = sps.butter(2, fc, 'highpass', fs=fs, output='sos')
    hp, _ = sps.sosfilt(sos, z, zi=sps.sosfilt_zi(sos) * z[0])
    pre = u < -search_s
    if np.count_nonzero(pre) < 8:
        return hp, None, 0.0
    h0 = hp[pre][-max(8, int(0.01 * fs)):]
    return hp, h0, 1.4826 * float(np.median(np.abs(h0 - np.median(h0))))


def _first_lobe(hp: np.ndarray, u: np.ndarray, sigma: float, search_s: float,
                lookahead_s: float) -> Optional[_Lobe]:
    """The first excursion beyond 25 % of the largest one in the search region decides the
    sign; its peak is the extreme before the signal crosses back through zero."""
    sel = np.flatnonzero((u >= -search_s) & (u <= lookahead_s))
    if sel.shape[0] < 2:
        return None
    big = float(np.max(np.abs(hp[sel])))
    i1 = int(sel[np.flatnonzero(np.abs(hp[sel]) >= 0.25 * big)[0]])
    sgn = 1.0 if hp[i1] >= 0 else -1.0
    rest = sgn * hp[i1:sel[-1] + 1]
    cross = np.flatnonzero(rest < 0)
    lobe_end = i1 + (int(cross[0]) if cross.shape[0] else rest.shape[0])
    ipk = i1 + int(np.argmax(rest[:lobe_end - i1]))
    pk = float(hp[ipk])
    thr = max(0.1 * abs(pk), 5.0 * sigma)
    below = np.flatnonzero(sgn * hp[:ipk] < thr)
    jc = int(below[-1]) if below.shape[0] else max(ipk - 1, 0)
    return _Lobe(ipk, pk, sgn, jc)


def _departure_span(times_ns: np.ndarray, u: np.ndarray, z: np.ndarray, h0: Optional[np.ndarray],
                    lobe: _Lobe, fs: float, sigma: float, *, fit_fraction: float, depart_false_rate: float,
                    depart_fraction: float, baseline_s: float, precursor_s: float) -> Optional[_FitSpan]:
    """The earliest persistent departure (either sign) from a local linear baseline before
    the main lobe, and the fit span it sets; None when the baseline is too short."""
    n = z.shape[0]
    period = 1.0 / fs
    jc, ipk, pk = lobe.last_below, lobe.peak_index, lobe.peak
    b1 = jc - max(int(round(precursor_s * fs)), 2)
    b0 = max(b1 - max(int(round(baseline_s * fs)), 4), 0)
    if b1 - b0 < 4:
        return None
    cb = np.polyfit(u[b0:b1], z[b0:b1], 1)
    r = z - np.polyval(cb, u)
    res = r[b0:b1]
    sig_b = 1.4826 * float(np.median(np.abs(res - np.median(res))))
    # first sample from which the residual stays beyond the threshold for m samples;
    # the threshold holds the false departures per impact at depart_false_rate for
    # the baseline's sigma estimate and the line's extrapolation (run_threshold)
    m = max(2, int(round(1e-4 * fs)))
    us = u[b1:jc + 2]
    corr = correlation_time(h0) if h0 is not None else 1.0
    k_d = departure_sigma(us.shape[0], m, b1 - b0, depart_false_rate, corr)
    ub_mean = u[b0:b1].mean()
    lev = 1.0 / (b1 - b0) + (us - ub_mean) ** 2 / float(np.sum((u[b0:b1] - ub_mean) ** 2))
    floor = max(depart_fraction * abs(pk), 1e-9)
    thr_scan = np.maximum(k_d * sig_b * np.sqrt(1.0 + lev), floor)
    thr_d = max(k_d * sig_b, floor)
    act = np.abs(r[b1:jc + 2]) > thr_scan
    d = jc + 1
    if act.shape[0] >= m:
        ds = np.flatnonzero(np.convolve(act.astype(np.int32), np.ones(m, np.int32), 'valid') == m)
        if ds.shape[0]:
            d = b1 + int(ds[0])
    d = min(max(d, b1 + 1), n - 1)
    sd = 1.0 if r[d] >= 0 else -1.0
    # departure lobe extreme and fit end
    lob = sd * r[d:ipk + 1]
    flip = np.flatnonzero(lob < 0)
    lob_end = d + (int(flip[0]) if flip.shape[0] else lob.shape[0])
    ext = float(np.max(lob[:lob_end - d])) if lob_end > d else thr_d
    above = np.flatnonzero(sd * r[d:lob_end] >= max(fit_fraction * ext, 2.0 * thr_d))
    jf = d + int(above[0]) if above.shape[0] else max(lob_end - 1, d)
    jf = max(jf, min(d + 2, n - 1))
    # the residual is beyond thr_d from sample d on: the contact began before it. When the
    # kink fit cannot settle (a front that swings both ways within a sample or two), the
    # departure itself is a better onset than the main lobe's threshold
    fallback = OnsetEstimate(int(round(times_ns[d] - 0.5e9 * period)), max(period, 1e-4), 'departure', pk, sigma)
    return _FitSpan(d - 1, jf, sd, float(u[d]), fallback)


def _threshold_span(times_ns: np.ndarray, u: np.ndarray, hp: np.ndarray, lobe: _Lobe, fs: float, sigma: float,
                    fit_fraction: float, low: bool) -> _FitSpan:
    """The fit span from the main lobe's 10 % threshold (no departure scan): up to the first
    sample at ``fit_fraction`` of the peak (the peak itself below ``low_rate_hz``)."""
    n = hp.shape[0]
    jc, ipk, pk, sgn = lobe.last_below, lobe.peak_index, lobe.peak, lobe.sign
    above = np.flatnonzero(sgn * hp[jc + 1:ipk + 1] >= fit_fraction * abs(pk))
    jf = jc + 1 + int(above[0]) if above.shape[0] else ipk
    jf = ipk if low else max(jf, min(jc + 3, n - 1))
    fallback = OnsetEstimate(int(times_ns[jc]), max(1.0 / fs, 1e-4), 'threshold', pk, sigma)
    # the first sample above the 10 % threshold follows the onset
    return _FitSpan(jc, jf, sgn, float(u[min(jc + 1, n - 1)]), fallback)


def _parabola_minimum(taus: np.ndarray, sse: np.ndarray) -> Tuple[int, float, float]:
    """Index of the grid's least SSE, and the tau (s) and SSE ((m/s^2)^2) at the vertex of
    the parabola through it and its neighbours (the grid point itself at an end)."""
    k = int(np.argmin(sse))
    tau, low = taus[k], float(sse[k])
    if 0 < k < taus.shape[0] - 1:
        y0, y1, y2 = sse[k - 1], sse[k], sse[k + 1]
        den = y0 - 2 * y1 + y2
        if np.isfinite(den) and den > 0:
            tau = taus[k] + 0.5 * (y0 - y2) / den * (taus[1] - taus[0])
            low = float(y1 - (y0 - y2) ** 2 / (8.0 * den))
    return k, float(tau), low


def _best_kink(uu: np.ndarray, zz: np.ndarray, taus: np.ndarray, low: bool, contact_time_s: float,
               powers: Sequence[float]) -> Tuple[Optional[np.ndarray], Optional[np.ndarray], List[Tuple[float, float]]]:
    """SSE over taus and shape coefficients of the best-fitting kink: the half-sine template
    below ``low_rate_hz``, else the ramp power (ideal half-sine force at a rigid point: 1;
    Hertzian contact, dispersive bending-wave arrival: smoother) of least SSE. The powers are
    compared on every ``POWER_SCAN_STRIDE``-th tau, the best one is fitted on all of them.
    Third: every power's (least SSE, refined tau s) on that scan, for the uncertainty."""
    if low:
        sse, coef = _kink_fit(uu, zz, taus, contact_time_s)
        return (None, None, []) if sse is None else (sse[0], coef[0], [])
    scan = taus[::POWER_SCAN_STRIDE] if taus.shape[0] >= 3 * POWER_SCAN_STRIDE else taus
    sse_scan, _ = _kink_fit(uu, zz, scan, None, powers)
    if sse_scan is None:
        return None, None, []
    minima = [_parabola_minimum(scan, row) for row in sse_scan]
    usable = [j for j, (_, tau, low_sse) in enumerate(minima) if np.isfinite(low_sse) and np.isfinite(tau)]
    fits = [(minima[j][2], minima[j][1]) for j in usable]
    if not usable:
        return None, None, fits
    best = min(usable, key=lambda j: minima[j][2])
    sse, coef = _kink_fit(uu, zz, taus, None, (powers[best],))
    return (None, None, fits) if sse is None else (sse[0], coef[0], fits)


def shape_spread_s(fits: Sequence[Tuple[float, float]], variance: float) -> float:
    """Model-averaged spread (s) of the onset over the kink shapes: the standard deviation of
    their taus (s) weighted by exp(-(SSE - SSE_min) / (2 variance)), the Akaike weights of
    fits with equal parameter counts (Burnham & Anderson, multi-model inference); variance is
    the best fit's residual variance ((m/s^2)^2). 0 for fewer than two shapes."""
    if len(fits) < 2 or not variance > 0:
        return 0.0
    sse = np.array([f[0] for f in fits])
    tau = np.array([f[1] for f in fits])
    w = np.exp(-(sse - sse.min()) / (2.0 * variance))
    w /= w.sum()
    mean = float(w @ tau)
    return float(np.sqrt(w @ (tau - mean) ** 2))


def pick_onset(times_ns: np.ndarray, z: np.ndarray, trigger_ns: int, fs: float, *,
               band_low_hz: float = 60.0, fit_fraction: float = 0.3, search_s: float = 0.006,
               lookahead_s: float = 0.003, fit_pre_s: float = 0.002, low_rate_hz: float = 1500.0,
               contact_time_s: float = 0.0045, depart_false_rate: float = 1e-4, depart_fraction: float = 0.001,
               baseline_s: float = 0.004, precursor_s: float = 0.0025,
               powers: Sequence[float] = RAMP_POWERS) -> Optional[OnsetEstimate]:
    """Estimate the contact start from raw shock-axis samples around a trigger.

    ``times_ns``/``z`` should start >= 30 ms before the trigger (high-pass settling)
    and reach ``lookahead_s`` after it.  Returns None if there are too few samples.
    """
    n = z.shape[0]
    if n < 6:
        return None
    z = _fill_nonfinite(np.asarray(z, dtype=np.float64))
    u = (times_ns - trigger_ns).astype(np.float64) * 1e-9
    period = 1.0 / fs
    hp, h0, sigma = _highpass(z, u, fs, band_low_hz, search_s)
    lobe = _first_lobe(hp, u, sigma, search_s, lookahead_s)
    if lobe is None:
        return None
    low = fs < low_rate_hz
    span = None if low else _departure_span(
        times_ns, u, z, h0, lobe, fs, sigma, fit_fraction=fit_fraction, depart_false_rate=depart_false_rate,
        depart_fraction=depart_fraction, baseline_s=baseline_s, precursor_s=precursor_s)
    if span is None:
        span = _threshold_span(times_ns, u, hp, lobe, fs, sigma, fit_fraction, low)
    jc, jf = span.last_before, span.fit_end
    j0 = max(jc - max(int(round(fit_pre_s * fs)), 4), 0)
    if jf - j0 + 1 < 5:
        return span.fallback
    uu = u[j0:jf + 1]
    zz = z[j0:jf + 1]
    # tau grid at 1/8 sample
    if low:
        tlo, thi = u[jc] - 0.5 * period, u[min(jc + 1, n - 1)]
    else:
        tlo = max(u[jc] - 0.5e-3, u[min(j0 + 2, jf)])
        thi = min(u[max(jf - 1, jc)], span.latest_s)
    if thi <= tlo:
        return span.fallback
    taus = np.arange(tlo, thi + 1e-12, period / 8.0)
    if taus.shape[0] < 3:
        return span.fallback
    sse, coef, fits = _best_kink(uu, zz, taus, low, contact_time_s, powers)
    if sse is None:
        return span.fallback
    k, tau, _ = _parabola_minimum(taus, sse)
    if not np.isfinite(tau) or not np.isfinite(sse[k]) or (np.sign(coef[k]) != span.sign and coef[k] != 0):
        return span.fallback
    dof = max(uu.shape[0] - 4, 1)
    var = max(float(sse[k]) / dof, 1e-12)
    inside = taus[sse <= sse[k] + var]
    unc = max(0.5 * float(inside[-1] - inside[0]) if inside.shape[0] else period, period / 8.0)
    unc = math.hypot(unc, shape_spread_s(fits, var))
    if low:
        unc = max(unc, 0.3 * period)
    # a dropout around the onset: the contact start lies somewhere in the gap
    steps = np.diff(times_ns[j0:jf + 1])
    if np.any(steps > 1.5 * period * 1e9):
        unc = max(unc, 0.5 * float(np.max(steps)) * 1e-9)
    return OnsetEstimate(int(round(trigger_ns + tau * 1e9)), float(unc),
                         'halfsine_fit' if low else 'ramp_fit', lobe.peak, sigma)


def _kink_fit(u: np.ndarray, z: np.ndarray, taus: np.ndarray, tc: Optional[float],
              powers: Sequence[float] = (1.0,)) -> Tuple[Optional[np.ndarray], Optional[np.ndarray]]:
    """SSE ((m/s^2)^2) and shape coefficient of z = a + b u + c g(u - tau) for every power
    and tau (batched; both of shape (len(powers), len(taus)), or None, None).

    g(d) = max(d, 0)^power, or a half-sine of duration tc (s) when tc is given (one row).
    """
    scale = 1e3  # ms units for conditioning
    z = z - z.mean()
    us = (u - u[0]) * scale
    d = (u[None, :] - taus[:, None]) * scale
    if tc is None:
        h = np.maximum(d, 0.0)[None] ** np.asarray(powers, dtype=np.float64)[:, None, None]
    else:
        tcs = tc * scale
        h = np.where((d > 0) & (d < tcs), np.sin(np.pi * np.clip(d, 0, tcs) / tcs), 0.0)[None]
    n = float(u.shape[0])
    su, suu, sz, suz = us.sum(), us @ us, z.sum(), us @ z
    sh = h.sum(-1)
    suh = h @ us
    shh = np.einsum('pij,pij->pi', h, h)
    shz = h @ z
    g = np.empty(shh.shape + (3, 3))
    g[..., 0, 0] = n
    g[..., 0, 1] = g[..., 1, 0] = su
    g[..., 1, 1] = suu
    g[..., 0, 2] = g[..., 2, 0] = sh
    g[..., 1, 2] = g[..., 2, 1] = suh
    g[..., 2, 2] = shh
    r = np.stack([np.full(shh.shape, sz), np.full(shh.shape, suz), shz], axis=-1)
    ok = shh > 1e-18
    if not ok.any():
        return None, None
    g[~ok] = np.eye(3)
    try:
        beta = np.linalg.solve(g, r[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return None, None
    sse = float(z @ z) - np.einsum('pij,pij->pi', beta, r)
    sse = np.where(ok, np.maximum(sse, 0.0), np.inf)
    return sse, beta[..., 2]
