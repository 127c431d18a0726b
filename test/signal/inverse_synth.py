"""A small forward model for the inverse-estimate tests, written here and
independent of racket_impact_ros: rigid-body half-sine pulse (racket + arm
mass at the hand) plus two damped modes of a uniform free-free beam, and a
'measurement' generator (swing baseline, gravity, bias, noise, a sensor
low-pass different from the estimator's, an onset error)."""
from __future__ import annotations

import math

import numpy as np
from scipy import signal as sps

L = 0.685
M_R = 0.342
X_CG_RACKET = 0.310
I_G0 = 0.0142
X_HAND = 0.05
M_H = 0.756
M_SYS = M_R + M_H
X_G = (M_R * X_CG_RACKET + M_H * X_HAND) / M_SYS
I_G = I_G0 + M_R * (X_CG_RACKET - X_G) ** 2 + M_H * (X_G - X_HAND) ** 2
M_BALL = 0.057
E_BG = 0.8
SENSOR_X = {'grip': 0.210, 'wrist': X_HAND}
BETA_L = (4.730041, 7.853205)
FREQ = (138.0, 395.0)
ZETA_GRIP = (0.015, 0.02)
WRIST_DAMPING = 3.0
MODAL_SCALE = 0.3
FACE = (0.365, 0.685)


def beam_mode(k: int, x):
    """Free-free uniform beam mode k (0-based), mass-normalised for M_R."""
    bl = BETA_L[k]
    b = bl / L
    sig = (math.cosh(bl) - math.cos(bl)) / (math.sinh(bl) - math.sin(bl))
    x = np.asarray(x, dtype=float)
    shape = np.cosh(b * x) + np.cos(b * x) - sig * (np.sinh(b * x) + np.sin(b * x))
    return shape / math.sqrt(M_R)


def contact_time(v: float) -> float:
    return 0.0045 * (v / 30.0) ** -0.15


def rigid_waveforms(x: float, v: float, t, contact_scale=1.0):
    """The rigid-body part of ``waveforms`` alone (half-sine force x rigid-body
    acceleration per newton at each sensor)."""
    return waveforms(x, v, t, modal_scale=0.0, contact_scale=contact_scale)


def waveforms(x: float, v: float, t, freq_scale=(1.0, 1.0), modal_scale=MODAL_SCALE, contact_scale=1.0,
              damping_scale=1.0, gains=None, modal_location_shift_m=0.0):
    """Shock-axis acceleration (m/s^2) per sensor at times t (s) after contact start, for a
    hit at x (m from the grip end) at relative speed v (m/s); the modes are excited as by
    a hit at x + modal_location_shift_m (m), i.e. mode shapes whose face nodes sit that
    much further in."""
    t = np.asarray(t, dtype=float)
    m_r = 1.0 / (1.0 / M_SYS + (x - X_G) ** 2 / I_G)
    tc = contact_time(v) * contact_scale
    impulse = v * (1.0 + E_BG) * M_BALL / (1.0 + M_BALL / m_r)
    f_max = math.pi / (2.0 * tc) * impulse
    pulse = np.where((t >= 0) & (t <= tc), f_max * np.sin(np.pi * np.clip(t, 0, tc) / tc), 0.0)
    out = {}
    for name, xs in SENSOR_X.items():
        rigid = 1.0 / M_SYS + (x - X_G) * (xs - X_G) / I_G
        a = pulse * rigid
        for k in range(2):
            f = FREQ[k] * freq_scale[k]
            w = 2 * math.pi * f
            zeta = ZETA_GRIP[k] * (WRIST_DAMPING if name == 'wrist' else 1.0) * damping_scale
            spec = 2 * f_max * tc * abs(math.cos(math.pi * f * tc)) / (math.pi * abs(1 - (2 * f * tc) ** 2))
            amp = modal_scale * w * float(beam_mode(k, xs) * beam_mode(k, x + modal_location_shift_m)) * spec
            a = a + np.where(t >= 0, -amp * np.exp(-zeta * w * t) * np.sin(w * t), 0.0)
        out[name] = a * (1.0 if gains is None else gains.get(name, 1.0))
    return out


def measure(x, v, rng, fs=20000.0, noise=2.0, onset_error_s=None, sensor_bw_hz=3000.0,
            t_before=0.010, t_after=0.045, swing=True, forward=waveforms, sensors=('grip', 'wrist')):
    """Measured windows: times relative to the detected onset, which is off
    the true contact start by onset_error_s (random within +-0.8 ms if None)."""
    if onset_error_s is None:
        onset_error_s = rng.uniform(-0.8e-3, 0.8e-3)
    n = int(round((t_before + t_after) * fs))
    t = -t_before + np.arange(n) / fs + rng.uniform(0, 1 / fs)
    clean = forward(x, v, t - onset_error_s)
    sos = sps.butter(2, sensor_bw_hz, fs=fs, output='sos')
    times, acc, rates = {}, {}, {}
    for s in sensors:
        a = clean[s].copy()
        if swing:
            ph = rng.uniform(0, 2 * np.pi, 3)
            a = a + 9.81 * math.cos(ph[0]) + 30.0 * np.sin(2 * np.pi * 6.0 * t + ph[1]) \
                + 8.0 * np.sin(2 * np.pi * 22.0 * t + ph[2]) + rng.normal(0, 0.5)
        a = sps.sosfilt(sos, a, zi=sps.sosfilt_zi(sos) * a[0])[0]
        a = a + rng.normal(0, noise, a.size)
        xyz = np.zeros((n, 3))
        xyz[:, 0] = rng.normal(0, noise, n)
        xyz[:, 2] = a
        times[s], acc[s], rates[s] = t, xyz, fs
    return times, acc, rates, onset_error_s
