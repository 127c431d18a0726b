"""``racket-impact simulate``: a simulated session straight into a bag (no DDS)."""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from racket_impact_ros.errors import UserError
from racket_impact_ros.commands.common import add_preset_arguments
from racket_impact_ros.streams import SENSORS


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``simulate`` sub-command."""
    parser = subparsers.add_parser('simulate', help='write a simulated session (streams + truth) to a bag')
    parser.add_argument('--strokes', type=int, default=None, help='number of strokes (default: the preset\'s)')
    parser.add_argument('--duration', type=float, default=None, help='fill this many seconds instead')
    parser.add_argument('--out', required=True, help='bag directory to create (must not exist)')
    parser.add_argument('--seed', type=int, default=0, help='random seed of the session plan')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap')
    parser.add_argument('--encoding', choices=('block', 'imu'), default='block')
    parser.add_argument('--rate', type=float, default=None, help='sensor sample rate (Hz), 500 to 50000')
    parser.add_argument('--block-duration', type=float, default=0.01, help='seconds per block message')
    parser.add_argument('--session-preset', default='default_lab', help='session plan preset (config/sim.yaml)')
    parser.add_argument('--sensor-set', default=None, help='sensor model preset (config/sim.yaml)')
    parser.add_argument('--frame-hit-fraction', type=float, default=None, help='share of strokes hitting the rim')
    parser.add_argument('--spacing', type=float, nargs=2, metavar=('MIN', 'MAX'), default=None,
                        help='time between strokes, uniform in [MIN, MAX] s')
    parser.add_argument('--lead-in', type=float, default=None, help='swing-only time before the first stroke (s)')
    parser.add_argument('--tail', type=float, default=None, help='time after the last stroke (s)')
    parser.add_argument('--location-sd', type=float, default=None, help='spread of impact points over the face (m)')
    add_preset_arguments(parser)
    parser.set_defaults(func=run)


def reproducible_metadata(metadata: dict) -> dict:
    """The session metadata without wall-clock timings or machine paths (bags regenerate bit for bit)."""
    clean = {k: v for k, v in metadata.items() if k not in ('timings', 'wall_time_s')}
    if 'params_source' in clean:
        clean['params_source'] = Path(str(clean['params_source'])).name
    return clean


def run(args: argparse.Namespace) -> int:
    """Simulate and write; prints what was written."""
    from racket_impact_ros.bag.writer import write_session_bag
    from racket_impact_ros.sim.session import SessionPlan, simulate_session

    out = Path(args.out)
    if out.exists():
        raise UserError(f'{out} exists; choose a new bag directory')
    if args.rate is not None and not 500.0 <= args.rate <= 50000.0:
        raise UserError(f'--rate must be in [500, 50000] Hz, got {args.rate}')
    if args.strokes is not None and args.strokes < 0:
        raise UserError(f'--strokes must be >= 0, got {args.strokes}')
    overrides = {'seed': args.seed}
    if args.strokes is not None:
        overrides.update(n_strokes=args.strokes, duration_s=0.0)
    if args.duration is not None:
        overrides.update(duration_s=args.duration)
    if args.rate is not None:
        overrides['sample_rate_hz'] = args.rate
    if args.sensor_set:
        overrides['sensor_set'] = args.sensor_set
    if args.frame_hit_fraction is not None:
        overrides['frame_hit_fraction'] = args.frame_hit_fraction
    if args.spacing is not None:
        if not 0.3 <= args.spacing[0] <= args.spacing[1]:
            raise UserError(f'--spacing needs 0.3 <= MIN <= MAX, got {args.spacing}')
        overrides.update(spacing_min_s=args.spacing[0], spacing_max_s=args.spacing[1])
    for name, key in (('lead_in', 'lead_in_s'), ('tail', 'tail_s'), ('location_sd', 'location_sd_m')):
        value = getattr(args, name)
        if value is not None:
            if value < 0:
                raise UserError(f'--{name.replace("_", "-")} must be >= 0, got {value}')
            overrides[key] = value
    plan = SessionPlan.from_preset(args.session_preset, **overrides)
    started = time.perf_counter()
    session = simulate_session(plan, racket=args.racket, ball=args.ball, strings=args.strings, arm=args.arm,
                               layout=args.layout)
    session.metadata = reproducible_metadata(session.metadata)
    rate = session.streams['grip'].sample_rate_hz
    samples_per_block = max(1, int(round(args.block_duration * rate)))
    write_session_bag(session, out, storage=args.storage, encoding=args.encoding, samples_per_block=samples_per_block)
    duration = session.metadata.get('duration_s', 0.0)
    print(f'wrote {out} ({args.storage}, {args.encoding}): {len(session.truth)} strokes, {duration:.1f} s at '
          f'{rate:g} Hz, sensors {", ".join(SENSORS)}; simulated in {time.perf_counter() - started:.1f} s')
    return 0
