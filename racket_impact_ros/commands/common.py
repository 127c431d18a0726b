"""Arguments shared by several sub-commands."""
from __future__ import annotations

import argparse
from typing import Dict

from racket_impact_ros.config import DEFAULTS
from racket_impact_ros.errors import UserError
from racket_impact_ros.pipeline import PresetNames
from racket_impact_ros.streams import SENSORS

PRESET_KINDS = ('racket', 'ball', 'strings', 'arm', 'layout')


def add_preset_arguments(parser: argparse.ArgumentParser) -> None:
    """--racket, --ball, --strings, --arm, --layout (preset name or YAML file)."""
    for kind in PRESET_KINDS:
        parser.add_argument(f'--{kind}', default=DEFAULTS[kind], help=f'{kind} preset name or YAML file '
                                                                       f'(default {DEFAULTS[kind]})')


def presets_from(args: argparse.Namespace) -> PresetNames:
    """The PresetNames chosen on the command line."""
    return PresetNames(**{kind: getattr(args, kind) for kind in PRESET_KINDS})


def add_map_argument(parser: argparse.ArgumentParser) -> None:
    """--map SENSOR=TOPIC (repeatable): where a bag keeps a sensor whose topic is not named after it."""
    parser.add_argument('--map', action='append', default=[], metavar='SENSOR=TOPIC',
                        help='sensor topic for bags named differently (repeatable), e.g. grip=/imu/handle')


def mapping_from(args: argparse.Namespace) -> Dict[str, str]:
    """{sensor: topic} of the --map arguments (UserError for a malformed one or an unknown sensor)."""
    mapping: Dict[str, str] = {}
    for item in args.map:
        sensor, sep, topic = item.partition('=')
        sensor, topic = sensor.strip(), topic.strip()
        if not sep or not sensor or not topic:
            raise UserError(f'--map expects SENSOR=TOPIC, got {item!r}')
        if sensor not in SENSORS:
            raise UserError(f'--map: unknown sensor {sensor!r} (one of {", ".join(SENSORS)})')
        mapping[sensor] = topic
    return mapping
