"""The pipeline in a child process (the live node's default): same results as in the
calling process, and a child that dies or never starts costs no impact."""
import os
import signal

import numpy as np
import pytest

from event_helpers import untimed
from racket_impact_ros.pipeline import ImpactPipeline, TruthIndex
from racket_impact_ros import jsonutil
from racket_impact_ros.pipeline_process import ChildStages, EarlyHandle, PipelineProcess
from racket_impact_ros.signal.detect import stream_blocks
from racket_impact_ros.sim.session import SessionPlan, simulate_session


@pytest.fixture(scope='module')
def pipeline():
    return ImpactPipeline(early_windows=True)


@pytest.fixture(scope='module')
def windows(pipeline):
    """(early windows, whole windows, truth index) of a short simulated session, live route."""
    session = simulate_session(SessionPlan.from_preset('default_lab', n_strokes=2, seed=31))
    detector = pipeline.new_detector()
    early, whole = [], []
    for block in stream_blocks(session.streams, 0.01):
        detector.push(block)
        whole += detector.poll()
        early += detector.take_early()
    whole += detector.flush()
    assert len(early) == len(whole) == 2
    return early, whole, TruthIndex(session.truth)


@pytest.fixture()
def child(pipeline):
    stages = PipelineProcess(pipeline)
    yield stages
    stages.close()


def test_the_child_gives_the_records_of_the_calling_process(capfd, child, pipeline, windows):
    """... with the estimate stage's predictions made in the prediction helper process."""
    assert child.in_child and child.failed is None
    assert child.helper_pid is not None and _alive(child.helper_pid)
    early, whole, truth = windows
    for e, w in zip(early, whole):
        remote = child.process(w, truth.match(w.onset_ns), child.estimate_window(e))
        local = pipeline.process(w, truth.match(w.onset_ns), pipeline.estimate_window(e))
        assert untimed(remote.event) == untimed(local.event)
        assert remote.event['prediction_at_truth'] is not None
        for sensor, wave in remote.waveforms.items():
            np.testing.assert_array_equal(wave['predicted'], local.waveforms[sensor]['predicted'])
            np.testing.assert_array_equal(wave['measured'], local.waveforms[sensor]['measured'])
    assert child.in_child
    assert 'prediction helper unavailable' not in capfd.readouterr().err
    # the predictions run there: the helper's CPU time grows with the child's estimates
    before = _cpu_ticks(child.helper_pid)
    for _ in range(5):
        for e in early:
            child.estimate_window(e)
    assert _cpu_ticks(child.helper_pid) > before


def test_the_child_keeps_its_estimate_stages_and_encodes_the_records(pipeline, windows, monkeypatch):
    """The child's stages (in this process): estimate_window keeps the estimate and hands out a
    handle; process with it does not estimate again; with a handle it no longer keeps (beyond
    its limit) it estimates the window itself; the record comes encoded, as the node would."""
    early, whole, truth = windows
    stages = ChildStages(pipeline, limit=1)
    estimated = []
    real_stage = pipeline._estimate_stage
    monkeypatch.setattr(pipeline, '_estimate_stage', lambda *a, **k: estimated.append(1) or real_stage(*a, **k))
    first = stages.estimate_window(early[0], truth.match(early[0].onset_ns))
    assert isinstance(first, EarlyHandle) and len(estimated) == 1
    result = stages.process(whole[0], truth.match(whole[0].onset_ns), first)
    assert len(estimated) == 1
    assert untimed(result.event) == untimed(pipeline.process(whole[0], truth.match(whole[0].onset_ns),
                                                             pipeline.estimate_window(early[0])).event)
    assert result.event_json() == jsonutil.dumps(result.event)
    estimated.clear()
    dropped = stages.estimate_window(early[0])
    stages.estimate_window(early[1])      # the limit (1) drops the first
    stages.process(whole[0], None, dropped)
    assert len(estimated) == 3


def test_the_child_outlives_a_ctrl_c_sent_to_the_process_group(child, windows):
    """SIGINT (a terminal's Ctrl-C reaches the whole group) is for the node, which then
    still needs its child to finish the pending impacts."""
    import time
    early, _, _ = windows
    pids = [child.pid]
    for pid in pids:
        os.kill(pid, signal.SIGINT)
    time.sleep(1.0)   # let the child handle it before the next call
    assert pids and all(_alive(pid) for pid in pids)
    assert isinstance(child.estimate_window(early[0]), EarlyHandle)
    assert child.in_child and child.failed is None


def test_a_killed_child_falls_back_to_the_calling_process(child, pipeline, windows):
    """... and the estimate the dead child kept is not missed: the window is estimated here."""
    early, whole, _ = windows
    handle = child.estimate_window(early[0])
    helper = child.helper_pid
    os.kill(child.pid, signal.SIGKILL)
    result = child.process(whole[0], None, handle)
    assert not child.in_child and 'ChildProcessError' in child.failed and child.pid is None
    assert not _alive(helper) and child.helper_pid is None    # it ended with the child
    assert untimed(result.event) == untimed(pipeline.process(whole[0]).event)
    assert child.estimate_window(early[1]).estimate.ok      # and so on, in this process


def test_a_child_that_does_not_start_in_time_leaves_the_work_here(pipeline, windows):
    stages = PipelineProcess(pipeline, start_timeout_s=1e-4)
    try:
        assert not stages.in_child and 'TimeoutError' in stages.failed
        _, whole, _ = windows
        assert stages.process(whole[1]).event['estimate']['location_m'] is not None
    finally:
        stages.close()


def test_the_child_ends_when_its_parent_is_killed(tmp_path):
    """A node killed with SIGKILL must not leave its pipeline process behind."""
    import subprocess
    import sys
    import time
    script = tmp_path / 'parent.py'
    script.write_text(
        'import time\n'
        'from racket_impact_ros.pipeline import ImpactPipeline\n'
        'from racket_impact_ros.pipeline_process import PipelineProcess\n'
        'if __name__ == "__main__":\n'
        '    stages = PipelineProcess(ImpactPipeline())\n'
        '    assert stages.in_child, stages.failed\n'
        '    print(stages.pid, stages.helper_pid, flush=True)\n'
        '    time.sleep(600)\n')
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        child_pid, helper_pid = (int(pid) for pid in parent.stdout.readline().split()[:2])
        assert _alive(child_pid) and _alive(helper_pid)
        parent.kill()
        parent.wait(10)
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and (_alive(child_pid) or _alive(helper_pid)):
            time.sleep(0.1)
        assert not _alive(child_pid) and not _alive(helper_pid)
    finally:
        parent.kill()


def _alive(pid: int) -> bool:
    """Running (not gone and not a zombie)."""
    try:
        with open(f'/proc/{pid}/stat') as stat:
            return stat.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except OSError:
        return False


def _cpu_ticks(pid: int) -> int:
    """User + system CPU time of ``pid`` in clock ticks."""
    with open(f'/proc/{pid}/stat') as stat:
        fields = stat.read().rsplit(')', 1)[1].split()
    return int(fields[11]) + int(fields[12])
