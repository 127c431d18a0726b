"""Real-time scheduling of a node's process (racket_impact_ros.realtime).

The policy is changed in a child interpreter, never in the test process: a
pytest worker left under SCHED_FIFO would change every later test's timing.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import threading

import pytest

from privileges import WITHOUT_RTPRIO, may_use_fifo
from racket_impact_ros.realtime import apply_realtime_priority, process_thread_ids, scheduling_of


def _threads_of_this_process() -> dict:
    return {tid: scheduling_of(tid) for tid in process_thread_ids()}


def test_priority_zero_changes_nothing():
    before = _threads_of_this_process()
    outcome = apply_realtime_priority(0)
    assert (outcome.requested, outcome.applied, outcome.threads) == (0, False, 0)
    assert _threads_of_this_process() == before
    assert 'normal scheduling' in outcome.describe()


@pytest.mark.parametrize('priority', [-1, 100])
def test_priority_outside_fifo_range_is_refused(priority):
    with pytest.raises(ValueError, match='outside 0-99'):
        apply_realtime_priority(priority)


def test_failure_part_way_puts_the_changed_threads_back():
    """The third thread refuses: the two already changed get their former policy back, in a fake setter
    that records instead of changing (so the test process stays as it is)."""
    stop = threading.Event()
    extra = [threading.Thread(target=stop.wait) for _ in range(3)]
    for t in extra:
        t.start()
    calls = []

    def setter(tid, policy, param):
        fifo_calls = sum(1 for _, p, _ in calls if p == os.SCHED_FIFO)
        if policy == os.SCHED_FIFO and fifo_calls == 2:
            raise PermissionError(1, 'Operation not permitted')
        calls.append((tid, policy, param.sched_priority))

    try:
        outcome = apply_realtime_priority(7, setter=setter)
    finally:
        stop.set()
        for t in extra:
            t.join()
    assert not outcome.applied and outcome.threads == 0
    assert 'PermissionError' in outcome.error and 'rtprio' in outcome.describe()
    first, second = calls[0][0], calls[1][0]
    assert calls[:2] == [(first, os.SCHED_FIFO, 7), (second, os.SCHED_FIFO, 7)]
    assert sorted(calls[2:]) == sorted([(first, os.SCHED_OTHER, 0), (second, os.SCHED_OTHER, 0)])


CHILD = textwrap.dedent('''
    import json, multiprocessing, os, sys, threading
    from racket_impact_ros.realtime import (apply_realtime_priority, process_thread_ids, restore_normal_scheduling,
                                            scheduling_of)

    def report(conn):
        conn.send({tid: scheduling_of(tid) for tid in process_thread_ids()})

    if __name__ == '__main__':
        stop = threading.Event()
        before = [threading.Thread(target=stop.wait) for _ in range(3)]
        for t in before:
            t.start()
        outcome = apply_realtime_priority(int(sys.argv[1]))
        later = threading.Thread(target=stop.wait)
        later.start()
        threads = {tid: scheduling_of(tid) for tid in process_thread_ids()}
        parent, child = multiprocessing.get_context('spawn').Pipe()
        proc = multiprocessing.get_context('spawn').Process(target=report, args=(child,))
        proc.start()
        spawned = parent.recv()
        proc.join()
        restore_normal_scheduling()
        restored = {tid: scheduling_of(tid) for tid in process_thread_ids()}
        stop.set()
        print(json.dumps({'applied': outcome.applied, 'threads_changed': outcome.threads, 'error': outcome.error,
                          'threads': threads, 'spawned': spawned, 'restored': restored}))
''')


def _run_child(tmp_path, prefix=()) -> dict:
    script = tmp_path / 'fifo_child.py'     # a file, not -c: 'spawn' re-imports the main module
    script.write_text(CHILD)
    proc = subprocess.run([*prefix, sys.executable, str(script), '12'], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_every_thread_and_later_threads_and_spawned_children_are_fifo(tmp_path):
    """In a child interpreter with four threads: all of them, a thread started afterwards and a 'spawn'
    child process run SCHED_FIFO at the priority (where this user may use SCHED_FIFO at all)."""
    out = _run_child(tmp_path)
    if not may_use_fifo():
        assert not out['applied'] and 'PermissionError' in out['error']
        return
    assert out['applied'] and out['threads_changed'] >= 4 and out['error'] == ''
    assert len(out['threads']) >= 5
    assert set(out['threads'].values()) == {'SCHED_FIFO 12'}
    assert set(out['spawned'].values()) == {'SCHED_FIFO 12'}
    assert set(out['restored'].values()) == {'SCHED_OTHER 0'}     # restore_normal_scheduling undoes it


def test_without_the_right_nothing_changes_and_the_outcome_says_why(tmp_path):
    out = _run_child(tmp_path, WITHOUT_RTPRIO)
    assert not out['applied'] and out['threads_changed'] == 0
    assert out['error'] == 'PermissionError: Operation not permitted'
    assert set(out['threads'].values()) == {'SCHED_OTHER 0'}
    assert set(out['spawned'].values()) == {'SCHED_OTHER 0'}
