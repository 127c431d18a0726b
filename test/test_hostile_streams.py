"""Hostile input through the offline pipeline (the live node's code path): a sensor
that starts or stops next to an impact, a gap, a NaN run or inf samples at an impact,
repeated stamps, a stuck sensor, a clock stepping back, clipping after an impact. None
may raise; every record must encode as strict JSON; the strokes the damage does not
touch are still found, once each; clipped windows are flagged."""
import dataclasses
from typing import Callable, Dict, Tuple

import numpy as np
import pytest

from racket_impact_ros.jsonutil import dumps
from racket_impact_ros.pipeline import ImpactPipeline, analyze_streams
from racket_impact_ros.report import build_report
from racket_impact_ros.sim.session import SessionPlan, simulate_session
from racket_impact_ros.streams import SensorStream

#: strokes further than this from the damaged one must come out untouched (s)
UNTOUCHED_S = 0.5


@pytest.fixture(scope='module')
def session():
    return simulate_session(SessionPlan.from_preset('default_lab', n_strokes=5, seed=3))


@pytest.fixture(scope='module')
def pipeline():
    return ImpactPipeline()


def _keep(st: SensorStream, keep: np.ndarray) -> SensorStream:
    return dataclasses.replace(st, times_ns=st.times_ns[keep], accel=st.accel[keep])


def _starts_before(st, hit_ns):
    return _keep(st, st.times_ns >= hit_ns - int(2.8e-3 * 1e9))


def _stops_after(st, hit_ns):
    return _keep(st, st.times_ns <= hit_ns + int(20e-3 * 1e9))


def _gap_across(st, hit_ns):
    return _keep(st, (st.times_ns < hit_ns - int(2e-3 * 1e9)) | (st.times_ns > hit_ns + int(30e-3 * 1e9)))


def _nan_run(st, hit_ns):
    a = st.accel.copy()
    a[(st.times_ns > hit_ns) & (st.times_ns < hit_ns + int(5e-3 * 1e9))] = np.nan
    return dataclasses.replace(st, accel=a)


def _inf_samples(st, hit_ns):
    a = st.accel.copy()
    a[np.flatnonzero(st.times_ns > hit_ns)[:7], 2] = np.inf
    return dataclasses.replace(st, accel=a)


def _repeated_stamps(st, hit_ns):
    t = st.times_ns.copy()
    i = int(np.searchsorted(t, hit_ns))
    t[i:i + 50] = t[i]
    return dataclasses.replace(st, times_ns=t)


def _stuck(st, hit_ns):
    return dataclasses.replace(st, accel=np.repeat(st.accel[:1], st.accel.shape[0], axis=0))


def _clock_back(st, hit_ns):
    t = st.times_ns.copy()
    t[t > hit_ns + int(0.2 * 1e9)] -= int(1.5e9)
    return dataclasses.replace(st, times_ns=t)


def _clipped_after(st, hit_ns):
    a = st.accel.copy()
    late = st.times_ns > hit_ns - int(0.2 * 1e9)
    a[late] = np.clip(a[late], -50.0, 50.0)
    return dataclasses.replace(st, accel=a)


#: (sensor, damage(stream, hit time ns) -> stream, whether it reaches past the damaged stroke)
CASES: Dict[str, Tuple[str, Callable[[SensorStream, int], SensorStream], bool]] = {
    'grip starts 2.8 ms before a hit': ('grip', _starts_before, False),
    'grip stops 20 ms after a hit': ('grip', _stops_after, True),
    'grip gap across a hit': ('grip', _gap_across, False),
    'grip NaN run at a hit': ('grip', _nan_run, False),
    'wrist inf samples at a hit': ('wrist', _inf_samples, False),
    'grip repeated stamps at a hit': ('grip', _repeated_stamps, False),
    'wrist stuck': ('wrist', _stuck, True),
    'elbow clock steps back': ('elbow', _clock_back, True),
    'grip clipped at 50 m/s^2': ('grip', _clipped_after, True),
}


@pytest.mark.parametrize('case', list(CASES))
def test_hostile_stream_gives_records_not_errors(session, pipeline, case):
    sensor, damage, lasting = CASES[case]
    hits = np.array([t['impact_time_ns'] for t in session.truth], np.int64)
    k = 2                                    # the damaged stroke, inside the session
    streams = dict(session.streams)
    streams[sensor] = damage(streams[sensor], int(hits[k]))
    results = analyze_streams(pipeline, streams, session.truth)
    for r in results:
        dumps(r.event)
        dumps(build_report(r.event, r.waveforms, 0.53))
    found = [r.event['truth']['stroke_index'] for r in results if r.event.get('truth')]
    untouched = [i for i, h in enumerate(hits)
                 if abs(h - hits[k]) > UNTOUCHED_S * 1e9 and not (lasting and h > hits[k])]
    for i in untouched:
        assert found.count(session.truth[i]['stroke_index']) == 1, (case, found)
    if damage is _clipped_after:
        later = [r.event for r in results if r.event['onset_ns'] > hits[k] - int(0.2 * 1e9)]
        assert later and all(any(f.startswith('saturated') for f in ev['flags']) for ev in later), \
            [ev['flags'] for ev in later]
