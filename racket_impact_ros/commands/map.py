"""``racket-impact map``: face maps along the long axis (paper Fig 10, 12), rackets side by side.

For each racket: rebound power coefficient e (freely suspended, the paper's
lab definition), ball speed out with the simple forehand swing model
(v_racket = L_X sqrt(pi N_s / I_s), incoming ball at --ball-speed) and the
wrist's |peak| shock acceleration (racket-arm system) at each location along
the face's long axis. Writes PNGs (matplotlib, Agg) and the numbers as JSON.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Dict, List

import numpy as np

from racket_impact_ros.commands._model_args import add_preset_arguments, build_predictor, parse_number
from racket_impact_ros.model.predictor import Predictor

QUANTITIES = (
    ('rebound_power_coefficient_e', 'rebound power coefficient e (free)', '1', 1.0, 'map_rebound_power_e.png'),
    ('ball_speed_out_mps', 'ball speed out (swing model)', 'm/s', 1.0, 'map_ball_speed_out.png'),
    ('wrist_peak_accel_mps2', 'wrist |peak| shock', 'km/s$^2$', 1e-3, 'map_wrist_shock.png'),
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``map`` sub-command."""
    parser = subparsers.add_parser('map', help='face maps of e, ball speed and wrist shock (PNG)',
                                   description=__doc__.splitlines()[0])
    parser.add_argument('--racket', action='append', default=None,
                        help='racket preset or YAML file; repeat to compare (default seed_graphite)')
    add_preset_arguments(parser, racket=False)
    parser.add_argument('--out', required=True, help='output directory for the PNG and JSON files')
    parser.add_argument('--ball-speed', default='10', help='incoming ball speed, m/s (default 10)')
    parser.add_argument('--shoulder-torque', default=None, help='shoulder torque N_s, N m (default: arm preset)')
    parser.add_argument('--points', default='41', help='locations per racket along the face (default 41)')
    parser.set_defaults(func=run)


def face_map(predictor: Predictor, ball_speed_mps: float, torque_nm: float, n_points: int) -> Dict[str, List[float]]:
    """Quantities along the long axis of the face for one racket."""
    r = predictor.racket
    locations = np.linspace(r.face_centre_from_grip_end_m - r.face_half_length_m,
                            r.face_centre_from_grip_end_m + r.face_half_length_m, n_points)
    v_racket = predictor.swing_speed_mps(locations, torque_nm)
    out: Dict[str, List[float]] = {'location_m': locations.tolist(), 'racket_speed_mps': v_racket.tolist()}
    for key, *_ in QUANTITIES:
        out[key] = []
    out['cor_e_r'] = []
    for x, v_r in zip(locations, v_racket):
        pred = predictor.predict(ball_speed_mps, float(v_r), float(x), support='free', duration_s=0.05)
        for key in [q[0] for q in QUANTITIES] + ['cor_e_r']:
            out[key].append(float(getattr(pred, key)))
    return out


def _plot(maps: Dict[str, Dict[str, List[float]]], rackets: Dict[str, object], out: Path,
          ball_speed: float, torque: float) -> List[Path]:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    written = []
    names = list(maps)
    fig, axes = plt.subplots(len(QUANTITIES), len(names), figsize=(4.2 * len(names), 9), squeeze=False,
                             sharey='row')
    for col, name in enumerate(names):
        r = rackets[name]
        x_mm = np.array(maps[name]['location_m']) * 1e3
        for row, (key, label, unit, scale, _file) in enumerate(QUANTITIES):
            ax = axes[row][col]
            ax.plot(x_mm, np.array(maps[name][key]) * scale, color=f'C{col}', label=name)
            ax.axvline(r.face_centre_from_grip_end_m * 1e3, color='0.6', ls=':', label='face centre')
            ax.set_xlabel('impact location from grip end (mm)')
            ax.set_ylabel(f'{label} ({unit})')
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
            if row == 0:
                ax.set_title(name)
    fig.suptitle(f'Face maps along the long axis: ball {ball_speed:g} m/s, shoulder torque {torque:g} N m')
    fig.tight_layout()
    path = out / 'face_maps_side_by_side.png'
    fig.savefig(path, dpi=110)
    plt.close(fig)
    written.append(path)
    for key, label, unit, scale, file_name in QUANTITIES:
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for col, name in enumerate(names):
            r = rackets[name]
            offset_mm = (np.array(maps[name]['location_m']) - r.face_centre_from_grip_end_m) * 1e3
            ax.plot(offset_mm, np.array(maps[name][key]) * scale, color=f'C{col}', label=name)
        ax.set_xlabel('distance from face centre along the long axis (mm, + towards the tip)')
        ax.set_ylabel(f'{label} ({unit})')
        ax.set_title(f'{label}: ball {ball_speed:g} m/s, N_s {torque:g} N m')
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = out / file_name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def run(args: argparse.Namespace) -> int:
    """Compute the maps, write PNGs and face_maps.json into --out."""
    ball_speed = parse_number('--ball-speed', args.ball_speed, minimum=0.0)
    torque = parse_number('--shoulder-torque', args.shoulder_torque, strictly_positive=True)
    n_points = int(parse_number('--points', args.points, strictly_positive=True))
    if n_points < 2:
        raise ValueError('--points must be >= 2')
    choices = args.racket or ['seed_graphite']
    maps, rackets = {}, {}
    for choice in choices:
        predictor = build_predictor(args, racket=choice)
        name = predictor.racket.name
        if name in maps:
            raise ValueError(f'racket {name!r} given twice')
        use_torque = predictor.arm.shoulder_torque_nm if torque is None else torque
        maps[name] = face_map(predictor, ball_speed, use_torque, n_points)
        rackets[name] = predictor.racket
    torque_used = torque if torque is not None else build_predictor(args, racket=choices[0]).arm.shoulder_torque_nm
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    written = _plot(maps, rackets, out, ball_speed, torque_used)
    data_path = out / 'face_maps.json'
    data_path.write_text(json.dumps({'ball_speed_in_mps': ball_speed, 'shoulder_torque_nm': torque_used,
                                     'support_for_e': 'free', 'rackets': maps}, indent=1))
    for path in written + [data_path]:
        print(path)
    return 0
