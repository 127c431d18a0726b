"""Accelerometer model: mount, bandwidth, anti-aliasing, noise, ADC, clipping, jitter, dropouts."""
from __future__ import annotations

from typing import Optional, Tuple

import numpy as np
from scipy import signal

from racket_impact_ros.sim.parameters import SensorModel

G0 = 9.80665
NOISE_SEGMENT = 65536  # samples per independent noise/jitter/dropout segment (chunk-size independent)


def mount_sos(model: SensorModel, rate: float) -> Optional[np.ndarray]:
    """Base-excited strap/skin mount: (2 zeta w s + w^2)/(s^2 + 2 zeta w s + w^2), bilinear, prewarped."""
    f = model.mount_frequency_hz
    if f <= 0 or f >= 0.45 * rate:
        return None
    w = 2 * np.pi * f
    z = model.mount_damping_ratio
    wp = 2 * rate * np.tan(w / (2 * rate))
    b, a = signal.bilinear([2 * z * wp, wp * wp], [1.0, 2 * z * wp, wp * wp], fs=rate)
    return signal.tf2sos(b, a)


def bandwidth_sos(model: SensorModel, rate: float) -> Optional[np.ndarray]:
    """The sensor's own 2nd-order (Butterworth) low-pass at bandwidth_hz."""
    if model.bandwidth_hz >= 0.45 * rate:
        return None
    return signal.butter(2, model.bandwidth_hz, fs=rate, output='sos')


def anti_alias_sos(fs: float, rate: float, fraction: float, order: int) -> Optional[np.ndarray]:
    """Zero-phase anti-alias low-pass at fraction*fs applied on the internal grid before sampling."""
    cutoff = fraction * fs
    if cutoff >= 0.45 * rate:
        return None
    return signal.butter(int(order), cutoff, fs=rate, output='sos')


def sensor_dynamics(x: np.ndarray, model: SensorModel, rate: float) -> np.ndarray:
    """Causal mount + bandwidth filtering on a fine grid (x along axis 0, starting at rest)."""
    y = x
    for sos in (mount_sos(model, rate), bandwidth_sos(model, rate)):
        if sos is not None:
            y = signal.sosfilt(sos, y, axis=0)
    return y


def zero_phase(x: np.ndarray, sos: Optional[np.ndarray]) -> np.ndarray:
    """Forward-backward (zero-phase) filtering of x along axis 0; x itself if ``sos`` is None."""
    if sos is None:
        return x
    return signal.sosfiltfilt(sos, x, axis=0, padtype=None)


def noise_rms(model: SensorModel, fs: float) -> float:
    """Per-axis white-noise rms: noise density times sqrt(min(bandwidth, fs/2))."""
    return model.noise_density_mps2_per_rthz * np.sqrt(min(model.bandwidth_hz, fs / 2.0))


def segment_draws(seed: int, sensor_index: int, segment: int, model: SensorModel,
                  fs: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(noise (S,3), jitter_s (S,), keep mask (S,)) for one fixed segment of samples, reproducible."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 7, sensor_index, segment])))
    noise = rng.standard_normal((NOISE_SEGMENT, 3)) * noise_rms(model, fs)
    jitter = rng.standard_normal(NOISE_SEGMENT) * model.jitter_rms_ns * 1e-9
    keep = np.ones(NOISE_SEGMENT, dtype=bool)
    if model.dropout_rate_per_s > 0:
        count = rng.poisson(model.dropout_rate_per_s * NOISE_SEGMENT / fs)
        starts = rng.integers(0, NOISE_SEGMENT, count)
        lengths = rng.geometric(1.0 / max(model.dropout_mean_samples, 1.0), count)
        for s, n in zip(starts, lengths):
            keep[s:s + n] = False
    return noise, jitter, keep


def adc(values: np.ndarray, model: SensorModel) -> Tuple[np.ndarray, np.ndarray]:
    """Quantise to adc_bits over +-range and clip; returns (codes in m/s^2, saturated mask)."""
    full = model.range_g * G0
    lsb = 2.0 * full / (2 ** int(model.adc_bits))
    saturated = np.abs(values) >= full
    q = np.round(values / lsb) * lsb
    return np.clip(q, -full, full), saturated
