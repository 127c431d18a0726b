"""Inverse-estimate benchmark: cost per estimate as ratios against baselines
measured in the same run, and recovery on synthetic sessions.

    .venv/bin/python bench/bench_inverse.py [--n 100] [--noise 5] [--rate 20000]

Baselines: (a) one direct call of the forward model (Predictor.waveforms) on
the fit window's sample times -- what every evaluation of a fit without the
surrogate would cost, at least; (b) real time: the fit window's duration
(the estimate must keep up with impacts, not with samples).

Data: the forward model's own waveforms (self-consistent), with a swing
baseline, gravity, bias, white noise, a 3 kHz 2nd-order sensor low-pass and
an onset error of up to +-0.8 ms; and a *mismatched* set where the data come
from a predictor whose racket modes are 3 % higher and 1.5x more damped and
whose hand and forearm are 20 % / 10 % heavier -- a stand-in for the higher-fidelity
simulator until its sessions can be fed here. Nothing is tuned on these.
"""
from __future__ import annotations

import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from scipy import signal as sps  # noqa: E402

from racket_impact_ros import config  # noqa: E402
from racket_impact_ros.model.predictor import Predictor  # noqa: E402
from racket_impact_ros.signal.inverse import make_estimator  # noqa: E402

KINDS = ('racket', 'ball', 'strings', 'arm', 'layout')


def measure(forward, x, v, rng, fs, noise, t_before=0.010, t_after=0.045, bw=3000.0):
    err = rng.uniform(-0.8e-3, 0.8e-3)
    n = int(round((t_before + t_after) * fs))
    t = -t_before + np.arange(n) / fs
    clean = forward(x, v, t - err)
    sos = sps.butter(2, bw, fs=fs, output='sos')
    times, acc, rates = {}, {}, {}
    for s in ('grip', 'wrist'):
        ph = rng.uniform(0, 2 * np.pi, 3)
        a = clean[s] + 9.81 * math.cos(ph[0]) + 30.0 * np.sin(2 * np.pi * 6.0 * t + ph[1]) \
            + 8.0 * np.sin(2 * np.pi * 22.0 * t + ph[2]) + rng.normal(0, 0.5)
        a = sps.sosfilt(sos, a, zi=sps.sosfilt_zi(sos) * a[0])[0] + rng.normal(0, noise, n)
        times[s], acc[s], rates[s] = t, a, fs
    return times, acc, rates, err


def run(est, forward, n, fs, noise, seed):
    rng = np.random.default_rng(seed)
    lo, hi = est.bounds_location_m
    rows, flags = [], {}
    for _ in range(n):
        x = rng.uniform(lo + 0.005, hi - 0.005)
        v = rng.uniform(10.0, 55.0)
        times, acc, rates, err = measure(forward, x, v, rng, fs, noise)
        t0 = time.perf_counter()
        e = est.estimate(times, acc, rates)
        dt = time.perf_counter() - t0
        for f in e.flags:
            flags[f] = flags.get(f, 0) + 1
        rows.append((e.location_m - x, (e.relative_speed_mps - v) / v, (e.location_m - x) / e.location_sigma_m,
                     (e.relative_speed_mps - v) / e.relative_speed_sigma_mps, e.location_sigma_m,
                     e.relative_speed_sigma_mps / v, dt, e.n_evaluations, e.onset_shift_s - err))
    return np.array(rows), flags


def report(name, a, flags):
    rms = lambda c: float(np.sqrt(np.nanmean(a[:, c] ** 2)))  # noqa: E731
    print(f'{name}: location RMS {1e3 * rms(0):.2f} mm (max {1e3 * np.nanmax(np.abs(a[:, 0])):.2f}), '
          f'speed RMS {100 * rms(1):.2f} % (max {100 * np.nanmax(np.abs(a[:, 1])):.2f}), '
          f'onset RMS {1e6 * rms(8):.0f} us')
    print(f'    median sigma: location {1e3 * np.nanmedian(a[:, 4]):.2f} mm, speed {100 * np.nanmedian(a[:, 5]):.2f} %; '
          f'|z|<3: location {np.mean(np.abs(a[:, 2]) < 3):.2f}, speed {np.mean(np.abs(a[:, 3]) < 3):.2f}; '
          f'flags {flags}')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--n', type=int, default=100)
    ap.add_argument('--noise', type=float, default=5.0, help='white noise sigma at the sensor rate, m/s^2')
    ap.add_argument('--rate', type=float, default=20000.0)
    args = ap.parse_args()

    parts = [config.resolve(k) for k in KINDS]
    pred = Predictor(*parts)
    t0 = time.perf_counter()
    est = make_estimator(pred)
    build = time.perf_counter() - t0
    print(f'surrogate: build {build:.2f} s (cache {est.cache_status}), relative error {est.surrogate_error:.2e}, '
          f'ranks {{{", ".join(f"{s}: {int(tb.rank.max())}" for s, tb in est.surrogate.tables.items())}}}')

    # baselines in this run
    t_win = np.arange(-est.window_pre_s, est.window_post_s, 1.0 / args.rate)
    reps = 50
    t0 = time.perf_counter()
    for _ in range(reps):
        pred.waveforms(0.5, 30.0, t_win)
    direct = (time.perf_counter() - t0) / reps
    real_time = est.window_pre_s + est.window_post_s

    a, flags = run(est, pred.waveforms, args.n, args.rate, args.noise, seed=1)
    med = float(np.median(a[:, 6]))
    p90 = float(np.percentile(a[:, 6], 90))
    print(f'cost per estimate: median {1e3 * med:.2f} ms, p90 {1e3 * p90:.2f} ms, '
          f'median {np.median(a[:, 7]):.0f} model evaluations')
    print(f'    = {med / direct:.1f} x one direct forward call on the window ({1e3 * direct:.2f} ms); '
          f'{med / real_time:.2f} x real time of the {1e3 * real_time:.0f} ms window')
    report('self-consistent', a, flags)

    racket, ball, strings, arm, layout = parts
    other = dataclasses.replace(racket, mode_frequency_hz=tuple(1.03 * f for f in racket.mode_frequency_hz),
                                mode_damping_ratio=tuple(1.5 * z for z in racket.mode_damping_ratio))
    other_arm = dataclasses.replace(arm, hand_mass_kg=1.2 * arm.hand_mass_kg,
                                    forearm_mass_kg=1.1 * arm.forearm_mass_kg)
    truth = Predictor(other, ball, strings, other_arm, layout)
    a2, flags2 = run(est, truth.waveforms, args.n, args.rate, args.noise, seed=2)
    report('mismatched (modes +3 %, damping x1.5, hand mass x1.2, forearm mass x1.1)', a2, flags2)


if __name__ == '__main__':
    main()
