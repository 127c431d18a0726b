"""Bad sensor input that changes a sensor for good (never seen, clipped range,
wrong rate, Imu conventions): each on an impact_predictor of its own, fed raw
CDR bytes built from a short simulated session (see test_bad_input_chain).
Every fault gives a flagged event record or a diagnostic naming it, and
every stroke is still reported once.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import faults as F
from racket_impact_ros.bag import encodings
from racket_impact_ros.streams import SENSORS
from rig import RATE, STALE, PredictorRig, one_each as _one_each


def _single(edit=None, params=None, encoding=None, items=None, expect=3, rate=RATE, timeout=90.0):
    rig = PredictorRig(params=params, encoding=encoding)
    try:
        blocks, truth = F.segment(0, edit)
        feed = F.Feed(items(blocks, truth) if items else F.encode_all(blocks), truth)
        rig.play(feed, rate_factor=rate)
        events = rig.wait_events(expect, timeout=timeout)
        diags = rig.fresh_diagnostics()
        alive = rig.alive()
    finally:
        code, err = rig.close()
    assert alive, err[-3000:]
    assert code == 0 and 'Traceback' not in err, err
    return events, truth, diags


def test_sensor_never_appears_and_saturated_grip():
    clip = 1500.0

    def edit(sensor, blk, truth):
        if sensor == 'elbow':
            return None
        if sensor == 'grip':
            blk.accel[:, 2] = np.clip(blk.accel[:, 2], -clip, clip)   # a sensor range of 1500 m/s^2
        return blk
    events, truth, diags = _single(edit)
    ev = _one_each(events, truth)
    for e in ev:
        assert 'missing_sensor:elbow' in e['flags']
        assert e['measured']['elbow'] is None
        assert 'saturated' in e['flags'] and 'saturated' in e['measured']['grip']['flags']
    elbow = diags['impact_predictor: elbow input']
    assert elbow['level'] == STALE and elbow['message'] == 'no data yet'
    assert 'saturated' in diags['impact_predictor: grip input']['message']


def test_wildly_wrong_sample_rates():
    def edit(sensor, blk, truth):
        if sensor == 'elbow':           # 200 Hz: every 100th sample
            blk.t_offset_s = blk.t_offset_s[::100].copy()
            blk.accel = blk.accel[::100].copy()
        if sensor == 'wrist':           # offsets in ms read as s: claims 20 Hz, blocks 10 s long
            blk.t_offset_s = (blk.t_offset_s * 1000).astype(np.float32)
        return blk
    events, truth, diags = _single(edit, expect=3)
    ev = _one_each(events, truth)
    for e in ev:
        assert 'low_sample_rate' in e['flags']
        assert e['detection']['sample_rate_hz']['elbow'] == pytest.approx(200.0, rel=0.01)
    elbow = diags['impact_predictor: elbow input']['message']
    wrist = diags['impact_predictor: wrist input']['message']
    assert 'rate 200 Hz below 5000 Hz' in elbow
    assert 'rate 20 Hz below 5000 Hz' in wrist and 'out_of_order_blocks' in wrist


def test_imu_without_rep145_markers():
    """Imu at 1 kHz with every covariance zero and a zero quaternion (a driver that
    ignores REP-145): the acceleration is used, the diagnostics say what was ignored;
    an Imu that marks its acceleration absent (covariance[0] = -1) is not used."""
    sess = F.session()
    step = 20                               # 20 kHz -> 1 kHz

    def items(blocks, truth):
        per = {}
        for sensor in SENSORS:
            st = sess.streams[sensor]
            t, a = st.times_ns[::step], st.accel[::step]
            raws = []
            for k, (ti, ai) in enumerate(zip(t, a)):
                if sensor == 'grip':
                    raw = F.imu_zero_covariance(st.frame_id, int(ti), ai)
                elif sensor == 'wrist' and k % 500 == 7:
                    raw = bytearray(encodings.encode_imu(sensor, st.frame_id, int(ti), ai))
                    body = len(raw) - 8 * 37
                    raw[body + 8 * 28:body + 8 * 29] = np.float64(-1.0).tobytes()   # accel covariance[0]
                    raw = bytes(raw)
                else:
                    raw = encodings.encode_imu(sensor, st.frame_id, int(ti), ai)
                raws.append((ti * 1e-9, raw))
            per[sensor] = raws
        return F.merge(per)
    events, truth, diags = _single(encoding={s: 'imu' for s in SENSORS}, items=items, rate=1.0)
    ev = _one_each(events, truth)
    assert all('low_sample_rate' in e['flags'] for e in ev)
    grip = diags['impact_predictor: grip input']
    n = len(sess.streams['grip'].times_ns[::step])
    received = int(grip['values']['samples_received'])
    assert received > 0.9 * n        # all of them on an idle machine; an overloaded one may lose some
    assert grip['values']['imu_without_rep145_markers'] == str(received)   # every one received is counted
    assert 'without the REP-145 absent markers' in grip['message']
    wrist = diags['impact_predictor: wrist input']
    assert 0 < int(wrist['values']['decode_errors']) <= len(range(7, n, 500))
    assert 'linear_acceleration marked absent' in wrist['message']
    assert diags['impact_predictor: elbow input']['values']['imu_without_rep145_markers'] == '0'


def test_sensors_whose_driver_leaves_the_stamp_at_zero():
    """Every block of all three sensors with header.stamp 0 (a driver that does not stamp):
    live, such samples cannot be aligned (an arrival clock was tried and gave duplicate events
    on a loaded machine), so the node says so in its diagnostics, stays up and reports no
    impact from them (no silent wrong number). Offline, a recorded bag is stamped from its
    receive times (test/bag/test_unstamped.py)."""
    def items(blocks, truth):
        return F.merge({s: [(F.block_end_s(b), encodings.encode_block(dataclasses.replace(b, stamp_ns=0)))
                            for b in bl] for s, bl in blocks.items()})
    events, truth, diags = _single(items=items, expect=1, timeout=3.0)
    assert events == []
    for sensor in SENSORS:
        status = diags[f'impact_predictor: {sensor} input']
        assert int(status['values']['messages_without_stamp']) > 1
        assert 'without a header stamp (0): their samples cannot be aligned live' in status['message']


def test_malformed_truth_and_event_records():
    """Garbage on the truth topic (impact_predictor) and on the events topic (shock_report):
    ignored and counted, never a crash; the real impacts are still reported."""
    import json
    import time

    from std_msgs.msg import String

    from node_helpers import Collector, NodeProcess
    from racket_impact_ros.derived import REPORT_TOPIC
    from racket_impact_ros.streams import EVENTS_TOPIC, TRUTH_TOPIC

    reports = Collector({REPORT_TOPIC: String})
    report_node = NodeProcess('shock_report', {'waveform_timeout_s': 0.5})
    rig = PredictorRig()
    try:
        truth_pub = reports.publisher(TRUTH_TOPIC, String)
        event_pub = reports.publisher(EVENTS_TOPIC, String)
        assert reports.wait_for(lambda: truth_pub.get_subscription_count() > 0
                                and event_pub.get_subscription_count() > 0, 120.0)
        blocks, truth = F.segment(0)
        bad_truth = [b'\x00\x01\x00\x00\x05\x00\x00\x00{{{{\x00',                       # not JSON
                     encodings.encode_string('[1, 2, 3]'),                                 # not an object
                     encodings.encode_string(json.dumps({'impact_time_ns': truth[1]['impact_time_ns']})),
                     encodings.encode_string(json.dumps(dict(truth[2], racket_speed_mps='fast')))]
        for raw in bad_truth:
            truth_pub.publish(raw)
        for text in ('not json', '{"impact_id": "x"}', '{"impact_id": 99}',
                     '{"impact_id": 98, "onset_ns": 1, "waveform_stamps_ns": [1, 2]}'):
            event_pub.publish(encodings.encode_string(text))
        time.sleep(1.0)
        rig.play(F.Feed(F.encode_all(blocks), truth), rate_factor=RATE)
        events = rig.wait_events(3, timeout=90.0)
        reports.wait_for(lambda: reports.count(REPORT_TOPIC) >= 3, 30.0)
        diags = rig.fresh_diagnostics()
        assert rig.alive() and report_node.proc.poll() is None
    finally:
        code, err = rig.close()
        rcode, _, rerr = report_node.stop()
        reports.close()
    assert code == 0 and rcode == 0, (err, rerr)
    assert 'Traceback' not in err + rerr
    ev = _one_each(events, truth)
    assert all(e['truth'] is None for e in ev)                     # no incomplete truth attached
    assert diags['impact_predictor: processing']['values']['truth_records_rejected'] == str(len(bad_truth))
    report_ids = {json.loads(encodings.decode_string(r))['impact_id'] for r in reports.raws(REPORT_TOPIC)}
    assert {e['impact_id'] for e in ev} <= report_ids  # the malformed events were ignored, the real ones reported
