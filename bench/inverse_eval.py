"""Inverse-estimate evaluation on the independent simulator's sessions.

    .venv/bin/python bench/inverse_eval.py [--seeds 7 8 9] [--strokes 24] [--jobs 5] [--legacy]
                                           [--racket NAME] [--model-racket NAME|FILE]

Simulates default_lab sessions (one per seed) plus one 'noisy' and one
'consumer_imu' session (first seed, each at its sensor set's own rate), runs
the live path over them (``analyze_streams``: detector + ImpactPipeline, whose
estimator is built with the pipeline's own arguments) and compares each
event's estimate with the stroke's truth, separately for string hits and
frame hits (truth ``frame_hit``):

* location error RMS and bias (mm), speed error RMS and bias (%, relative to
  the true relative speed);
* coverage: fraction of impacts with |error| < 1/2/3 sigma (Gaussian: 0.68,
  0.95, 0.997), per parameter;
* 'ok' fraction (estimate usable by the pipeline), flag frequencies;
* cost per estimate (median, p90, ms) -- the estimator's own elapsed time,
  and as a ratio to the fit window's real time;
* the roll correction of off-axis hits (``signal/roll.py``): the lateral offset read
  against the true one, and the speed error's slope against the squared offset with
  and without the correction;
* location error against the true location (string hits, 10 mm bins of the
  true location: n, mean and range of the error), and the widest interval of
  the face inside which no estimate fell: where the error jumps.

--racket simulates another racket preset (the simulator's frame table of that name) and
configures the pipeline with it; --model-racket configures the pipeline with another
preset or YAML file instead (e.g. one written by ``racket-impact modes``), the simulated
racket staying --racket's.

Targets (string hits on the face): location <= 15 mm RMS, speed <= 5 % RMS.
Nothing here is fed back into the estimator: this is a report, not a fit.

--legacy rebuilds the estimator the way it was before the velocity-domain /
nuisance-parameter change (acceleration domain, 3 ms pre-window, no
nuisances): a before/after comparison in the same run.
"""
from __future__ import annotations

import os

os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')
os.environ.setdefault('OMP_NUM_THREADS', '1')

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402
from concurrent.futures import ProcessPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402

LEGACY = dict(domain='acceleration', window_pre_s=0.003, max_time_scale_deviation=0.0,
              gain_prior_sigma={'grip': 0.0, 'wrist': 0.0, '*': 0.0}, modal_scale_prior_sigma={'*': 0.0})


def run_session(job):
    """Simulate one session and analyse it; returns per-event rows and timings."""
    preset, seed, strokes, legacy, overrides, racket, model_racket = job
    from racket_impact_ros.config import resolve
    from racket_impact_ros.pipeline import ImpactPipeline, PresetNames, analyze_streams
    from racket_impact_ros.signal.inverse import ImpactEstimator, make_estimator
    from racket_impact_ros.sim.session import SessionPlan, simulate_session

    t0 = time.perf_counter()
    session = simulate_session(SessionPlan.from_preset(preset, n_strokes=strokes, seed=seed),
                               racket=resolve('racket', racket))
    t_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    pipeline = ImpactPipeline(presets=PresetNames(racket=model_racket or racket))
    if legacy:
        old = pipeline.estimator
        pipeline.estimator = ImpactEstimator(pipeline.predictor.waveforms, bounds_location_m=old.bounds_location_m,
                                             **LEGACY)
    elif overrides:
        pipeline.estimator = make_estimator(pipeline.predictor, bounds_location_m=pipeline.estimator.bounds_location_m,
                                            **overrides)
    t_build = time.perf_counter() - t0
    est = pipeline.estimator
    t0 = time.perf_counter()
    results = analyze_streams(pipeline, session.streams, session.truth)
    t_analyze = time.perf_counter() - t0
    rows = []
    matched = set()
    for r in results:
        ev = r.event
        tr = ev.get('truth')
        e = ev['estimate']
        if tr is None:
            rows.append(dict(preset=preset, seed=seed, truth=False, flags=list(ev['flags'])))
            continue
        matched.add(tr['stroke_index'])
        x, v = float(tr['location_from_grip_end_m']), float(tr['relative_speed_mps'])

        def val(k):
            return math.nan if e.get(k) is None else float(e[k])
        ex, sx, ev_, sv = val('location_m'), val('location_sigma_m'), val('relative_speed_mps'), \
            val('relative_speed_sigma_mps')
        ok = ev['prediction'] is not None and math.isfinite(ex) and math.isfinite(ev_)   # the pipeline's Estimate.ok
        roll = e.get('roll') or {}
        rows.append(dict(preset=preset, seed=seed, truth=True, frame=bool(tr['frame_hit']), x=x, v=v,
                         y=float(tr.get('lateral_offset_m') or 0.0),
                         y_read=float(roll['lateral_offset_m']) if roll else math.nan,
                         speed_factor=float(roll['speed_factor']) if roll else math.nan,
                         dx=ex - x, dv=(ev_ - v) / v, zx=(ex - x) / sx if sx and sx > 0 else math.nan,
                         zv=(ev_ - v) / sv if sv and sv > 0 else math.nan, sx=sx, sv=sv / v if v else math.nan,
                         ok=ok, flags=list(e['flags']), cost=val('elapsed_s'),
                         saturated=any(tr.get('saturated', {}).values())))
    missed = len(session.truth) - len(matched)
    return dict(preset=preset, seed=seed, rows=rows, missed=missed, t_sim=t_sim, t_build=t_build,
                t_analyze=t_analyze, window_s=est.window_pre_s + est.window_post_s)


def _rms(a):
    a = np.asarray([q for q in a if math.isfinite(q)])
    return float(np.sqrt(np.mean(a ** 2))) if a.size else math.nan


def _mean(a):
    a = np.asarray([q for q in a if math.isfinite(q)])
    return float(np.mean(a)) if a.size else math.nan


def _cover(z, k):
    z = np.asarray([q for q in z if math.isfinite(q)])
    return float(np.mean(np.abs(z) < k)) if z.size else math.nan


def table(title, rows, window_s):
    print(f'\n== {title}')
    head = (f'{"subset":<22}{"n":>4}{"ok":>6}{"loc RMS":>9}{"bias":>7}{"spd RMS":>9}{"bias":>7}'
            f'{"loc cov 1/2/3 sig":>19}{"spd cov 1/2/3 sig":>19}{"med sig":>13}{"ms med/p90":>12}')
    print(head)
    for label, sub in (('string hits', [r for r in rows if not r['frame']]),
                       ('string hits, ok only', [r for r in rows if not r['frame'] and r['ok']]),
                       ('frame hits', [r for r in rows if r['frame']])):
        if not sub:
            print(f'{label:<22}{0:>4}')
            continue
        cost = np.array([r['cost'] for r in sub if math.isfinite(r['cost'])]) * 1e3
        cov_x = '/'.join(f'{_cover([r["zx"] for r in sub], k):.2f}' for k in (1, 2, 3))
        cov_v = '/'.join(f'{_cover([r["zv"] for r in sub], k):.2f}' for k in (1, 2, 3))
        sig = f'{1e3 * np.nanmedian([r["sx"] for r in sub]):.0f}mm/{100 * np.nanmedian([r["sv"] for r in sub]):.0f}%'
        print(f'{label:<22}{len(sub):>4}{np.mean([r["ok"] for r in sub]):>6.2f}'
              f'{1e3 * _rms([r["dx"] for r in sub]):>7.1f}mm{1e3 * _mean([r["dx"] for r in sub]):>7.1f}'
              f'{100 * _rms([r["dv"] for r in sub]):>8.2f}%{100 * _mean([r["dv"] for r in sub]):>7.1f}'
              f'{cov_x:>19}{cov_v:>19}{sig:>13}'
              f'{np.median(cost) if cost.size else math.nan:>6.1f}/{np.percentile(cost, 90) if cost.size else math.nan:<5.1f}')
    for label, sub in (('string', [r for r in rows if not r['frame']]), ('frame', [r for r in rows if r['frame']])):
        if sub:
            flags = Counter(f.split(':')[0] if f.startswith(('error', 'missing_sensor', 'unusable')) else f
                            for r in sub for f in r['flags'])
            print(f'  flags ({label}, n={len(sub)}): ' + ', '.join(f'{k} {v / len(sub):.2f}' for k, v in flags.most_common()))
    cost = np.array([r['cost'] for r in rows if math.isfinite(r['cost'])])
    if cost.size:
        print(f'  cost: median {1e3 * np.median(cost):.1f} ms = {np.median(cost) / window_s:.2f} x real time of '
              f'the {1e3 * window_s:.0f} ms fit window')


def roll_summary(rows):
    """String hits with a roll correction: the lateral offset read against the truth (slope,
    correlation) and the relative speed error per squared true offset (1/m^2) of the fit
    alone (speed / factor) and corrected."""
    sub = [r for r in rows if not r['frame'] and math.isfinite(r['dv']) and math.isfinite(r['speed_factor'])]
    if len(sub) < 3:
        return
    y = np.array([r['y'] for r in sub])
    y_read = np.array([r['y_read'] for r in sub])
    corrected = np.array([r['dv'] for r in sub])
    fitted = (1.0 + corrected) / np.array([r['speed_factor'] for r in sub]) - 1.0
    print(f'  roll ({len(sub)} string hits): lateral offset read / true slope {np.polyfit(y, y_read, 1)[0]:.2f}, '
          f'correlation {np.corrcoef(y, y_read)[0, 1]:.3f}; speed error per y^2 (1/m^2) fit alone '
          f'{np.polyfit(y ** 2, fitted, 1)[0]:+.1f}, corrected {np.polyfit(y ** 2, corrected, 1)[0]:+.1f}; '
          f'speed RMS fit alone {100 * _rms(fitted):.1f} %, corrected {100 * _rms(corrected):.1f} %')


def location_profile(rows, bin_m=0.01):
    """Location error by true location (string hits) and the widest empty interval of the estimates."""
    sub = sorted((r for r in rows if not r['frame'] and math.isfinite(r['dx'])), key=lambda r: r['x'])
    if len(sub) < 2:
        return
    print(f'  location error by true location ({1e3 * bin_m:.0f} mm bins): true x (m), n, mean / min / max error (mm)')
    x = np.array([r['x'] for r in sub])
    dx = 1e3 * np.array([r['dx'] for r in sub])
    for lo in np.arange(math.floor(x[0] / bin_m) * bin_m, x[-1] + 1e-12, bin_m):
        inside = (x >= lo) & (x < lo + bin_m)
        if inside.any():
            d = dx[inside]
            print(f'    {lo:.3f}-{lo + bin_m:.3f}  {int(inside.sum()):>3}  {d.mean():+6.1f} / {d.min():+6.1f} / {d.max():+6.1f}')
    est = np.sort(x + dx * 1e-3)
    gaps = np.diff(est)
    k = int(np.argmax(gaps))
    print(f'  widest interval without an estimate: {est[k]:.3f}-{est[k + 1]:.3f} m ({1e3 * gaps[k]:.0f} mm; '
          f'median spacing of the estimates {1e3 * float(np.median(gaps)):.1f} mm)')


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, nargs='+', default=[7, 8, 9])
    ap.add_argument('--strokes', type=int, default=24)
    ap.add_argument('--jobs', type=int, default=5)
    ap.add_argument('--legacy', action='store_true', help='the estimator as it was before the robust version')
    ap.add_argument('--presets', nargs='+', default=['default_lab', 'noisy', 'consumer_imu'])
    ap.add_argument('--racket', default='seed_graphite', help='racket preset simulated (and configured)')
    ap.add_argument('--model-racket', default=None, help='racket preset or YAML file the pipeline is configured with '
                                                         '(default: --racket)')
    ap.add_argument('--set', nargs='+', default=[], metavar='NAME=VALUE',
                    help='ImpactEstimator keyword arguments (numbers) over the pipeline\'s defaults')
    ap.add_argument('--sensors', nargs='+', default=None, choices=('grip', 'wrist'),
                    help="the forward model's outputs the estimator fits (default: the pipeline's, grip and wrist)")
    args = ap.parse_args()
    overrides = {k: float(v) for k, v in (item.split('=', 1) for item in args.set)}
    if args.sensors:
        overrides['sensors'] = tuple(args.sensors)
    jobs = []
    for preset in args.presets:
        seeds = args.seeds if preset == 'default_lab' else args.seeds[:1]
        jobs += [(preset, s, args.strokes, args.legacy, overrides, args.racket, args.model_racket) for s in seeds]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=max(1, min(args.jobs, len(jobs)))) as pool:
        out = list(pool.map(run_session, jobs))
    print(f'racket {args.racket} simulated, {args.model_racket or args.racket} configured; '
          f'estimator: {"legacy" if args.legacy else "default"}{" with " + str(overrides) if overrides else ""}; {len(jobs)} sessions in {time.perf_counter() - t0:.0f} s; '
          f'estimator build {np.median([o["t_build"] for o in out]):.1f} s (median, pipeline constructor); '
          f'simulate {np.median([o["t_sim"] for o in out]):.1f} s, analyze {np.median([o["t_analyze"] for o in out]):.1f} s '
          f'per session')
    for preset in args.presets:
        sess = [o for o in out if o['preset'] == preset]
        rows = [r for o in sess for r in o['rows'] if r['truth']]
        extra = sum(1 for o in sess for r in o['rows'] if not r['truth'])
        missed = sum(o['missed'] for o in sess)
        table(f'{preset} (seeds {[o["seed"] for o in sess]}; {len(rows)} matched impacts, {missed} strokes '
              f'not detected, {extra} detections without truth)', rows, sess[0]['window_s'])
        roll_summary(rows)
        location_profile(rows)


if __name__ == '__main__':
    main()
