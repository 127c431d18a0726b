"""Modal identification from tap-test records: frequencies and damping ratios of a racket's
frame modes from its free vibration after impacts (pure numpy/scipy, no ROS imports).

A lab measures the racket it plays with: tapped (or hit by a slow ball) while held, the
handle accelerometer records the frame ringing down once the contact is over, a sum of
damped sinusoids

    a(t) = sum_k A_k exp(-zeta_k omega_k t) cos(omega_d,k t + phi_k),
    omega_d,k = omega_k sqrt(1 - zeta_k^2).

The records share the poles s_k = -zeta_k omega_k +- i omega_d,k; only the amplitudes and
phases (the impact point, the force) differ. The poles are found by ESPRIT on the stacked
Hankel matrices of all records (a multi-record matrix pencil: Roy & Kailath 1989; Hua &
Sarkar 1990): with H_r[i, j] = y_r[i + j], every column of every record's matrix lies in
the span of the vectors (z_k^i)_i, z_k = exp(s_k dt), so the signal subspace U of
[H_1, H_2, ...] is shift invariant, U[1:] = U[:-1] Phi, and the eigenvalues of Phi are the
z_k. The subspace is taken larger than twice the modes wanted (noise and the hand's slow
push-back take the extra dimensions); the amplitudes then follow by linear least squares on
every record, and the modes kept are the under-damped ones in the band that carry the most
energy, no two closer than the records' frequency resolution (1 / their duration) or 2 % of
their frequency (the surplus dimensions, or a slow modulation of the ringing, may split a
strong mode into two nearby poles). Each record is also identified alone with the same order, so a mode's frequency and
damping have a scatter over the records (their standard deviation), which is reported.

Preparation (``prepare_record``): the shock axis from ``start_s`` after the onset (the ball
must be off the strings: the contact is 4-6 ms) for ``length_s``, the mean removed,
zero-phase band-passed to ``band_hz`` (the hand's slow motion below, the sensor's
bandwidth and higher modes above) and decimated to about four times the band's top, so
that the Hankel matrices stay small.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy import linalg as sla
from scipy import signal as sps

from racket_impact_ros.signal.window_math import sample_rate_hz

#: Largest damping ratio taken for a frame mode (beyond it a pole is noise or push-back).
MAX_DAMPING_RATIO = 0.3
#: Signal-subspace dimension per mode wanted, plus a margin (noise, drift).
ORDER_PER_MODE = 2
ORDER_MARGIN = 6
#: A per-record pole is the same mode when its frequency is within this fraction.
MATCH_FRACTION = 0.05
#: Poles closer than this fraction of their frequency (or than the records' resolution) are one
#: mode: a racket's frame modes lie tens of % apart, and a slow modulation of the ringing (the
#: suspension's pendulum motion, a hand) splits one into poles a hertz or two apart.
SAME_MODE_FRACTION = 0.02


@dataclass(frozen=True)
class IdentifiedMode:
    """One frame mode: frequency (Hz), damping ratio (1), their scatter over the records
    (standard deviation; nan with fewer than two records that show the mode), how many
    records showed it alone, and its RMS amplitude over the records at the analysis start
    (m/s^2)."""

    frequency_hz: float
    damping_ratio: float
    frequency_sd_hz: float
    damping_sd: float
    records_seen: int
    amplitude_mps2: float


def prepare_record(accel_mps2: np.ndarray, fs_hz: float, onset_index: int, *, start_s: float = 0.008,
                   length_s: float = 0.12, band_hz: Tuple[float, float] = (40.0, 1500.0)) -> Tuple[np.ndarray, float]:
    """The free-vibration part of one impact's shock-axis samples (m/s^2, sampled at fs_hz,
    the contact starting at ``onset_index``): from ``start_s`` after the onset for
    ``length_s`` (s), mean removed, zero-phase band-passed to ``band_hz`` (Hz) and decimated
    to at least 4 x its top. Returns (samples m/s^2, their rate Hz); ValueError when the
    record is too short or the band does not fit below the Nyquist frequency."""
    lo, hi = band_hz
    if not 0.0 < lo < hi < 0.5 * fs_hz:
        raise ValueError(f'band {band_hz} Hz must lie within (0, {0.5 * fs_hz:g}) Hz')
    pad = int(round(0.02 * fs_hz))            # filter lead-in on both sides, cut after filtering
    i0 = onset_index + int(round(start_s * fs_hz))
    n = int(round(length_s * fs_hz))
    a = np.asarray(accel_mps2, dtype=np.float64)
    if i0 < 0 or i0 + n > a.shape[0] or n < 64:
        raise ValueError(f'record needs {n} samples from index {i0}, has {a.shape[0]}')
    seg = a[max(i0 - pad, 0):min(i0 + n + pad, a.shape[0])]
    lead = i0 - max(i0 - pad, 0)
    seg = seg - seg.mean()
    sos = sps.butter(4, (lo, hi), 'bandpass', fs=fs_hz, output='sos')
    y = sps.sosfiltfilt(sos, seg)[lead:lead + n]
    q = max(int(fs_hz // (4.0 * hi)), 1)
    return (y[::q].copy(), fs_hz / q)


def shared_poles(records: Sequence[np.ndarray], order: int) -> np.ndarray:
    """Discrete poles z (complex, |z| <= 1 for decaying terms) common to ``records``
    (equal-rate sample arrays) by ESPRIT on their stacked Hankel matrices, ``order`` of them."""
    n = min(r.shape[0] for r in records)
    rows = max(order + 2, n // 3)
    samples = [np.asarray(r, dtype=np.float64) for r in records]
    h = np.hstack([sla.hankel(y[:rows], y[rows - 1:n]) for y in samples])   # H_r[i, j] = y_r[i + j]
    u = np.linalg.svd(h, full_matrices=False)[0][:, :order]
    phi = np.linalg.lstsq(u[:-1], u[1:], rcond=None)[0]
    return np.linalg.eigvals(phi)


def fit_amplitudes(records: Sequence[np.ndarray], z: np.ndarray) -> np.ndarray:
    """Complex amplitudes (records x poles, m/s^2 at each record's first sample) of
    y_r[n] = sum_k c_rk z_k^n by linear least squares."""
    n = min(r.shape[0] for r in records)
    v = z[None, :] ** np.arange(n)[:, None]
    y = np.stack([np.asarray(r[:n], dtype=np.complex128) for r in records], axis=1)
    return np.linalg.lstsq(v, y, rcond=None)[0].T


def pole_modes(z: np.ndarray, fs_hz: float) -> Tuple[np.ndarray, np.ndarray]:
    """Undamped natural frequency (Hz) and damping ratio of each discrete pole z at fs_hz."""
    s = np.log(z.astype(np.complex128)) * fs_hz
    omega = np.abs(s)
    return omega / (2.0 * math.pi), -s.real / np.maximum(omega, 1e-12)


def _modes_in_band(z: np.ndarray, amplitudes: np.ndarray, fs_hz: float, band_hz: Tuple[float, float],
                   n_modes: int, resolution_hz: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frequency Hz, damping, RMS amplitude m/s^2) of the at most ``n_modes`` under-damped
    upper-half-plane poles in the band with the largest energy over the records, by frequency.
    A pole within ``resolution_hz`` or ``SAME_MODE_FRACTION`` of a stronger one taken is not a
    mode of its own (surplus subspace dimensions or a slow modulation split a strong mode in
    two): it is dropped."""
    f, zeta = pole_modes(z, fs_hz)
    keep = (z.imag > 0) & (f >= band_hz[0]) & (f <= band_hz[1]) & (zeta > 0) & (zeta < MAX_DAMPING_RATIO)
    if not keep.any():
        return np.empty(0), np.empty(0), np.empty(0)
    f, zeta, z = f[keep], zeta[keep], z[keep]
    amp = np.sqrt(np.mean(np.abs(amplitudes[:, keep]) ** 2, axis=0)) * 2.0   # a conjugate pair's peak
    # energy of a decaying term over the record: |c|^2 / (1 - |z|^2), capped for |z| ~ 1
    energy = amp ** 2 / np.maximum(1.0 - np.abs(z) ** 2, 1e-6)
    taken: List[int] = []
    for j in np.argsort(energy)[::-1]:
        if len(taken) == n_modes:
            break
        if all(abs(f[j] - f[k]) > max(resolution_hz, SAME_MODE_FRACTION * f[k]) for k in taken):
            taken.append(int(j))
    order = np.array(sorted(taken, key=lambda j: f[j]), dtype=int)
    return f[order], zeta[order], amp[order]


def identify_modes(records: Sequence[np.ndarray], fs_hz: float, n_modes: int,
                   band_hz: Tuple[float, float] = (40.0, 1500.0), order: Optional[int] = None) -> List[IdentifiedMode]:
    """The ``n_modes`` strongest frame modes shared by ``records`` (free-vibration samples,
    m/s^2, all at fs_hz, e.g. from ``prepare_record``) in ``band_hz`` (Hz); ``order``: the
    signal subspace's dimension (default 2 per mode + a margin). Fewer modes come back when
    fewer are found. Each mode's scatter is that of the same identification run on each
    record alone, matched by frequency within ``MATCH_FRACTION``."""
    if not records:
        raise ValueError('identify_modes needs at least one record')
    if n_modes < 1:
        raise ValueError(f'n_modes must be >= 1, got {n_modes}')
    order = order or ORDER_PER_MODE * n_modes + ORDER_MARGIN
    resolution_hz = fs_hz / min(r.shape[0] for r in records)    # 1 / record duration
    z = shared_poles(records, order)
    f, zeta, amp = _modes_in_band(z, fit_amplitudes(records, z), fs_hz, band_hz, n_modes, resolution_hz)
    alone = []
    for r in records:
        zr = shared_poles([r], order)
        fr, zr_zeta, _ = _modes_in_band(zr, fit_amplitudes([r], zr), fs_hz, band_hz, order, resolution_hz)
        alone.append((fr, zr_zeta))
    modes = []
    for fk, zk, ak in zip(f, zeta, amp):
        seen_f, seen_z = [], []
        for fr, zr_zeta in alone:
            if fr.shape[0]:
                j = int(np.argmin(np.abs(fr - fk)))
                if abs(fr[j] - fk) <= MATCH_FRACTION * fk:
                    seen_f.append(fr[j])
                    seen_z.append(zr_zeta[j])
        sd = (float(np.std(seen_f, ddof=1)), float(np.std(seen_z, ddof=1))) if len(seen_f) > 1 else (math.nan, math.nan)
        modes.append(IdentifiedMode(float(fk), float(zk), sd[0], sd[1], len(seen_f), float(ak)))
    return modes


def tap_records(times_ns: np.ndarray, shock_mps2: np.ndarray, onsets_ns: Sequence[int], *,
                fs_hz: Optional[float] = None, start_s: float = 0.008, length_s: float = 0.12,
                band_hz: Tuple[float, float] = (40.0, 1500.0)) -> Tuple[List[np.ndarray], float, List[str]]:
    """Free-vibration records (``prepare_record``) of one sensor's shock axis (times int64 ns,
    samples m/s^2, at ``fs_hz``: the stream's rate, or None for the median spacing's) after
    each impact onset (ns). An impact is skipped, with the reason, when its record would run
    past the stream or into the next impact, or holds a gap or a non-finite sample. Returns
    (records m/s^2, their rate Hz, reasons); rate 0 without any."""
    times_ns = np.asarray(times_ns, dtype=np.int64)
    shock_mps2 = np.asarray(shock_mps2, dtype=np.float64)
    fs = sample_rate_hz(fs_hz, times_ns * 1e-9)
    onsets = np.sort(np.asarray(onsets_ns, dtype=np.int64))
    span_ns = int(round((start_s + length_s) * 1e9))
    records, skipped, rate = [], [], 0.0
    for k, onset in enumerate(onsets):
        end = onset + span_ns
        label = f'impact at {onset * 1e-9:.3f} s'
        if k + 1 < onsets.shape[0] and onsets[k + 1] < end:
            skipped.append(f'{label}: the next impact follows within {start_s + length_s:g} s')
            continue
        i0, i1 = np.searchsorted(times_ns, [onset, end])
        if i1 >= times_ns.shape[0]:
            skipped.append(f'{label}: the stream ends before its record does')
            continue
        seg_t, seg = times_ns[i0:i1 + 1], shock_mps2[i0:i1 + 1]
        if not np.all(np.isfinite(seg)) or np.any(np.diff(seg_t) > 1.5e9 / fs):
            skipped.append(f'{label}: a gap or a non-finite sample in its record')
            continue
        try:
            y, rate = prepare_record(shock_mps2, fs, int(i0), start_s=start_s, length_s=length_s, band_hz=band_hz)
        except ValueError as exc:
            skipped.append(f'{label}: {exc}')
            continue
        records.append(y)
    return records, rate, skipped
