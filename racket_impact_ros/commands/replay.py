"""``racket-impact replay BAG``: a recorded bag through the three nodes."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from racket_impact_ros.bag.reader import BagError, open_bag
from racket_impact_ros.commands.common import add_map_argument, mapping_from
from racket_impact_ros.commands.live import add_session_arguments, common_spec
from racket_impact_ros.errors import UserError
from racket_impact_ros.session_runner import run_session


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``replay`` sub-command."""
    parser = subparsers.add_parser('replay', help='replay a bag through accel_stream, impact_predictor, shock_report')
    parser.add_argument('bag', help='rosbag2 directory')
    parser.add_argument('--rate', type=float, default=1.0, help='replay rate factor (0.1 to 100; 0 = fast)')
    parser.add_argument('--start', type=float, default=0.0, help='start offset into the bag (s)')
    parser.add_argument('--duration', type=float, default=0.0, help='replay at most this long (s)')
    add_map_argument(parser)
    add_session_arguments(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Check the bag, then run the session with the bag as source."""
    if not (args.rate == 0.0 or 0.1 <= args.rate <= 100.0):
        raise UserError(f'--rate must be 0 (as fast as possible) or in [0.1, 100], got {args.rate}')
    mapping = mapping_from(args)
    try:
        with open_bag(args.bag) as bag:
            topics = bag.sensor_topics(mapping)
            encodings = {sensor: bag.topics[topic].encoding for sensor, topic in topics.items()}
            incomplete = bag.incomplete
            for warning in bag.warnings:
                print(f'racket-impact replay: warning: {warning}', file=sys.stderr)
    except BagError as exc:
        raise UserError(str(exc)) from None
    spec = common_spec(args, 'bag')
    spec.stream_params = {'source': 'bag', 'bag_path': str(Path(args.bag).resolve()), 'rate_factor': args.rate,
                          'start_offset_s': args.start, 'duration_s': args.duration,
                          **{f'bag_{sensor}_topic': topic for sensor, topic in mapping.items()}}
    for sensor, encoding in encodings.items():
        spec.impact_params[f'{sensor}_encoding'] = encoding
        spec.report_params[f'{sensor}_encoding'] = encoding
    code = run_session(spec)
    if incomplete and code != 130:
        # said whatever else went wrong: the session's own problems do not hide the bag's
        print('racket-impact replay: the bag was replayed incompletely (message counts disagree with '
              'metadata.yaml): exit code 1', file=sys.stderr)
        return max(code, 1)
    return code
