#!/usr/bin/env python3
"""Residual differences between the lab simulator and the Kawazoe predictor.

For the seed racket, freely suspended (the paper's rebound-power case) and
hand-held (the shock case), at impact points along the long axis and several
relative speeds, simulate one stroke with the independent simulator and
predict it with the model; print contact time, e, peak force and the grip /
wrist / elbow shock peaks side by side. Nothing is fitted: this is how far
the two disagree.

Usage: sim_vs_model.py [--rigid] [--racket NAME]

--racket: a racket preset (config/rackets.yaml) or YAML file instead of the
seed racket, for both the simulator and the model.

--rigid adds, for the hand-held racket at 30 m/s and impact points every 20 mm
over the face, the impulse (simulated contact force integrated against the
model's half-sine shock force) and the grip sensor's rigid-body velocity
change per unit impulse: simulated, the grip acceleration integrated and
averaged over one period of the held frame's first mode from 2 ms after the
contact (1.1 free periods: 2-10 ms for the seed racket; it averages the mode
out, before the hand pushes back); model, Eq 29's
1/(M_R + M_H) + (x_j - x_G)(x_s - x_G)/I_G. Its slope over the face is what
the rigid part of the inverse estimate reads the location from. The wrist
columns do the same for the wrist sensor (simulated: the forearm at the wrist
joint; model: the layout's wrist point, the joint behind the hand on the
racket + hand + arm body, before the tissue filter, whose gain at DC is 1),
with the impact point where each crosses zero (the wrist's centre of
percussion: a hit there leaves the wrist still) and the slope of the
wrist / grip ratio, which no sensor gain changes.
"""
from __future__ import annotations

import argparse

import numpy as np

from racket_impact_ros import config
from racket_impact_ros.model.predictor import Predictor
from racket_impact_ros.sim.stroke import simulate_stroke

LOCATIONS_M = (0.45, 0.49, 0.525, 0.56, 0.60)
RIGID_LOCATIONS_M = np.arange(0.44, 0.621, 0.02)
RIGID_SPEED_MPS = 30.0
#: the simulated grip velocity is averaged from this long after the contact ends (s) ...
RIGID_WINDOW_START_S = 0.002
#: ... over this many periods of the racket's first (free) mode, 1.1 for the hand's lowering
#: of it: one period of the held frame's first mode (8 ms for the seed racket's 138 Hz)
RIGID_WINDOW_PERIODS = 1.1
SPEEDS_MPS = (15.0, 30.0)
SHOCK_WINDOW_S = 0.05


def model(racket: str) -> Predictor:
    """The predictor with ``racket`` and the package's other default presets."""
    presets = {k: config.resolve(k) for k in ('ball', 'strings', 'arm', 'layout')}
    return Predictor(racket=config.resolve('racket', racket), **presets)


def sim_row(racket: str, x: float, v: float, support: str) -> dict:
    """Simulated contact time, e, peak force and shock peaks (|max| over 50 ms)."""
    stroke = simulate_stroke(location_m=x, ball_speed_mps=v, racket=racket,
                             config='free' if support == 'free' else 'hand')
    contact = stroke.contact
    peaks = {}
    in_window = stroke.response_t <= SHOCK_WINDOW_S
    for sensor in ('grip', 'wrist', 'elbow'):
        channel = stroke.response.get(f'{sensor}_z')
        peaks[sensor] = float(np.max(np.abs(channel[in_window]))) if channel is not None else float('nan')
    return {'contact_time_s': contact.contact_time, 'e': stroke.e, 'peak_force_n': float(np.max(contact.force)),
            **peaks}


def model_row(predictor: Predictor, x: float, v: float, support: str) -> dict:
    """The predictor's numbers for the same stroke (ball at v, racket at rest)."""
    p = predictor.predict(ball_speed_in_mps=v, racket_speed_mps=0.0, location_m=x, support=support,
                          waveforms=False, numerical=True)
    return {'contact_time_s': p.contact_time_s, 'contact_time_numerical_s': p.contact_time_numerical_s,
            'e': p.rebound_power_coefficient_e, 'peak_force_n': p.peak_force_numerical_n or p.peak_force_n,
            'grip': p.grip_peak_accel_mps2, 'wrist': p.wrist_peak_accel_mps2, 'elbow': p.elbow_peak_accel_mps2}


def rigid_row(predictor: Predictor, racket: str, x: float, v: float) -> dict:
    """Impulse (N s) and grip velocity change per impulse (m/s per N s), simulated and modelled."""
    stroke = simulate_stroke(location_m=x, ball_speed_mps=v, racket=racket, config='hand')
    contact = stroke.contact
    impulse = float(np.trapezoid(contact.force, contact.t))
    t = stroke.response_t
    start = contact.t[-1] + RIGID_WINDOW_START_S
    after = (t >= start) & (t < start + RIGID_WINDOW_PERIODS / predictor.racket.mode_frequency_hz[0])

    def per_impulse(channel: str) -> float:
        """The channel's velocity (its acceleration integrated) averaged in the window, per N s."""
        return float((np.cumsum(stroke.response[channel]) * (t[1] - t[0]))[after].mean()) / impulse

    p = predictor.predict(ball_speed_in_mps=v, racket_speed_mps=0.0, location_m=x, support='hand', waveforms=False)
    per_force = predictor.rigid_accel_per_force(x)
    return {'x': x, 'impulse_sim': impulse, 'impulse_model': 2.0 * p.shock_peak_force_n * p.shock_contact_time_s / np.pi,
            'grip_per_impulse_sim': per_impulse('grip_z'),
            'grip_per_impulse_model': per_force['grip'],
            'wrist_per_impulse_sim': per_impulse('wrist_z'),
            'wrist_per_impulse_model': per_force['wrist']}


def zero_crossing_m(x: np.ndarray, y: np.ndarray) -> float:
    """Where the straight line fitted to y(x) crosses zero (m; may lie off the face)."""
    slope, intercept = np.polyfit(x, y, 1)
    return float(-intercept / slope)


def print_rigid(predictor: Predictor, racket: str) -> None:
    """The --rigid table and the slopes of grip velocity per impulse over the face."""
    rows = [rigid_row(predictor, racket, float(x), RIGID_SPEED_MPS) for x in RIGID_LOCATIONS_M]
    print('\n| x (mm) | impulse sim / model (N s) | grip velocity per impulse sim / model (m/s per N s) '
          '| wrist velocity per impulse sim / model |')
    print('|---|---|---|---|')
    for r in rows:
        print(f"| {r['x'] * 1e3:.0f} | {r['impulse_sim']:.3f} / {r['impulse_model']:.3f} | "
              f"{r['grip_per_impulse_sim']:.3f} / {r['grip_per_impulse_model']:.3f} | "
              f"{r['wrist_per_impulse_sim']:+.3f} / {r['wrist_per_impulse_model']:+.3f} |")
    x = np.array([r['x'] for r in rows])
    for key in ('grip_per_impulse_sim', 'grip_per_impulse_model', 'wrist_per_impulse_sim', 'wrist_per_impulse_model'):
        slope = np.polyfit(x, [r[key] for r in rows], 1)[0]
        print(f'{key}: slope {slope:.2f} per m over the face')
    for source in ('sim', 'model'):
        wrist = np.array([r[f'wrist_per_impulse_{source}'] for r in rows])
        ratio = wrist / np.array([r[f'grip_per_impulse_{source}'] for r in rows])
        print(f'wrist ({source}): zero at {zero_crossing_m(x, wrist) * 1e3:.0f} mm; wrist / grip ratio slope '
              f'{np.polyfit(x, ratio, 1)[0]:.2f} per m')


def main() -> None:
    """Print the comparison tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rigid', action='store_true', help='also the impulse and grip rigid-velocity table')
    parser.add_argument('--racket', default=config.DEFAULTS['racket'], help='racket preset name or YAML file')
    args = parser.parse_args()
    predictor = model(args.racket)
    print('| support | x (mm) | v (m/s) | T_c sim / model (ms) | e sim / model | F_peak sim / model (N) '
          '| grip peak sim / model (m/s^2) | wrist peak sim / model | elbow peak sim / model |')
    print('|---|---|---|---|---|---|---|---|---|')
    ratios = {k: [] for k in ('contact_time_s', 'e', 'peak_force_n', 'grip', 'wrist', 'elbow')}
    for support in ('free', 'hand'):
        for x in LOCATIONS_M:
            for v in SPEEDS_MPS:
                s, m = sim_row(args.racket, x, v, support), model_row(predictor, x, v, support)
                for key in ratios:
                    if support == 'hand' or key in ('contact_time_s', 'e', 'peak_force_n'):
                        ratios[key].append(m[key] / s[key])
                shock = (f"{s['grip']:.0f} / {m['grip']:.0f} | {s['wrist']:.0f} / {m['wrist']:.0f} | "
                         f"{s['elbow']:.0f} / {m['elbow']:.0f}") if support == 'hand' else '-- | -- | --'
                print(f"| {support} | {x * 1e3:.0f} | {v:.0f} | {s['contact_time_s'] * 1e3:.2f} / "
                      f"{m['contact_time_s'] * 1e3:.2f} | {s['e']:.3f} / {m['e']:.3f} | "
                      f"{s['peak_force_n']:.0f} / {m['peak_force_n']:.0f} | {shock} |")
    print()
    print('| quantity | model / simulator: median | min | max |')
    print('|---|---|---|---|')
    for key, values in ratios.items():
        values = np.asarray(values)
        print(f'| {key} | {np.median(values):.2f} | {values.min():.2f} | {values.max():.2f} |')
    if args.rigid:
        print_rigid(predictor, args.racket)


if __name__ == '__main__':
    main()
