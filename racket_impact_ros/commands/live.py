"""``racket-impact live``: a lab session through the three nodes.

Simulated sensors by default; ``--source topics`` runs only the impact and
report nodes against a lab's real sensor topics.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from racket_impact_ros.errors import UserError
from racket_impact_ros.commands.common import add_preset_arguments, presets_from
from racket_impact_ros.config import read_parameter_yaml
from racket_impact_ros.session_runner import SessionSpec, run_session
from racket_impact_ros.streams import SENSORS


def add_session_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by live and replay."""
    parser.add_argument('--out', default=None, help='session folder (default sessions/<date-time>)')
    parser.add_argument('--record', default=None, metavar='DIR', help='record inputs and derived topics here')
    parser.add_argument('--config', default=None, metavar='FILE',
                        help='ROS 2 parameter YAML applied to every node (e.g. config/nodes.yaml)')
    parser.add_argument('--no-plots', action='store_true', help='skip PNG plots in the session folder')
    parser.add_argument('--quiet', action='store_true', help='no per-impact and progress lines')
    add_preset_arguments(parser)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``live`` sub-command."""
    parser = subparsers.add_parser('live', help='run a live session (simulated sensors unless --source topics)')
    group = parser.add_mutually_exclusive_group()
    group.add_argument('--strokes', type=int, default=None, help='simulated strokes (default 20)')
    group.add_argument('--duration', type=float, default=None, help='session length (s)')
    parser.add_argument('--source', choices=('sim', 'topics'), default='sim',
                        help='sim: simulated sensors; topics: real sensor topics from the config')
    parser.add_argument('--seed', type=int, default=1, help='simulated session seed')
    parser.add_argument('--rate-factor', type=float, default=1.0, help='simulated time per wall time')
    parser.add_argument('--sample-rate', type=float, default=20000.0, help='simulated sensor rate (Hz)')
    parser.add_argument('--session-preset', default='default_lab', help='session plan preset (config/sim.yaml)')
    parser.add_argument('--sensor-set', default='lab', help='simulated sensor models (config/sim.yaml)')
    add_session_arguments(parser)
    parser.set_defaults(func=run)


def common_spec(args: argparse.Namespace, source: str) -> SessionSpec:
    """Session folder, recording and preset parameters shared by live and replay."""
    if args.config:
        read_parameter_yaml(args.config)  # validated here: one clear line on a bad file
    out = Path(args.out) if args.out else Path('sessions') / time.strftime('%Y%m%d-%H%M%S')
    presets = presets_from(args)
    shared = {kind: getattr(presets, kind) for kind in ('racket', 'ball', 'strings', 'arm', 'layout')}
    report = {'racket': presets.racket, 'output_dir': str(out.resolve()), 'plots': not args.no_plots}
    if args.record:
        report['record_dir'] = str(Path(args.record).resolve())
    return SessionSpec(source=source, out_dir=out, impact_params=dict(shared), report_params=report,
                       stream_params=dict(shared), params_file=args.config, quiet=args.quiet)


def run(args: argparse.Namespace) -> int:
    """Start the session and wait for it to finish."""
    spec = common_spec(args, args.source)
    if args.source == 'topics':
        if args.strokes is not None:
            raise UserError('--strokes needs simulated sensors; use --duration with --source topics')
        spec.duration_s = args.duration or 0.0
        spec.stream_params = {}
        return run_session(spec)
    if args.strokes is not None and args.strokes < 1:
        raise UserError(f'--strokes must be at least 1, got {args.strokes}')
    if args.duration is not None and args.duration <= 0:
        raise UserError(f'--duration must be > 0 s, got {args.duration}')
    if not 0.0 <= args.rate_factor <= 100.0:
        raise UserError(f'--rate-factor must be in [0, 100], got {args.rate_factor}')
    spec.stream_params.update(
        source='sim', seed=args.seed, rate_factor=args.rate_factor, sample_rate_hz=args.sample_rate,
        session_preset=args.session_preset, sensor_set=args.sensor_set,
        strokes=args.strokes if args.strokes is not None else (0 if args.duration else 20),
        duration_s=float(args.duration or 0.0))
    for sensor in SENSORS:
        spec.stream_params.pop(f'{sensor}_encoding', None)
    return run_session(spec)
