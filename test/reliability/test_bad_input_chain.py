"""Bad sensor input into a real impact_predictor process: every fault gives a
flagged event record or a diagnostic naming it, and the node stays up and
keeps reporting later impacts.

Input: raw CDR bytes published from this process (``faults``), built from a
short simulated session (3 strokes in 3.7 s, 3 sensors at 20 kHz, 10 ms
blocks). Most faults run one after another on one node ("chain"): each
scenario is a fresh copy of the session on one continuous time line, so the
node sees one long session with faults in it; diagnostics counters are
compared before and after each scenario. Faults that change a sensor for
good (never seen, wrong rate, Imu conventions) get a node of their own
(test_bad_input_nodes).
"""
from __future__ import annotations

import numpy as np
import pytest

import faults as F
from racket_impact_ros.bag import encodings
from racket_impact_ros.streams import SENSORS
from rig import RATE, STALE, PredictorRig, counts as _counts, delta as _delta, one_each as _one_each



class Chain:
    """One impact_predictor fed scenario after scenario on one time line."""

    def __init__(self):
        # a sensor counts as gone after 1 s of wall time without it (default 2 s), so that the
        # stop-and-come-back scenario fits in a 3.7 s session at real time
        self.rig = PredictorRig(params={'sensor_lag_tolerance_s': 1.0})
        self.index = 0
        self.log = []      # (scenario, what happened) for docs/reliability.md

    def run(self, name, edit=None, extra=None, expect=3, rate=RATE):
        """Feed one session copy (blocks edited by ``edit``; ``extra(items, truth)`` may rewrite
        the message list); returns (events of this copy, truth, counters before, after)."""
        blocks, truth = F.segment(self.index, edit)
        self.index += 1
        items = F.encode_all(blocks)
        if extra is not None:
            items = extra(items, truth)
        before = _counts(self.rig, wait=self.index > 1)
        seen = len(self.rig.events())
        self.rig.play(F.Feed(items, truth), rate_factor=rate)
        self.rig.wait_events(seen + expect, timeout=60.0)
        events = self.rig.events()[seen:]
        after = _counts(self.rig)
        assert self.rig.alive(), f'{name}: impact_predictor died'
        return events, truth, before, after


@pytest.fixture(scope='module')
def chain(module_domain):
    c = Chain()
    yield c
    code, err = c.rig.close()
    assert code == 0, err
    assert 'Traceback' not in err


def test_nan_and_infinite_samples(chain):
    def edit(sensor, blk, truth):
        if F.in_stroke(blk, truth[1]):
            if sensor == 'grip':
                blk.accel[50:60, 2] = np.nan
            if sensor == 'wrist':
                blk.accel[20, 0] = np.inf
                blk.accel[21, 1] = -np.inf
        return blk
    events, truth, before, after = chain.run('nan', edit)
    ev = _one_each(events, truth)
    assert 'nan_in_window' in ev[1]['flags']
    assert 'nan_in_window' not in ev[2]['flags']          # later impacts unaffected
    assert _delta(before, after, 'grip', 'nonfinite') > 0
    assert _delta(before, after, 'wrist', 'nonfinite') > 0
    assert 'nonfinite' in chain.rig.sensor_diag('wrist')['message']


def test_duplicated_blocks(chain):
    def extra(items, truth):
        out = []
        for m in items:
            out.append(m)
            if m.key == 'grip' and abs(m.time_s * 1e9 - truth[1]['impact_time_ns']) < 30e6:
                out.append(m)                       # the same block published twice
        return out
    events, truth, before, after = chain.run('duplicates', extra=extra)
    _one_each(events, truth)                          # no duplicate event from duplicate input
    assert _delta(before, after, 'grip', 'duplicates') >= 1000
    assert 'duplicates' in chain.rig.sensor_diag('grip')['message']


def test_out_of_order_blocks(chain):
    def extra(items, truth):
        t1 = truth[1]['impact_time_ns']
        grip = [i for i, m in enumerate(items) if m.key == 'grip' and 0 < m.time_s * 1e9 - t1]
        late = items.pop(grip[2])                     # the block 20-30 ms after the impact ...
        after = next(i for i, m in enumerate(items) if m.key == 'grip' and m.time_s * 1e9 - t1 > 40e6)
        items.insert(after + 1, late)                 # ... arrives 20 ms late: beyond the 10 ms re-order window
        near = [i for i, m in enumerate(items) if m.key == 'grip'
                and 0.3e9 < m.time_s * 1e9 - t1 < 0.4e9]
        items[near[0]], items[near[1]] = items[near[1]], items[near[0]]   # 10 ms late: inside the window
        return items
    events, truth, before, after = chain.run('out of order', extra=extra)
    ev = _one_each(events, truth)
    assert 'out_of_order_input' in ev[1]['flags'] and 'gap_in_window' in ev[1]['flags']
    assert 'out_of_order_input' not in ev[2]['flags']
    assert _delta(before, after, 'grip', 'out_of_order_blocks') == 2
    assert _delta(before, after, 'grip', 'out_of_order_dropped') == 200   # the late block only; the other re-ordered
    assert _delta(before, after, 'grip', 'missing_samples') == 200
    assert 'out_of_order_blocks' in chain.rig.sensor_diag('grip')['message']


def test_gaps_and_dropped_blocks(chain):
    lost = []

    def edit(sensor, blk, truth):
        t1 = truth[1]['impact_time_ns']
        if sensor == 'grip' and t1 + 5e6 < blk.stamp_ns < t1 + 40e6:
            lost.append(len(blk))
            return None                               # blocks lost inside the window
        if sensor == 'elbow' and t1 + 0.4e9 < blk.stamp_ns < t1 + 0.45e9:
            return None                               # and some elsewhere
        return blk
    events, truth, before, after = chain.run('gaps', edit)
    ev = _one_each(events, truth)
    assert 'gap_in_window' in ev[1]['flags']
    assert 'gap_in_window' not in ev[2]['flags']
    assert _delta(before, after, 'grip', 'missing_samples') == sum(lost) > 0
    assert _delta(before, after, 'elbow', 'missing_samples') > 0
    assert 'gaps' in chain.rig.sensor_diag('grip')['message']


def test_sensor_stops_and_comes_back(chain):
    def edit(sensor, blk, truth):
        if sensor == 'wrist' and truth[0]['impact_time_ns'] + 0.2e9 < blk.stamp_ns < truth[2]['impact_time_ns'] - 0.3e9:
            return None
        return blk
    n0 = len(chain.rig.collector.raws('/diagnostics'))
    # real time: the wrist is away for 1.7 s of wall time, past sensor_lag_tolerance_s (1 s here)
    # and then stale_after_s (0.5 s of session time)
    events, truth, before, after = chain.run('wrist stops', edit, rate=1.0)
    ev = _one_each(events, truth)
    assert 'missing_sensor:wrist' in ev[1]['flags']
    assert 'missing_sensor:wrist' not in ev[0]['flags'] and 'missing_sensor:wrist' not in ev[2]['flags']
    assert 'wrist' in ev[2]['detection']['sensors_present']
    # while it was away the wrist input was reported stale
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message
    levels = []
    for raw in chain.rig.collector.raws('/diagnostics')[n0:]:
        for st in deserialize_message(raw, DiagnosticArray).status:
            if st.name == 'impact_predictor: wrist input':
                levels.append((int.from_bytes(st.level, 'little') if isinstance(st.level, bytes) else st.level,
                               st.message))
    assert any(level == STALE and 'stale' in msg for level, msg in levels), levels
    assert _delta(before, after, 'wrist', 'clock_jumps') == 1   # the 1.9 s hole counts as a jump, not missing samples


def test_wrong_encoding_and_inconsistent_layout(chain):
    sess = F.session()
    sample = sess.streams['grip']

    def extra(items, truth):
        t1 = truth[1]['impact_time_ns']
        out = []
        for m in items:
            if m.key == 'grip' and -0.3e9 < m.time_s * 1e9 - t1 < -0.25e9:
                blk = encodings.decode_block(m.raw, 'grip')
                # Imu bytes on the block topic instead of this block
                out.append(F.Msg('grip', encodings.encode_imu('grip', blk.frame_id, blk.stamp_ns, (0.0, 0.0, 9.8)),
                                 m.time_s))
                continue
            if m.key == 'wrist' and -0.3e9 < m.time_s * 1e9 - t1 < -0.25e9:
                blk = encodings.decode_block(m.raw, 'wrist')
                out.append(F.Msg('wrist', F.block_with_layout(blk, row_step_delta=16), m.time_s))
                continue
            if m.key == 'elbow' and -0.3e9 < m.time_s * 1e9 - t1 < -0.25e9:
                blk = encodings.decode_block(m.raw, 'elbow')
                out.append(F.Msg('elbow', F.block_with_layout(blk, drop_field='z'), m.time_s))
                continue
            out.append(m)
        return out
    del sample
    events, truth, before, after = chain.run('wrong encoding', extra=extra)
    ev = _one_each(events, truth)
    diag = chain.rig.fresh_diagnostics()
    grip, wrist, elbow = (diag[f'impact_predictor: {s} input'] for s in SENSORS)
    assert _delta(before, after, 'grip', 'decode_errors') >= 4
    assert 'undecodable' in grip['message'] and 'PointCloud2' in grip['message']
    assert 'row_step' in wrist['message']
    assert "missing field(s) z" in elbow['message']
    assert 'gap_in_window' not in ev[1]['flags']        # the lost blocks are 250 ms before the impact


def test_sender_clock_jumps_forward(chain):
    jump_ns = 5_000_000_000

    def edit(sensor, blk, truth):
        if blk.stamp_ns > truth[0]['impact_time_ns'] + 0.4e9:
            blk.stamp_ns += jump_ns
        return blk
    events, truth, before, after = chain.run('clock jump', edit)
    truth = [truth[0]] + [dict(r, impact_time_ns=r['impact_time_ns'] + jump_ns) for r in truth[1:]]
    ev = _one_each(events, truth)
    assert all(_delta(before, after, s, 'clock_jumps') == 1 for s in SENSORS)
    assert all(_delta(before, after, s, 'missing_samples') == 0 for s in SENSORS)   # a jump, not 5 s of loss
    assert 'clock_jumps' in chain.rig.sensor_diag('grip')['message']
    assert ev[2]['measured']['grip'] is not None


def test_chain_node_still_healthy_after_all_faults(chain):
    events, truth, before, after = chain.run('clean after faults')
    ev = _one_each(events, truth)
    assert all(_delta(before, after, s, 'missing_samples') == 0 for s in SENSORS)
    assert all(set(e['detection']['sensors_present']) == set(SENSORS) for e in ev)
