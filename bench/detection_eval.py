#!/usr/bin/env python3
"""Impact-detection quality: recall, false impacts per 1000 s, onset error.

Sources (each reported separately):
- lab simulator sessions (``racket_impact_ros.sim.simulate_session``) for the
  presets ``default_lab``, ``noisy`` and ``consumer_imu`` over several seeds;
- the recorded corpus in ``bags/`` (truth from ``/racket_impact/truth``);
- synthetic sessions (``racket_impact_ros.signal.synthetic``) at 500 Hz - 50 kHz,
  half-sine and Hertz-like contact forces;
- a synthetic swing-only session (the simulator has no zero-contact strokes):
  swings every 1.3 s without contact, for the false-impact rate.
- with ``--noise-budget``: the ``noisy`` preset's strokes recorded with its grip
  noise density scaled by 1, 1/2, 1/4 and 1/25 (the lab sensor's), the rest of
  that sensor set kept (12 bit, 50 g, 8 kHz, jitter, dropouts).

A detection matches a stroke when its onset is within 5 ms of the truth
``impact_time_ns`` (contact start); each stroke and each detection is used once.
False impacts are unmatched detections, per 1000 s of recording.  Onset error =
detected onset - true contact start (ms, positive = late); "in 1/2/3 sd" = the share (%)
of matched strokes whose |onset error| is within 1, 2 and 3 x the detection's reported
``onset_uncertainty_s``.

Simulator sessions and the corpus (a racket: the default presets) are run
with the pipeline's detector settings, which move the grip's kink-fit onset
back by the bending-wave front's travel from the face centre
(``racket_impact_ros.model.bending_wave``); the synthetic sessions are modal
responses that start everywhere at contact, so they are run without it.

Usage: python bench/detection_eval.py [--seeds 3] [--first-seed 1] [--swing-seconds 1000] [--quick]
                                      [--noise-budget]
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np

from racket_impact_ros.pipeline import PresetNames, grip_wave_travel
from racket_impact_ros.signal.detect import DetectorConfig, ImpactWindow, detect_offline
from racket_impact_ros.signal.synthetic import SensorSpec, default_sensors, make_session, random_impacts

ROOT = Path(__file__).resolve().parent.parent
MATCH_S = 0.005


def match(dets: List[ImpactWindow], truth_ns: np.ndarray) -> Tuple[np.ndarray, int, np.ndarray, np.ndarray]:
    """Greedy nearest matching: (onset errors ms for matched strokes, n false, matched mask,
    the matched detections' reported onset uncertainty ms, in the errors' order)."""
    on = np.array([d.onset_ns for d in dets], np.int64)
    used = np.zeros(on.shape[0], bool)
    errs, ok = [], np.zeros(truth_ns.shape[0], bool)
    pairs = sorted(((abs(int(o) - int(t)), i, j) for j, t in enumerate(truth_ns) for i, o in enumerate(on)
                    if abs(int(o) - int(t)) <= MATCH_S * 1e9))
    by_stroke = {}
    for _, i, j in pairs:
        if used[i] or ok[j]:
            continue
        used[i] = ok[j] = True
        by_stroke[j] = ((on[i] - truth_ns[j]) * 1e-6, dets[i].onset_uncertainty_s * 1e3)
    rows = np.array([by_stroke[j] for j in sorted(by_stroke)]).reshape(-1, 2)
    return rows[:, 0], int((~used).sum()), ok, rows[:, 1]


class Tally:
    def __init__(self, name: str):
        self.name = name
        self.n = 0
        self.hit = 0
        self.false = 0
        self.seconds = 0.0
        self.errs: List[float] = []
        self.sigmas: List[float] = []
        self.misses: List[str] = []
        self.cpu = 0.0

    def add(self, dets, truth_ns, seconds, cpu, labels=None):
        errs, false, ok, sigmas = match(dets, truth_ns)
        self.n += truth_ns.shape[0]
        self.hit += int(ok.sum())
        self.false += false
        self.seconds += seconds
        self.errs.extend(errs.tolist())
        self.sigmas.extend(sigmas.tolist())
        self.cpu += cpu
        if labels is not None:
            self.misses.extend(labels[j] for j in np.flatnonzero(~ok))

    def row(self) -> str:
        e = np.array(self.errs)
        rec = 100.0 * self.hit / self.n if self.n else float('nan')
        fr = 1000.0 * self.false / self.seconds if self.seconds else float('nan')
        if e.size:
            z = np.abs(e) / np.array(self.sigmas)
            cover = '/'.join(f'{100.0 * np.mean(z < k):.0f}' for k in (1, 2, 3))
            st = (f'{e.mean():+8.3f} {np.sqrt(np.mean(e ** 2)):7.3f} {np.percentile(np.abs(e), 95):7.3f} '
                  f'{np.abs(e).max():7.3f} {cover:>11s}')
        else:
            st = f'{"-":>8s} {"-":>7s} {"-":>7s} {"-":>7s} {"-":>11s}'
        rtf = self.seconds / self.cpu if self.cpu else float('nan')
        return (f'{self.name:34s} {self.n:5d} {rec:7.2f} {self.false:4d} {self.seconds:7.0f} {fr:7.2f} {st} '
                f'{rtf:6.0f}')


HEADER = (f'{"source":34s} {"truth":>5s} {"recall%":>7s} {"FP":>4s} {"seconds":>7s} {"FP/ks":>7s} '
          f'{"mean ms":>8s} {"rms ms":>7s} {"p95 ms":>7s} {"max ms":>7s} {"in 1/2/3 sd":>11s} {"RTF":>6s}')


def tally_session(tal: Tally, sess, cfg, labels=None) -> Tuple[List[ImpactWindow], np.ndarray]:
    """Detect on a simulated session and add it to ``tal``: (detections, truth onsets ns)."""
    truth = np.array([int(r['impact_time_ns']) for r in sess.truth], np.int64)
    t = sess.streams['grip'].times_ns
    t0 = time.process_time()
    dets = detect_offline(sess.streams, cfg)
    tal.add(dets, truth, (t[-1] - t[0]) * 1e-9, time.process_time() - t0, labels)
    return dets, truth


def eval_sim(presets, seeds, cfg) -> List[Tally]:
    try:
        from racket_impact_ros.sim import SessionPlan, simulate_session
    except ImportError as exc:  # simulator not available
        print(f'simulator unavailable: {exc}')
        return []
    out = []
    for preset in presets:
        tal = Tally(f'sim:{preset}')
        tal_frame = Tally(f'sim:{preset} (frame hits only)')
        for seed in seeds:
            sess = simulate_session(SessionPlan.from_preset(preset, seed=seed))
            labels = [f'seed {seed} stroke {r["stroke_index"]} frame={r["frame_hit"]} '
                      f'grip peak={r["peak_accel_mps2"]["grip"]:.0f}' for r in sess.truth]
            dets, truth = tally_session(tal, sess, cfg, labels)
            fr = np.array([bool(r['frame_hit']) for r in sess.truth])
            if fr.any():
                e, _, ok, sd = match(dets, truth)
                tal_frame.n += int(fr.sum())
                tal_frame.hit += int((ok & fr).sum())
                e_all = dict(zip(np.flatnonzero(ok), zip(e, sd)))
                tal_frame.errs.extend(e_all[j][0] for j in np.flatnonzero(ok & fr))
                tal_frame.sigmas.extend(e_all[j][1] for j in np.flatnonzero(ok & fr))
        out.append(tal)
        if tal_frame.n:
            out.append(tal_frame)
    return out


def eval_noise_budget(seeds, cfg, scales=(1.0, 0.5, 0.25, 0.04)) -> List[Tally]:
    """The ``noisy`` preset's strokes with its grip noise density scaled (1, 1/2, 1/4, 1/25 = the
    lab sensor's), every other sensor property kept: how much of its onset error the noise makes."""
    from racket_impact_ros.sim import SessionPlan, simulate_session
    from racket_impact_ros.sim.parameters import load_sim_parameters
    noisy = load_sim_parameters().sensor_set('noisy')
    out = []
    for scale in scales:
        grip = dataclasses.replace(noisy.grip, noise_density_mps2_per_rthz=noisy.grip.noise_density_mps2_per_rthz * scale)
        sensors = dataclasses.replace(noisy, grip=grip)
        tal = Tally(f'sim:noisy, grip noise x {scale:g}')
        for seed in seeds:
            tally_session(tal, simulate_session(SessionPlan.from_preset('noisy', seed=seed, sensor_set=sensors)), cfg)
        out.append(tal)
    return out


def eval_bags(cfg) -> List[Tally]:
    out = []
    bags = sorted(p for p in (ROOT / 'bags').glob('*') if p.is_dir())
    if not bags:
        return out
    try:
        from racket_impact_ros.bag.encodings import decode_string
        from racket_impact_ros.bag.reader import open_bag
        from racket_impact_ros.streams import TRUTH_TOPIC
    except ImportError as exc:
        print(f'bag reader unavailable: {exc}')
        return out
    for p in bags:
        tal = Tally(f'bag:{p.name}')
        try:
            with open_bag(p) as bag:
                streams = bag.read_sensor_streams()
                truth = []
                for item in bag.iter_raw([TRUTH_TOPIC]):
                    raw = item[-1] if isinstance(item, tuple) else item.raw
                    truth.append(json.loads(decode_string(bytes(raw)))['impact_time_ns'])
        except Exception as exc:  # report and go on: the corpus is someone else's area
            print(f'bag {p.name}: cannot read ({type(exc).__name__}: {exc})')
            continue
        t = streams['grip'].times_ns if 'grip' in streams else next(iter(streams.values())).times_ns
        t0 = time.process_time()
        dets = detect_offline(streams, cfg)
        tal.add(dets, np.array(truth, np.int64), (t[-1] - t[0]) * 1e-9, time.process_time() - t0)
        out.append(tal)
    return out


def eval_synthetic(seeds, cfg, seconds=120.0) -> List[Tally]:
    out = []
    for rate in (500.0, 1000.0, 5000.0, 20000.0, 50000.0):
        for shape in ('halfsine', 'hertz'):
            tal = Tally(f'synthetic {rate / 1000:g} kHz {shape}')
            for seed in seeds:
                rng = np.random.default_rng(1000 + seed)
                imps = random_impacts(rng, seconds, shapes=(shape,))
                sens = default_sensors(rate, min(rate, 20000.0), min(rate, 20000.0),
                                       noise=float(rng.choice([0.5, 1.0, 2.0])))
                sess = make_session(seconds, imps, sens, seed=1000 + seed)
                t0 = time.process_time()
                dets = detect_offline(sess.streams, cfg)
                tal.add(dets, sess.truth_ns, seconds, time.process_time() - t0)
            out.append(tal)
    return out


def eval_swing_only(seconds, cfg) -> Tally:
    tal = Tally('synthetic swing-only 20 kHz grip')
    chunk = 250.0
    k = 0
    while tal.seconds < seconds - 1e-6:
        dur = min(chunk, seconds - tal.seconds)
        swings = list(np.arange(1.0, dur - 1.0, 1.3))
        sens = {'grip': SensorSpec(rate_hz=20000.0, noise_mps2=2.0),
                'wrist': SensorSpec(rate_hz=1000.0, noise_mps2=0.5, gain=0.3)}
        sess = make_session(dur, [], sens, seed=500 + k, swings=swings, swing_tangential_mps2=80.0,
                            swing_centripetal_mps2=250.0)
        c = DetectorConfig(**{**cfg.__dict__, 'sensors': ('grip', 'wrist')})
        t0 = time.process_time()
        dets = detect_offline(sess.streams, c)
        tal.add(dets, np.zeros(0, np.int64), dur, time.process_time() - t0)
        k += 1
    return tal


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--seeds', type=int, default=3, help='how many seeds per preset')
    ap.add_argument('--first-seed', type=int, default=1,
                    help='the first of them (fresh seeds for an out-of-sample check: the choices were made on 1-3)')
    ap.add_argument('--swing-seconds', type=float, default=1000.0)
    ap.add_argument('--quick', action='store_true', help='1 seed, 250 s swing-only, no synthetic sweep')
    ap.add_argument('--noise-budget', action='store_true',
                    help='also the noisy preset with its grip noise scaled by 1, 1/2, 1/4 and 1/25 (the lab sensor)')
    args = ap.parse_args()
    seeds = list(range(args.first_seed, args.first_seed + (1 if args.quick else args.seeds)))
    cfg = DetectorConfig()
    objects = PresetNames().resolve()
    racket_cfg = dataclasses.replace(cfg, primary_wave=grip_wave_travel(objects['racket'], objects['layout']))
    tallies: List[Tally] = []
    tallies += eval_sim(('default_lab', 'noisy', 'consumer_imu'), seeds, racket_cfg)
    if args.noise_budget:
        tallies += eval_noise_budget(seeds, racket_cfg)
    tallies += eval_bags(racket_cfg)
    if not args.quick:
        tallies += eval_synthetic(seeds, cfg)
    tallies.append(eval_swing_only(250.0 if args.quick else args.swing_seconds, cfg))
    print(HEADER)
    for t in tallies:
        print(t.row())
    misses = [m for t in tallies for m in t.misses]
    if misses:
        print('missed strokes:')
        for m in misses:
            print('  ', m)
    return 0


if __name__ == '__main__':
    sys.exit(main())
