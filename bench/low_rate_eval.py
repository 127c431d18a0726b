"""Low-rate sensors through the pipeline: the velocity-step estimate against the simulator's truth.

    .venv/bin/python bench/low_rate_eval.py [--rate 500] [--preset default_lab] [--seeds 7 8 9]
                                            [--template-below HZ]

Simulates the preset's sessions with every sensor at ``--rate``, runs the
offline pipeline (``analyze_streams``, the live path) and pairs each event
with the nearest stroke (the truth index's 5 ms match misses strokes whose
detector onset is further off, as at 500 Hz). Prints, for string hits: how
many got a prediction and by which estimate method, the speed error (mean,
RMS, relative to the true relative speed), the median reported sigma and
the fraction within 1 sigma, the location error (mean, RMS; a velocity
step's is the face-centre prior's), how many fits ended with the onset shift
at its bound, and the contact-start error of the detector's
onset and of onset + ``onset_shift_s`` (ms). A report, nothing is fitted.
"""
from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from racket_impact_ros.pipeline import ImpactPipeline, analyze_streams
from racket_impact_ros.signal.detect import DetectorConfig
from racket_impact_ros.sim.session import SessionPlan, simulate_session


def session_rows(pipeline: ImpactPipeline, preset: str, seed: int, rate_hz: float) -> list:
    """One row per event of one simulated session: its nearest stroke's truth and the event."""
    session = simulate_session(SessionPlan.from_preset(preset, seed=seed, sample_rate_hz=rate_hz))
    impacts = np.array([t['impact_time_ns'] for t in session.truth])
    rows = []
    for result in analyze_streams(pipeline, session.streams, session.truth):
        event = result.event
        truth = session.truth[int(np.argmin(np.abs(impacts - event['onset_ns'])))]
        rows.append((event, dict(truth, seed=seed)))
    return rows


def report(rows: list) -> None:
    """The table of the module docstring, string hits only."""
    hits = [(e, t) for e, t in rows if not t['frame_hit']]
    predicted = [(e, t) for e, t in hits if e['prediction'] is not None]
    methods = Counter(e['estimate']['method'].split(';')[0] for e, _ in predicted)
    print(f'string hits {len(hits)}, predicted {len(predicted)} ({dict(methods)}), '
          f'strokes detected {len({(t["seed"], t["stroke_index"]) for _, t in rows})}')
    if not predicted:
        return
    v = np.array([t['relative_speed_mps'] for _, t in predicted])
    est = np.array([e['estimate']['relative_speed_mps'] for e, _ in predicted])
    sig = np.array([e['estimate']['relative_speed_sigma_mps'] for e, _ in predicted])
    err = est / v - 1.0
    print(f'speed error: mean {100 * err.mean():+.1f} %, RMS {100 * np.sqrt(np.mean(err ** 2)):.1f} %; '
          f'sigma median {100 * np.median(sig / v):.1f} %, within 1 sigma {np.mean(np.abs(est - v) < sig):.2f}')
    dl = 1e3 * np.array([e['estimate']['location_m'] - t['location_from_grip_end_m'] for e, t in predicted])
    at_bound = sum('shift_at_bound' in e['flags'] for e, _ in predicted)
    print(f'location error: mean {dl.mean():+.1f} mm, RMS {np.sqrt(np.mean(dl ** 2)):.1f} mm '
          f'(the prior\'s for velocity steps); onset shift at its bound on {at_bound}')
    onset = np.array([e['onset_ns'] - t['impact_time_ns'] for e, t in predicted]) * 1e-6
    start = onset + 1e3 * np.array([e['estimate']['onset_shift_s'] for e, _ in predicted])
    for name, d in (('detector onset', onset), ('onset + shift', start)):
        print(f'{name}: median {np.median(d):+.2f} ms, mean {d.mean():+.2f}, RMS {np.sqrt(np.mean(d ** 2)):.2f}, '
              f'max |.| {np.max(np.abs(d)):.2f}')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=500.0, help='every sensor\'s sample rate (Hz)')
    parser.add_argument('--preset', default='default_lab')
    parser.add_argument('--seeds', type=int, nargs='+', default=[7, 8, 9])
    parser.add_argument('--template-below', type=float, default=None, metavar='HZ',
                        help="the detector's onset_template_rate_hz (default: the pipeline's)")
    args = parser.parse_args()
    detector = None if args.template_below is None else DetectorConfig(onset_template_rate_hz=args.template_below)
    pipeline = ImpactPipeline(detector_config=detector)
    rows = [row for seed in args.seeds for row in session_rows(pipeline, args.preset, seed, args.rate)]
    print(f'{args.preset} at {args.rate:g} Hz, seeds {args.seeds}')
    report(rows)


if __name__ == '__main__':
    main()
