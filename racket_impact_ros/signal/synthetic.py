"""Synthetic accelerometer sessions for detector tests and benchmarks.

Deliberately simple and independent of the lab simulator (``racket_impact_ros.sim``):
swing = gravity (slowly rotating) + centripetal (up to ~200 m/s^2 along -x,
slowly varying) + tangential (tens of m/s^2 along -z) + random low-frequency
(< 20 Hz) components; impact = contact force (half-sine, or a smoother
Hertz-like sin^1.5) applied to a rigid-body term plus damped modes
(acceleration / force = w s^2 / (s^2 + 2 zeta w s + w^2)); sensor = white
noise, optional clipping at a range, optional clock offset and drift.
Ground truth: the contact start of every impact.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy import signal as sps

from racket_impact_ros.streams import SensorStream

FINE_FS = 200_000.0


@dataclass
class SensorSpec:
    rate_hz: float = 20_000.0
    noise_mps2: float = 1.0
    range_mps2: Optional[float] = None
    gain: float = 1.0            # impact response relative to the grip
    damping_factor: float = 1.0  # modal damping multiplier (wrist 3x)
    delay_s: float = 0.0         # extra propagation delay of the response
    lowpass_hz: Optional[float] = None   # extra response low-pass (elbow)
    clock_offset_s: float = 0.0  # stamp = true time + offset + drift * t
    drift_ppm: float = 0.0
    start_s: float = 0.0
    stop_s: Optional[float] = None


@dataclass
class ImpactSpec:
    time_s: float
    peak_mps2: float = 800.0
    contact_s: float = 0.0045
    shape: str = 'halfsine'      # or 'hertz'
    sign: float = 1.0
    modes: Tuple[Tuple[float, float, float], ...] = ((150.0, 0.02, 0.6), (520.0, 0.03, 0.25))
    rigid: float = 1.0


def impact_response(imp: ImpactSpec, damping_factor: float = 1.0, lowpass_hz: Optional[float] = None,
                    duration_s: float = 0.4) -> Tuple[np.ndarray, np.ndarray]:
    """Shock-axis response on the fine grid from contact start (t=0)."""
    n = int(duration_s * FINE_FS)
    t = np.arange(n) / FINE_FS
    ph = np.clip(t / imp.contact_s, 0.0, 1.0)
    f = np.where(t < imp.contact_s, np.sin(np.pi * ph), 0.0)
    if imp.shape == 'hertz':
        f = f ** 1.5
    a = imp.rigid * f
    for fk, zk, wk in imp.modes:
        w = 2 * np.pi * fk
        z = min(zk * damping_factor, 0.5)
        b, aa = sps.bilinear([1.0, 0.0, 0.0], [1.0, 2 * z * w, w * w], fs=FINE_FS)
        a = a + wk * sps.lfilter(b, aa, f)
    if lowpass_hz:
        sos = sps.butter(2, lowpass_hz, fs=FINE_FS, output='sos')
        a = sps.sosfilt(sos, a)
    a = a / np.max(np.abs(a[: int(0.05 * FINE_FS)])) * imp.peak_mps2 * imp.sign
    return t, a


@dataclass
class SyntheticSession:
    streams: Dict[str, SensorStream]
    impacts: List[ImpactSpec]
    swings: List[float]
    duration_s: float
    truth_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))


def make_session(duration_s: float, impacts: Sequence[ImpactSpec], sensors: Dict[str, SensorSpec],
                 seed: int = 0, swings: Optional[Sequence[float]] = None,
                 swing_tangential_mps2: float = 40.0, swing_centripetal_mps2: float = 200.0,
                 t0_ns: int = 1_700_000_000_000_000_000) -> SyntheticSession:
    """Build sensor streams.  ``swings``: swing-centre times (s); by default one per impact."""
    rng = np.random.default_rng(seed)
    swing_times = list(swings) if swings is not None else [i.time_s - 0.02 for i in impacts]
    swing_par = [(ts, rng.uniform(0.5, 1.0) * swing_tangential_mps2, rng.uniform(0.3, 1.0) * swing_centripetal_mps2,
                  rng.uniform(0.06, 0.12)) for ts in swing_times]
    # slow random components (2-18 Hz), shared by all sensors with random scaling
    nlow = 6
    lf = rng.uniform(2.0, 18.0, nlow)
    lph = rng.uniform(0, 2 * np.pi, (nlow, 3))
    lam = rng.uniform(1.0, 6.0, (nlow, 3))
    grav_f = rng.uniform(0.05, 0.3)
    streams: Dict[str, SensorStream] = {}
    for si, (name, spec) in enumerate(sensors.items()):
        stop = duration_s if spec.stop_s is None else min(spec.stop_s, duration_s)
        tt = np.arange(spec.start_s, stop, 1.0 / spec.rate_hz)       # true times (s)
        n = tt.shape[0]
        acc = np.zeros((n, 3))
        th = 2 * np.pi * grav_f * tt + si
        acc[:, 0] += 9.81 * np.cos(th) * 0.7
        acc[:, 1] += 9.81 * np.sin(th) * 0.3
        acc[:, 2] += 9.81 * np.sin(th) * 0.65
        for k in range(nlow):
            acc += lam[k][None, :] * np.sin(2 * np.pi * lf[k] * tt[:, None] + lph[k][None, :])
        for ts, at, ac, sw in swing_par:
            i0, i1 = np.searchsorted(tt, [ts - 5 * sw, ts + 5 * sw])
            u = (tt[i0:i1] - ts) / sw
            bump = np.exp(-0.5 * u * u)
            acc[i0:i1, 2] -= at * bump * (1 - u * 0.5) * spec.gain ** 0.3
            acc[i0:i1, 0] -= ac * bump ** 2 * spec.gain ** 0.3
            acc[i0:i1, 1] += 0.3 * at * u * bump
        for imp in impacts:
            tf, af = impact_response(imp, spec.damping_factor, spec.lowpass_hz)
            start = imp.time_s + spec.delay_s
            i0, i1 = np.searchsorted(tt, [start, start + tf[-1]])
            if i1 > i0:
                resp = np.interp(tt[i0:i1] - start, tf, af) * spec.gain
                acc[i0:i1, 2] += resp
                acc[i0:i1, 0] += 0.15 * resp
                acc[i0:i1, 1] += 0.08 * resp
        acc += rng.normal(0.0, spec.noise_mps2, acc.shape)
        if spec.range_mps2:
            acc = np.clip(acc, -spec.range_mps2, spec.range_mps2)
        stamps = t0_ns + np.round((tt * (1 + spec.drift_ppm * 1e-6) + spec.clock_offset_s) * 1e9).astype(np.int64)
        streams[name] = SensorStream(name, f'{name}_accel_link', stamps, acc.astype(np.float32), spec.rate_hz)
    truth = t0_ns + np.round(np.array([i.time_s for i in impacts]) * 1e9).astype(np.int64)
    return SyntheticSession(streams, list(impacts), swing_times, duration_s, truth)


def random_impacts(rng: np.random.Generator, duration_s: float, spacing_s: Tuple[float, float] = (1.0, 3.0),
                   peak_range: Tuple[float, float] = (200.0, 3000.0), start_s: float = 0.5,
                   shapes: Sequence[str] = ('halfsine',)) -> List[ImpactSpec]:
    """Impacts at random spacings with random (log-uniform) peaks, contact 4-5 ms, mode sets."""
    out = []
    t = start_s
    while True:
        t += rng.uniform(*spacing_s)
        if t > duration_s - 0.5:
            break
        peak = float(np.exp(rng.uniform(np.log(peak_range[0]), np.log(peak_range[1]))))
        modes = ((rng.uniform(120, 180), rng.uniform(0.01, 0.03), rng.uniform(0.3, 1.0)),
                 (rng.uniform(400, 600), rng.uniform(0.01, 0.03), rng.uniform(0.1, 0.5)))
        out.append(ImpactSpec(time_s=round(t, 6), peak_mps2=peak, contact_s=rng.uniform(0.004, 0.005),
                              shape=str(rng.choice(list(shapes))), sign=float(rng.choice([1.0, -1.0])),
                              modes=modes, rigid=rng.uniform(0.5, 1.5)))
    return out


def default_sensors(grip_hz: float = 20_000.0, wrist_hz: float = 20_000.0, elbow_hz: float = 20_000.0,
                    noise: float = 1.0) -> Dict[str, SensorSpec]:
    """Grip, wrist and elbow sensors at the given rates (Hz) with white noise of std ``noise`` (m/s^2);
    wrist and elbow responses weaker, more damped, delayed and drifting relative to the grip."""
    return {
        'grip': SensorSpec(rate_hz=grip_hz, noise_mps2=noise),
        'wrist': SensorSpec(rate_hz=wrist_hz, noise_mps2=noise, gain=0.3, damping_factor=3.0, delay_s=0.0005,
                            clock_offset_s=0.0, drift_ppm=20.0),
        'elbow': SensorSpec(rate_hz=elbow_hz, noise_mps2=noise, gain=0.1, damping_factor=4.0, delay_s=0.002,
                            lowpass_hz=300.0, drift_ppm=-15.0),
    }
