"""Processes: kill -9 and restart of impact_predictor in a running session,
kill -9 of a whole session (the recording's closed segments stay complete),
kill -9 of impact_predictor's pipeline child process, SIGINT / SIGTERM
shutting each node down within a bound, and impact_predictor's processes
under SCHED_FIFO (realtime_priority), with and without the right to it.

The shutdown bound (STOP_BOUND_S) is a behaviour bound, not a performance
figure: the nodes stop between callbacks, so the time is one callback plus
teardown; it is kept generous for a loaded CI machine.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import String

import faults as F
from node_helpers import REPO, Collector, NodeProcess
from privileges import WITHOUT_RTPRIO, may_use_fifo
from rig import PredictorRig, one_each
from racket_impact_ros.bag import encodings, open_bag, read_segments
from racket_impact_ros.derived import SUMMARY_TOPIC
from racket_impact_ros.realtime import process_thread_ids, scheduling_of
from racket_impact_ros.streams import DIAGNOSTICS_TOPIC, EVENTS_TOPIC, SENSOR_TOPICS, TRUTH_TOPIC

STOP_BOUND_S = 2.0
START_TIMEOUT_S = 180.0
#: After a (re)start the detector needs its noise floor (floor_window_s = 1 s) before it can trigger.
WARMUP_S = 1.5
#: Most strokes of the kill-and-restart session (2-4 s apart at real time). The stream is
#: stopped once the restarted node has reported a stroke that came after its warm-up, so a
#: slow restart (22-29 s on 2026-12-21, where a 9-stroke session of about 30 s had ended
#: before it) still leaves strokes after it.
N_STROKES = 40
#: After the last stroke a window needs, of the session's own data: the post-trigger window
#: and the detector's wait for it (s).
WINDOW_TAIL_S = 0.2
#: The stream runs on this long after the restarted node's first stroke past its warm-up, so
#: that stroke's whole window is in the recording (s).
STREAM_TAIL_S = 1.0


def _grip_clock(recording) -> tuple:
    """(median of bag receive time - last sample stamp of the recorded grip blocks, i.e. session
    -> wall clock, ns; the last recorded grip sample's stamp, ns)."""
    diffs, last = [], None
    for _topic, _type, received, raw in recording.iter_raw([SENSOR_TOPICS['grip']]):
        blk = encodings.decode_block(raw, 'grip')
        end = blk.stamp_ns + float(blk.t_offset_s[-1]) * 1e9
        diffs.append(received - end)
        last = end if last is None else max(last, end)
    return float(np.median(diffs)), last


def _reported_from(collector: Collector, first_index: int) -> bool:
    """Whether an event seen so far matches (onset within 5 ms) a truth stroke of index at least
    ``first_index``."""
    impacts = [r['impact_time_ns'] for r in (json.loads(encodings.decode_string(raw))
                                             for raw in collector.raws(TRUTH_TOPIC))
               if r['stroke_index'] >= first_index]
    onsets = [json.loads(encodings.decode_string(raw))['onset_ns'] for raw in collector.raws(EVENTS_TOPIC)]
    return any(abs(o - t) <= 5e6 for o in onsets for t in impacts)


def _recorded(recording, topic):
    return [json.loads(encodings.decode_string(raw)) for _t, _ty, _ts, raw in recording.iter_raw([topic])]


def test_kill_9_impact_predictor_and_restart(tmp_path):
    """kill -9 of impact_predictor between strokes, restart: it resumes; the recording holds every
    stroke outside the down time once, and the strokes it lacks all fall in the down time. The
    session runs until the restarted node has reported a stroke past its warm-up, and a second
    longer; the strokes checked are those the stream sent in full."""
    rec_dir = tmp_path / 'rec'
    collector = Collector({EVENTS_TOPIC: String, TRUTH_TOPIC: String, DIAGNOSTICS_TOPIC: DiagnosticArray})
    report = NodeProcess('shock_report', {'record_dir': str(rec_dir), 'record_segment_s': 3.0})
    impact = NodeProcess('impact_predictor')
    stream = NodeProcess('accel_stream', {'strokes': N_STROKES, 'seed': 11, 'rate_factor': 1.0, 'wait_for_subscribers': 2,
                                          'wait_timeout_s': START_TIMEOUT_S})
    restarted = None
    try:
        assert collector.wait_for(lambda: collector.count(EVENTS_TOPIC) >= 1, START_TIMEOUT_S + 60), \
            'no events before the kill'
        collector.wait_for(lambda: False, 0.3)     # just after an event: the next stroke is 2-4 s away
        killed_at = time.time_ns()
        impact.proc.send_signal(signal.SIGKILL)
        assert impact.proc.wait(10) == -signal.SIGKILL
        events_before = collector.count(EVENTS_TOPIC)
        n_diag = collector.count(DIAGNOSTICS_TOPIC)
        restarted = NodeProcess('impact_predictor')
        assert collector.wait_for(lambda: collector.count(DIAGNOSTICS_TOPIC) > n_diag, START_TIMEOUT_S)
        ready_at = time.time_ns()
        collector.wait_for(lambda: False, WARMUP_S + 0.5)
        n_truth_warm = collector.count(TRUTH_TOPIC)     # the strokes after these come after the warm-up
        assert collector.wait_for(lambda: _reported_from(collector, n_truth_warm)
                                  or stream.proc.poll() is not None, START_TIMEOUT_S)
        collector.wait_for(lambda: False, STREAM_TAIL_S)
        stream_code, _, stream_err = stream.stop()
        assert stream_code == 0, stream_err
        collector.wait_for(lambda: False, 3.0)      # last window, idle flush, reports
        assert restarted.proc.poll() is None
    finally:
        stream.stop()
        code, _, err = (restarted or impact).stop()
        report_code, _, report_err = report.stop()
        collector.close()
    assert code == 0, err
    assert report_code == 0, report_err
    with read_segments(rec_dir) as recording:
        events = _recorded(recording, EVENTS_TOPIC)
        offset, last_sample = _grip_clock(recording)
        recorded_truth = _recorded(recording, TRUTH_TOPIC)
    # truth as recorded and as seen here (either may have matched the stream a moment late)
    by_index = {r['stroke_index']: r for r in recorded_truth}
    by_index.update({r['stroke_index']: r for r in
                     (json.loads(encodings.decode_string(raw)) for raw in collector.raws(TRUTH_TOPIC))})
    assert sorted(by_index) == list(range(len(by_index)))
    # the strokes whose windows the stream sent in full before it was stopped
    truth = [by_index[i] for i in sorted(by_index)
             if by_index[i]['impact_time_ns'] + WINDOW_TAIL_S * 1e9 <= last_sample]
    assert len(truth) >= 3
    seen = {(e['impact_id'], e['onset_ns']) for e in
            (json.loads(encodings.decode_string(raw)) for raw in collector.raws(EVENTS_TOPIC))}
    recorded = {(e['impact_id'], e['onset_ns']) for e in events}
    assert seen <= recorded and len(recorded) >= events_before   # every record seen published is recorded
    down = (killed_at, ready_at + WARMUP_S * 1e9)
    found, lost, in_down = [], [], []
    for record in truth:
        wall = record['impact_time_ns'] + offset
        hits = [e for e in events if abs(e['onset_ns'] - record['impact_time_ns']) <= 5e6]
        assert len(hits) <= 1, f"stroke {record['stroke_index']} reported {len(hits)} times"
        during = down[0] - 0.1e9 <= wall <= down[1]
        (in_down if during else found if hits else lost).append(record['stroke_index'])
        if not during:
            assert hits, f"stroke {record['stroke_index']} outside the down time is missing"
    reported_in_down = [i for i in in_down
                        if any(abs(e['onset_ns'] - truth[i]['impact_time_ns']) <= 5e6 for e in events)]
    print(f'\nkill -9 impact_predictor: down {(ready_at - killed_at) * 1e-9:.1f} s (kill to first diagnostics of '
          f'the new process); {len(truth) - len(in_down)} strokes outside the down time, all reported once; '
          f'strokes in it: {in_down}, of which reported {reported_in_down}; events recorded {len(events)}')
    assert not lost
    assert any(r['impact_time_ns'] + offset > down[1] for r in truth), 'no stroke after the restart'


def _children(pid: int):
    """PIDs whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in Path('/proc').iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / 'stat').read_text().rsplit(')', 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def test_kill_9_whole_session_closed_segments_read_back(tmp_path):
    rec_dir = tmp_path / 'rec'
    params = tmp_path / 'params.yaml'
    params.write_text('shock_report:\n  ros__parameters:\n    record_segment_s: 2.0\n')
    cli = subprocess.Popen([sys.executable, '-m', 'racket_impact_ros.cli', 'live', '--strokes', '10', '--rate-factor',
                            '1', '--quiet', '--no-plots', '--out', str(tmp_path / 'session'), '--record', str(rec_dir),
                            '--config', str(params)], cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True, env=dict(os.environ, PYTHONUNBUFFERED='1'))
    collector = Collector({EVENTS_TOPIC: String})
    try:
        def closed():
            return [p for p in rec_dir.glob('segment_*') if (p / 'metadata.yaml').exists()] if rec_dir.exists() else []
        # streaming and detecting, then two more segments closed
        assert collector.wait_for(lambda: collector.count(EVENTS_TOPIC) >= 1 or cli.poll() is not None,
                                  START_TIMEOUT_S + 60)
        assert cli.poll() is None, cli.stderr.read()
        n_closed = len(closed())
        assert collector.wait_for(lambda: len(closed()) >= n_closed + 2 or cli.poll() is not None, 30.0)
        assert cli.poll() is None, cli.stderr.read()
        nodes = _children(cli.pid)
        assert len(nodes) == 3
        for pid in [cli.pid] + nodes:             # every process of the session at once
            os.kill(pid, signal.SIGKILL)
        cli.wait(10)
        for pid in nodes:
            for _ in range(100):
                if not Path(f'/proc/{pid}').exists() or 'Z' in Path(f'/proc/{pid}/stat').read_text().split()[2]:
                    break
                time.sleep(0.05)
    finally:
        collector.close()
        if cli.poll() is None:
            cli.kill()
            cli.wait()
    segments = sorted(rec_dir.glob('segment_*'))
    closed = [p for p in segments if (p / 'metadata.yaml').exists()]
    assert len(closed) >= 2
    total = 0
    for seg in closed:                            # each closed segment reads completely, counts as stated
        with open_bag(seg, strict=True, allow_empty=True) as bag:
            read = bag.count_messages()
            assert all(bag.topics[t].count == n for t, n in read.items()), bag.warnings
            total += sum(read.values())
    assert total > 0
    with read_segments(rec_dir) as recording:    # the whole directory opens; the open segment is reported
        assert sum(1 for _ in recording.iter_raw([SENSOR_TOPICS['grip']])) > 0
        opened = [w for w in recording.warnings if 'no metadata.yaml' in w]
    assert len(opened) == len(segments) - len(closed)


def _ready(name, collector, node):
    """Wait until a started node is up (its publishers matched in the collector)."""
    topic = {'impact_predictor': DIAGNOSTICS_TOPIC, 'shock_report': SUMMARY_TOPIC,
             'accel_stream': SENSOR_TOPICS['grip']}[name]
    assert collector.wait_for(lambda: collector.node.count_publishers(topic) > 0 or node.proc.poll() is not None,
                              START_TIMEOUT_S)
    assert node.proc.poll() is None, node.stop()
    collector.wait_for(lambda: False, 0.5)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_stops_each_node_within_bound(tmp_path, sig):
    collector = Collector({DIAGNOSTICS_TOPIC: DiagnosticArray, SUMMARY_TOPIC: String})
    nodes = {'shock_report': NodeProcess('shock_report', {'record_dir': str(tmp_path / 'rec')}),
             'impact_predictor': NodeProcess('impact_predictor'),
             'accel_stream': NodeProcess('accel_stream', {'strokes': 50, 'rate_factor': 1.0, 'wait_for_subscribers': 2,
                                                          'wait_timeout_s': 60.0})}
    timings = {}
    try:
        for name, node in nodes.items():
            _ready(name, collector, node)
        collector.wait_for(lambda: False, 2.0)    # streaming: impact_predictor and the recorder are busy
        for name in ('accel_stream', 'impact_predictor', 'shock_report'):
            proc = nodes[name].proc
            started = time.monotonic()
            proc.send_signal(sig)
            try:
                code = proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                code = None
            timings[name] = (time.monotonic() - started, code)
    finally:
        results = {name: node.stop() for name, node in nodes.items()}
        collector.close()
    print(f'\n{signal.Signals(sig).name}: ' + ', '.join(f'{n} {t:.2f} s (exit {c})' for n, (t, c) in timings.items()))
    for name, (elapsed, code) in timings.items():
        assert code == 0, (name, results[name][2][-2000:])
        assert elapsed < STOP_BOUND_S, f'{name} took {elapsed:.2f} s to stop on {signal.Signals(sig).name}'
        assert 'Traceback' not in results[name][2]
    # a clean stop closes the recording: every segment has its metadata.yaml
    segments = sorted((tmp_path / 'rec').glob('segment_*'))
    assert segments and all((seg / 'metadata.yaml').exists() for seg in segments)


def test_kill_9_of_the_runner_stops_its_nodes(tmp_path):
    """kill -9 of `racket-impact live` alone: its nodes get SIGTERM (parent-death signal), stop
    cleanly and close the recording; none is left running on the domain."""
    rec_dir = tmp_path / 'rec'
    cli = subprocess.Popen([sys.executable, '-m', 'racket_impact_ros.cli', 'live', '--strokes', '10', '--rate-factor',
                            '1', '--quiet', '--no-plots', '--out', str(tmp_path / 'session'), '--record', str(rec_dir)],
                           cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           env=dict(os.environ, PYTHONUNBUFFERED='1'))
    collector = Collector({EVENTS_TOPIC: String})
    nodes = []
    try:
        assert collector.wait_for(lambda: collector.count(EVENTS_TOPIC) >= 1 or cli.poll() is not None,
                                  START_TIMEOUT_S + 60)
        nodes = _children(cli.pid)
        assert len(nodes) == 3 and cli.poll() is None
        cli.kill()
        cli.wait(10)
        killed = time.monotonic()
        alive = list(nodes)
        while alive and time.monotonic() - killed < 10.0:
            alive = [pid for pid in alive if Path(f'/proc/{pid}').exists()
                     and Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] != 'Z']
            time.sleep(0.05)
        stopped_s = time.monotonic() - killed
    finally:
        collector.close()
        for pid in nodes:                         # never leave one behind, even when the test fails
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
    assert not alive, f'nodes still running {stopped_s:.1f} s after the runner was killed: {alive}'
    print(f'\nrunner killed: its nodes stopped within {stopped_s:.2f} s')
    segments = sorted(rec_dir.glob('segment_*'))
    assert segments and all((seg / 'metadata.yaml').exists() for seg in segments)   # closed cleanly


def _parent_of(pid: int) -> int:
    """The parent process id of a live process (from /proc)."""
    return int((Path('/proc') / str(pid) / 'stat').read_text().rsplit(')', 1)[1].split()[1])


def _loads_rclpy(pid: int) -> bool:
    """Whether process ``pid`` has rclpy's extension module mapped."""
    return 'rclpy' in Path(f'/proc/{pid}/maps').read_text()


def test_kill_9_of_the_pipeline_child_loses_no_stroke():
    """kill -9 of impact_predictor's pipeline child before a session: the node carries on in its
    own process, reports every stroke once, and says so in its log and /diagnostics."""
    rig = PredictorRig()
    try:
        before = rig.diagnostics()['impact_predictor: processing']['values']
        assert before['pipeline_in_child_process'] == 'True'
        child, helper = int(before['pipeline_child_pid']), int(before['prediction_helper_pid'])
        assert _parent_of(child) == rig.node.proc.pid and _parent_of(helper) == rig.node.proc.pid
        os.kill(child, signal.SIGKILL)
        blocks, truth = F.segment(0)
        rig.play(F.Feed(F.encode_all(blocks), truth), rate_factor=2.0)
        events = rig.wait_events(len(truth), timeout=90.0)
        values = rig.fresh_diagnostics()['impact_predictor: processing']['values']
        assert rig.alive()
    finally:
        code, err = rig.close()
    one_each(events, truth)
    assert all(e['prediction'] is not None for e in events)
    assert values['pipeline_in_child_process'] == 'False' and 'ChildProcessError' in values['child_process_failure']
    assert values['pipeline_child_pid'] == '' and values['prediction_helper_pid'] == ''
    assert values['processing_errors'] == '0' and values['early_estimates_used'] == str(len(truth))
    assert code == 0 and 'no child process for the pipeline' in err, err


def test_a_paced_session_is_estimated_on_early_windows_in_the_child():
    """The node's default route, end to end: each impact's estimate is made on its early window,
    in the pipeline's child process, and the records are complete."""
    rig = PredictorRig()
    try:
        processes = rig.diagnostics()['impact_predictor: processing']['values']
        lean = {name: not _loads_rclpy(int(processes[f'{name}_pid'])) for name in ('pipeline_child', 'prediction_helper')}
        blocks, truth = F.segment(0)
        rig.play(F.Feed(F.encode_all(blocks), truth), rate_factor=2.0)
        events = rig.wait_events(len(truth), timeout=90.0)
        values = rig.fresh_diagnostics()['impact_predictor: processing']['values']
        node_has_rclpy = _loads_rclpy(rig.node.proc.pid)
    finally:
        code, err = rig.close()
    # the spawned processes did not import the node's module again (nodes.entry_points)
    assert node_has_rclpy and lean == {'pipeline_child': True, 'prediction_helper': True}
    one_each(events, truth)
    assert all(e['prediction'] is not None and e['estimate']['location_m'] is not None for e in events)
    assert values['pipeline_in_child_process'] == 'True' and values['child_process_failure'] == ''
    assert values['early_estimates_used'] == str(len(truth)) and values['early_estimate_errors'] == '0'
    assert code == 0, err


def _threads_scheduling(pid: int) -> set:
    """The scheduling policies and priorities of every thread of a live process."""
    return {scheduling_of(tid) for tid in process_thread_ids(pid)}


def _realtime_session(prefix=()):
    """impact_predictor at realtime_priority 10 (started under ``prefix``) through one segment:
    (its processing diagnostics before the session, the scheduling of every thread of the node,
    its pipeline child and its prediction helper, the events, exit code, stderr)."""
    rig = PredictorRig({'realtime_priority': 10}, prefix=prefix)
    try:
        values = rig.diagnostics()['impact_predictor: processing']['values']
        pids = [rig.node.proc.pid] + [int(values[f'{name}_pid']) for name in ('pipeline_child', 'prediction_helper')]
        policies = [_threads_scheduling(pid) for pid in pids]
        blocks, truth = F.segment(0)
        rig.play(F.Feed(F.encode_all(blocks), truth), rate_factor=2.0)
        events = rig.wait_events(len(truth), timeout=90.0)
    finally:
        code, err = rig.close()
    one_each(events, truth)
    assert all(e['prediction'] is not None for e in events)
    assert code == 0, err
    return values, policies, err


def test_realtime_priority_puts_the_node_and_its_children_under_fifo():
    """realtime_priority 10: every thread of the node, of its pipeline child and of the prediction
    helper runs SCHED_FIFO 10 (where this user may), /diagnostics says so, and a session is
    processed as usual."""
    values, policies, err = _realtime_session()
    if not may_use_fifo():
        assert policies == [{'SCHED_OTHER 0'}] * 3 and 'not applied' in err
        return
    assert policies == [{'SCHED_FIFO 10'}] * 3
    assert values['scheduling'] == values['pipeline_child_scheduling'] == 'SCHED_FIFO 10'
    assert values['realtime_priority_error'] == ''


def test_realtime_priority_without_the_right_warns_and_runs_normally():
    """The same node started without the right to real-time scheduling: a warning that says what is
    missing, normal scheduling everywhere, the reason in /diagnostics, and the session processed."""
    values, policies, err = _realtime_session(prefix=WITHOUT_RTPRIO)
    assert policies == [{'SCHED_OTHER 0'}] * 3
    assert values['scheduling'] == values['pipeline_child_scheduling'] == 'SCHED_OTHER 0'
    assert values['realtime_priority_error'] == 'PermissionError: Operation not permitted'
    assert 'WARN' in err and 'not applied' in err and 'rtprio' in err
