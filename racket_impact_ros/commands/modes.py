"""``racket-impact modes BAG``: the racket's frame modes from a tap-test recording.

Detects the impacts in the bag with the pipeline's detector (the layout's shock axes and
stamp delays applied), takes one sensor's shock axis (the grip by default) from
``--start`` after each onset for ``--length`` seconds (0.12 s held, 0.5 s freely suspended
by default), and identifies the frequencies and
damping ratios the records share (``racket_impact_ros.signal.modal_id``). Prints one line
per mode with its scatter over the impacts (``--json``: one object). ``--write-racket FILE``
writes a racket preset: the ``--racket`` preset with ``mode_frequency_hz`` and
``mode_damping_ratio`` replaced, ready for ``--racket FILE`` in every other command. The
presets hold modal-test (freely suspended) damping, which the predictor multiplies by the
layout's ``hand_held_damping_factor`` for a held racket; with ``--support hand`` (the racket
was held during the test) the damping written is the identified one divided by that factor,
and the frequencies are the held racket's, not the modal-test ones a preset stands for:
prefer a freely suspended test (``--support free``) for a preset.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import Dict, List

import numpy as np
import yaml

from racket_impact_ros.bag.reader import open_bag
from racket_impact_ros.commands.common import add_map_argument, add_preset_arguments, mapping_from, presets_from
from racket_impact_ros.errors import UserError
from racket_impact_ros.model.properties import Racket
from racket_impact_ros.pipeline import detector_config_for
from racket_impact_ros.signal.detect import detect_offline
from racket_impact_ros.signal.modal_id import IdentifiedMode, identify_modes, tap_records
from racket_impact_ros.signal.orientation import racket_from_sensor
from racket_impact_ros.signal.stamp_delay import in_ns
from racket_impact_ros.streams import SENSORS

#: record length (s) by support: a held racket's modes (2-5 % damping) have rung down in about
#: 0.1 s; a freely suspended one's (0.5 %) ring for a second, and a 0.12 s record leaves their
#: damping uncertain by about 20 %
DEFAULT_LENGTH_S = {'hand': 0.12, 'free': 0.5}


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``modes`` sub-command."""
    p = subparsers.add_parser('modes', help='identify the frame modes (frequency, damping) from a tap-test bag',
                              description=__doc__.splitlines()[0])
    p.add_argument('bag', help='rosbag2 bag directory (sqlite3 or mcap) of a tap test')
    p.add_argument('--sensor', default='grip', choices=SENSORS, help='sensor whose shock axis is analysed')
    p.add_argument('--modes', type=int, default=3, help='how many modes to identify (default 3)')
    p.add_argument('--band', type=float, nargs=2, default=(40.0, 1500.0), metavar=('LO', 'HI'),
                   help='frequency band (Hz) the modes are sought in (default 40 1500)')
    p.add_argument('--start', type=float, default=0.008,
                   help='record start after each onset (s; after the ball has left the strings, default 0.008)')
    p.add_argument('--length', type=float, default=None,
                   help='record length (s; default 0.12 held, 0.5 freely suspended, whose lighter damping '
                        'rings for longer)')
    p.add_argument('--support', choices=('free', 'hand'), default='free',
                   help="how the racket was supported during the test (default free: the paper's modal test, "
                        "whose values a racket preset holds)")
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--write-racket', metavar='FILE', default=None,
                   help='write the --racket preset with the identified modes to FILE (YAML)')
    add_preset_arguments(p)
    add_map_argument(p)
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    """UserError for out-of-range options, naming the option; fills the support's default length."""
    if args.length is None:
        args.length = DEFAULT_LENGTH_S[args.support]
    if not 1 <= args.modes <= 10:
        raise UserError(f'--modes = {args.modes}: must be in [1, 10]')
    lo, hi = args.band
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise UserError(f'--band = {lo:g} {hi:g}: must be 0 < LO < HI')
    for name in ('start', 'length'):
        value = getattr(args, name)
        if not (math.isfinite(value) and 0.0 <= value <= 5.0) or (name == 'length' and value < 0.02):
            raise UserError(f'--{name} = {value:g}: must be in [{0.02 if name == "length" else 0:g}, 5] s')


def _mode_dict(mode: IdentifiedMode) -> Dict[str, float]:
    """A mode as plain JSON numbers (None for a scatter that could not be computed)."""
    out = dataclasses.asdict(mode)
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in out.items()}


def racket_preset_yaml(racket: Racket, modes: List[IdentifiedMode], damping_factor: float) -> str:
    """The racket preset (a ``Racket``) with the modes' frequencies (Hz) and damping ratios
    divided by ``damping_factor``, as a ROS 2 parameter YAML file's text."""
    fields = {f.name: getattr(racket, f.name) for f in dataclasses.fields(racket) if f.name != 'name'}
    fields['mode_frequency_hz'] = [round(m.frequency_hz, 2) for m in modes]
    fields['mode_damping_ratio'] = [round(max(m.damping_ratio / damping_factor, 1e-4), 5) for m in modes]
    fields['description'] = f'{racket.description} (modes identified from a tap test)'
    fields = {k: (list(v) if isinstance(v, tuple) else v) for k, v in fields.items()}
    doc = {'/**': {'ros__parameters': {'rackets': {racket.name: fields}}}}
    return yaml.safe_dump(doc, sort_keys=False)


def _print_table(args: argparse.Namespace, n_impacts: int, n_records: int, skipped: List[str],
                 modes: List[IdentifiedMode]) -> None:
    """The readable output: what was analysed, the impacts skipped and why, a line per mode."""
    print(f'{args.bag}: {n_impacts} impacts, {n_records} records of {args.length:g} s from '
          f'{args.start:g} s after the onset ({args.sensor}; racket '
          f'{"held in the hand" if args.support == "hand" else "freely suspended"})')
    for line in skipped:
        print(f'  skipped {line}')
    for k, m in enumerate(modes, 1):
        sd_f = '  n/a' if not math.isfinite(m.frequency_sd_hz) else f'{m.frequency_sd_hz:5.1f}'
        sd_z = '   n/a' if not math.isfinite(m.damping_sd) else f'{m.damping_sd:.4f}'
        print(f'  mode {k}: {m.frequency_hz:7.1f} Hz (sd {sd_f})  damping ratio {m.damping_ratio:.4f} '
              f'(sd {sd_z})  seen alone in {m.records_seen}/{n_records}  amplitude {m.amplitude_mps2:.1f} m/s^2')


def run(args: argparse.Namespace) -> int:
    """Identify and print the modes; returns the exit code (1: no mode found)."""
    _check(args)
    objects = presets_from(args).resolve()
    detector = detector_config_for(objects)
    with open_bag(args.bag) as bag:
        streams = bag.read_sensor_streams(mapping_from(args) or None)
    if args.sensor not in streams:
        raise UserError(f'{args.bag}: no {args.sensor} stream (sensors: {", ".join(sorted(streams)) or "none"})')
    onsets = [w.onset_ns for w in detect_offline(streams, detector)]
    stream = streams[args.sensor]
    axis = detector.shock_axes.get(args.sensor, '+z')
    index, sign = racket_from_sensor(axis)
    delay_ns = in_ns(detector.stamp_delays_s).get(args.sensor, 0)
    shock = stream.accel[:, index[2]].astype(np.float64) * float(sign[2])
    records, rate, skipped = tap_records(stream.times_ns - delay_ns, shock, onsets, fs_hz=stream.sample_rate_hz,
                                         start_s=args.start, length_s=args.length, band_hz=tuple(args.band))
    if not records:
        raise UserError(f'{args.bag}: no usable impact record ({len(onsets)} impacts detected'
                        + (f'; {skipped[0]}' if skipped else '') + ')')
    modes = identify_modes(records, rate, args.modes, band_hz=tuple(args.band))
    factor = objects['layout'].hand_held_damping_factor if args.support == 'hand' else 1.0
    if args.json:
        print(json.dumps({'bag': str(args.bag), 'sensor': args.sensor, 'support': args.support,
                          'impacts_detected': len(onsets), 'records_used': len(records), 'skipped': skipped,
                          'analysis_rate_hz': rate, 'modes': [_mode_dict(m) for m in modes]}))
    else:
        _print_table(args, len(onsets), len(records), skipped, modes)
    if not modes:
        print(f'racket-impact modes: no mode found in {args.band[0]:g}-{args.band[1]:g} Hz', file=sys.stderr)
        return 1
    if args.write_racket:
        text = racket_preset_yaml(objects['racket'], modes, factor)
        Path(args.write_racket).write_text(text)
        if not args.json:
            print(f'wrote {args.write_racket} (racket {objects["racket"].name}, damping / {factor:g})')
    return 0
