"""``racket-impact info BAG``: what a bag holds, checked against its metadata.

Prints topics with type, encoding and message counts (read vs metadata),
per-sensor sample rates, the duration and, when the simulator's truth topic
is present, the strokes.  A bag that cannot be read, an empty bag and a bag
without accelerometer topics give one line on stderr and exit code 2 (``--any``
summarises the last two anyway); count mismatches and undecodable sensor messages are
reported, exit code 1.
"""
from __future__ import annotations

import argparse
import sys

from racket_impact_ros.bag.reader import BagError, open_bag
from racket_impact_ros.commands.common import add_map_argument, mapping_from


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``info`` sub-command."""
    p = subparsers.add_parser('info', help='summarise a rosbag2 bag (topics, counts, rates, strokes)',
                              description=__doc__.splitlines()[0])
    p.add_argument('bag', help='rosbag2 bag directory (sqlite3 or mcap), or a segmented recording directory')
    add_map_argument(p)
    p.add_argument('--strict', action='store_true', help='treat message count mismatches as errors')
    p.add_argument('--recover', action='store_true',
                   help='also read mcap files without a valid footer (writer killed before close)')
    p.add_argument('--any', action='store_true',
                   help='also summarise bags without sensor data (empty, or no accelerometer topics)')
    p.set_defaults(func=run)


def _fmt_ns(ns) -> str:
    return 'unknown' if ns is None else f'{ns * 1e-9:.3f} s'


def run(args: argparse.Namespace) -> int:
    """Print the summary; returns the exit code."""
    try:
        return _run(args)
    except BagError as exc:
        print(f'racket-impact info: error: {exc}', file=sys.stderr)
        return 2


def _run(args: argparse.Namespace) -> int:
    mapping = mapping_from(args)
    out = _Lines()
    with open_bag(args.bag, strict=args.strict, recover=args.recover, allow_empty=args.any) as bag:
        bag.count_messages()
        out.write(f'bag: {bag.path}\n')
        out.write(f'storage: {bag.storage_id}\n')
        total_meta = bag.message_count
        total_read = sum(t.read or 0 for t in bag.topics.values())
        out.write(f'messages: {total_read} read, '
                  f'{"unknown" if total_meta is None else total_meta} stated by metadata\n')
        out.write(f'start: {"unknown" if bag.start_ns is None else bag.start_ns} ns, '
                  f'duration: {_fmt_ns(bag.duration_ns)}\n')
        out.write('topics:\n')
        width = max([len(n) for n in bag.topics] + [5])
        for name, t in sorted(bag.topics.items()):
            meta = '?' if t.count is None else str(t.count)
            read = '-' if t.read is None else str(t.read)
            flag = '' if t.count is None or t.read is None or t.count == t.read else '  MISMATCH'
            fmt = '' if t.serialization_format == 'cdr' else f' [{t.serialization_format}: not readable]'
            out.write(f'  {name:<{width}}  {t.type}  encoding={t.encoding}  read={read} metadata={meta}'
                      f'{fmt}{flag}\n')
        try:
            streams = bag.read_sensor_streams(mapping or None)
        except BagError as exc:
            if mapping or not args.any:
                raise
            streams = {}
            out.write(f'sensors: none ({exc})\n'.replace(f'{bag.path}: ', ''))
        if streams:
            topics = bag.sensor_topics(mapping or None)
            out.write('sensors:\n')
            for sensor, s in streams.items():
                span = (s.times_ns[-1] - s.times_ns[0]) * 1e-9 if len(s.times_ns) > 1 else 0.0
                out.write(f'  {sensor:<6} {topics[sensor]}  frame={s.frame_id or "?"}  samples={len(s.times_ns)}'
                          f'  rate={s.sample_rate_hz:.1f} Hz  span={span:.3f} s\n')
        truth = bag.read_truth()
        if truth:
            out.write(f'strokes (truth): {len(truth)}\n')
            t0 = bag.start_ns or 0
            for rec in truth:
                t = rec.get('impact_time_ns')
                rel = f'{(t - t0) * 1e-9:9.4f} s' if isinstance(t, int) else '        ?'
                loc = rec.get('location_from_grip_end_m')
                vin = rec.get('ball_speed_in_mps')
                e = rec.get('rebound_power_coefficient_e')
                parts = [f'#{rec.get("stroke_index", "?")}', f'at {rel}']
                if isinstance(loc, (int, float)):
                    parts.append(f'impact {loc * 1000:.0f} mm from grip end')
                if isinstance(vin, (int, float)):
                    parts.append(f'ball in {vin:.1f} m/s')
                if isinstance(e, (int, float)):
                    parts.append(f'e={e:.3f}')
                out.write('  ' + '  '.join(parts) + '\n')
        if bag.warnings:
            out.write('warnings:\n')
            for w in bag.warnings:
                out.write(f'  {w}\n')
        mismatch = bag.incomplete
    sys.stdout.write(''.join(out.parts))    # nothing printed before every check passed
    return 1 if mismatch else 0


class _Lines:
    def __init__(self):
        self.parts = []

    def write(self, text: str) -> None:
        """Keep ``text`` for the output printed at the end."""
        self.parts.append(text)
