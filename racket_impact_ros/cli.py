"""Command line entry point ``racket-impact``.

Each sub-command lives in ``racket_impact_ros.commands.<name>`` and exposes
``register(subparsers)`` which adds its parser and sets ``func``; ``func(args)``
returns the exit code. User errors are printed as one line, exit code 2.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from typing import List, Optional

from racket_impact_ros.blas_threads import default_single_thread

default_single_thread()    # before anything below loads numpy

from racket_impact_ros.bag.reader import BagError  # noqa: E402
from racket_impact_ros.config import ConfigError  # noqa: E402
from racket_impact_ros.errors import UserError  # noqa: E402

COMMANDS = ('predict', 'map', 'simulate', 'info', 'live', 'replay', 'analyze', 'modes')


def build_parser() -> argparse.ArgumentParser:
    """Parser with every available sub-command registered."""
    parser = argparse.ArgumentParser(prog='racket-impact', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f'racket_impact_ros.commands.{name}')
        except ModuleNotFoundError as exc:
            if exc.name != f'racket_impact_ros.commands.{name}':
                raise
            continue
        module.register(sub)
    return parser


def main(argv: Optional[List[str]] = None) -> int:
    """Run one sub-command; user errors print one line and return 2."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (UserError, ConfigError, BagError, ValueError, OSError) as exc:
        print(f'racket-impact {args.command}: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
