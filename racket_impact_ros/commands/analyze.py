"""``racket-impact analyze BAG... --out DIR``: offline analysis, no DDS."""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Dict

from racket_impact_ros.bag.reader import BagError
from racket_impact_ros.commands.common import add_map_argument, add_preset_arguments, mapping_from, presets_from
from racket_impact_ros.report import impact_line


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` sub-command."""
    parser = subparsers.add_parser('analyze', help='analyse recorded bags offline with the live pipeline')
    parser.add_argument('bags', nargs='+', help='rosbag2 directories (sqlite3 or mcap)')
    parser.add_argument('--out', required=True, help='output folder (one sub-folder per bag when several)')
    parser.add_argument('--jobs', type=int, default=0, help='parallel processes (default: number of cores)')
    parser.add_argument('--no-plots', action='store_true', help='skip PNG plots')
    parser.add_argument('--storage', choices=('mcap', 'sqlite3'), default='mcap', help='derived bag storage')
    parser.add_argument('--quiet', action='store_true', help='no per-impact lines')
    add_map_argument(parser)
    add_preset_arguments(parser)
    parser.set_defaults(func=run)


def _one(bag: str, out: str, presets, plots: bool, storage: str, mapping: Dict[str, str]):
    from racket_impact_ros.offline import analyze_bag

    return analyze_bag(bag, out, presets, plots=plots, mapping=mapping, storage=storage)


def _progress(done: int, total: int) -> None:
    width = 30
    filled = int(width * done / total)
    print(f'\r[{"#" * filled}{"." * (width - filled)}] {done}/{total} bags', end='', file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Analyse every bag; print per-impact lines and a summary per bag."""
    presets = presets_from(args)
    mapping = mapping_from(args)
    out = Path(args.out)
    bags = [str(b) for b in args.bags]
    targets = [str(out)] if len(bags) == 1 else [str(out / Path(b).name) for b in bags]
    failures = 0
    results = []
    if len(bags) == 1:
        try:
            results.append(_one(bags[0], targets[0], presets, not args.no_plots, args.storage, mapping))
        except BagError as exc:
            print(f'racket-impact analyze: error: {exc}', file=sys.stderr)
            return 2
    else:
        jobs = args.jobs or None
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futures = {pool.submit(_one, b, t, presets, not args.no_plots, args.storage, mapping): b
                       for b, t in zip(bags, targets)}
            _progress(0, len(bags))
            for count, future in enumerate(as_completed(futures), start=1):
                try:
                    results.append(future.result())
                except BagError as exc:
                    failures += 1
                    print(f'\nracket-impact analyze: error: {exc}', file=sys.stderr)
                _progress(count, len(bags))
            print(file=sys.stderr)
    incomplete = 0
    for result in sorted(results, key=lambda r: r.bag):
        print(f'== {result.bag} -> {result.out_dir}')
        for warning in result.warnings:
            print(f'   warning: {warning}')
        incomplete += result.incomplete
        if not args.quiet:
            for report in result.reports:
                print('  ' + impact_line(report))
        summary = result.summary
        print(f"   impacts: {summary['impacts']}, with prediction: {summary['with_prediction']}, "
              f"mean e {_num(summary['e']['mean'])}, mean wrist peak measured "
              f"{_num(summary['wrist_peak_measured_mps2']['mean'], '.0f')} m/s^2")
    if incomplete and not failures:
        print(f'racket-impact analyze: {incomplete} bag(s) read incompletely (message counts disagree with '
              'metadata.yaml, or undecodable messages): see the warnings; exit code 1', file=sys.stderr)
    return 2 if failures else (1 if incomplete else 0)


def _num(value, spec: str = '.3f') -> str:
    return format(value, spec) if value is not None else '--'
