"""The impact node's worker thread (ROS-free): order, truth hold, errors, close, and that
the submitting thread is not held while a window is processed."""
import threading
import time
from types import SimpleNamespace

from racket_impact_ros.window_worker import WindowWorker, truth_expected

TRUTH = {'impact_time_ns': 0, 'location_from_grip_end_m': 0.55, 'relative_speed_mps': 30.0,
         'ball_speed_in_mps': 20.0, 'racket_speed_mps': 10.0}


def window(onset_ns):
    return SimpleNamespace(onset_ns=onset_ns)


class Recorder:
    def __init__(self, fail_on=()):
        self.fail_on = set(fail_on)
        self.published, self.errors = [], []

    def process(self, win, truth):
        if win.onset_ns in self.fail_on:
            raise ValueError('bad window')
        return (win.onset_ns, truth)

    def publish(self, result):
        self.published.append(result)


def wait_until(predicate, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not predicate():
        time.sleep(0.005)
    return predicate()


def test_windows_published_in_order_and_submit_does_not_wait_for_processing():
    rec = Recorder()
    release = threading.Event()
    entered = threading.Event()

    def blocking(win, truth):
        entered.set()
        release.wait(10.0)
        return rec.process(win, truth)

    worker = WindowWorker(blocking, rec.publish, truth_wait_s=1.0)
    worker.submit([window(i * 10**9) for i in range(5)])   # returns although processing cannot finish
    assert entered.wait(5.0) and rec.published == [] and worker.outstanding == 5
    release.set()
    assert wait_until(lambda: len(rec.published) == 5)
    assert [onset for onset, _ in rec.published] == [i * 10**9 for i in range(5)]
    assert worker.outstanding == 0
    stats = worker.timing_stats()
    assert stats['delay_max_s'] >= stats['delay_p99_s'] >= stats['process_median_s'] > 0
    assert worker.close()


def test_window_held_for_its_truth_then_released_by_the_record():
    rec = Recorder()
    worker = WindowWorker(rec.process, rec.publish, truth_wait_s=5.0)
    worker.expect_truth = True
    worker.submit([window(0)])
    time.sleep(0.2)
    assert rec.published == [] and worker.outstanding == 1     # held: a truth publisher exists
    assert worker.add_truth(TRUTH)
    assert wait_until(lambda: len(rec.published) == 1, timeout=1.0)
    assert rec.published[0][1] == TRUTH
    worker.close()


def test_truth_wait_runs_out_and_without_truth_publisher_nothing_waits():
    rec = Recorder()
    worker = WindowWorker(rec.process, rec.publish, truth_wait_s=0.2)
    worker.expect_truth = True
    worker.submit([window(0)])
    assert wait_until(lambda: len(rec.published) == 1, timeout=5.0)
    assert rec.published[0][1] is None
    worker.close()
    patient = WindowWorker(rec.process, rec.publish, truth_wait_s=60.0)
    patient.expect_truth = False          # no truth publisher: the 60 s hold does not apply
    patient.submit([window(10**10)])
    assert wait_until(lambda: len(rec.published) == 2, timeout=20.0)
    patient.close()


def test_truth_expected_while_the_input_is_young_or_a_truth_publisher_is_known():
    # a replay's sensor data can arrive before discovery lists its truth publisher
    assert truth_expected(True, 0, None, 2.0)            # no input yet
    assert truth_expected(True, 0, 0.3, 2.0)             # the stream just began
    assert not truth_expected(True, 0, 2.5, 2.0)         # settled, and no truth publisher
    assert truth_expected(True, 1, 100.0, 2.0)
    assert not truth_expected(False, 1, 0.3, 2.0)        # use_truth off
    assert not truth_expected(True, 0, 0.0, 0.0)         # truth_wait_s 0: never hold


def test_a_failing_window_is_counted_and_the_next_is_still_published():
    rec = Recorder(fail_on={1})
    worker = WindowWorker(rec.process, rec.publish, truth_wait_s=0.0, on_error=rec.errors.append)
    worker.submit([window(1), window(2)])
    assert wait_until(lambda: len(rec.published) == 1)
    assert worker.errors == 1 and isinstance(rec.errors[0], ValueError)
    assert wait_until(lambda: worker.outstanding == 0)
    worker.close()


def test_close_processes_held_windows_without_waiting_for_truth():
    rec = Recorder()
    worker = WindowWorker(rec.process, rec.publish, truth_wait_s=10.0)
    worker.expect_truth = True
    worker.submit([window(0), window(10**10)])
    assert worker.close(timeout_s=5.0)          # done although the 10 s truth hold has not run out
    assert [onset for onset, _ in rec.published] == [0, 10**10]


def test_incomplete_truth_refused():
    worker = WindowWorker(lambda w, t: None, lambda r: None, truth_wait_s=0.0)
    assert not worker.add_truth({'impact_time_ns': 0})
    assert worker.truth_rejected == 1
    worker.close()


def test_early_windows_are_prepared_and_handed_to_their_whole_window():
    published = []
    prepared_for = []

    def prepare(early):
        prepared_for.append(early.onset_ns)
        if early.onset_ns == 2:
            raise ValueError('bad early window')
        if early.onset_ns == 3:
            return None     # nothing to prepare (e.g. a sensor too slow for the early window)
        return f'prepared {early.onset_ns}'

    def process(win, truth, prepared=None):
        return (win.onset_ns, prepared)

    from racket_impact_ros.signal.detect import EarlyWindow
    worker = WindowWorker(process, published.append, truth_wait_s=0.0, prepare=prepare)
    worker.submit_early([EarlyWindow(1, {}), EarlyWindow(2, {}), EarlyWindow(3, {})])
    worker.submit([window(1), window(2), window(3), window(4)])
    assert wait_until(lambda: len(published) == 4)
    assert worker.close()
    assert prepared_for == [1, 2, 3]
    # onset 1 reuses its early result; 2's prepare failed, 3's prepared nothing and 4 had none:
    # processed without
    assert published == [(1, 'prepared 1'), (2, None), (3, None), (4, None)]
    assert worker.prepared_used == 1 and worker.prepare_errors == 1


def test_an_early_window_is_prepared_with_its_truth_when_that_came_first():
    seen = []

    def prepare(early, *truth):
        seen.append((early.onset_ns, truth))
        return 'prepared'

    from racket_impact_ros.signal.detect import EarlyWindow
    worker = WindowWorker(lambda win, truth, prepared=None: (win.onset_ns, truth, prepared), lambda r: None,
                          truth_wait_s=0.0, prepare=prepare)
    assert worker.add_truth(TRUTH)                        # impact_time_ns 0
    worker.submit_early([EarlyWindow(0, {}), EarlyWindow(10**10, {})])
    assert wait_until(lambda: len(seen) == 2)
    assert worker.close()
    assert seen == [(0, (TRUTH,)), (10**10, ())]          # no truth for the second: prepared without


def test_early_windows_are_ignored_without_a_prepare_step():
    rec = Recorder()
    from racket_impact_ros.signal.detect import EarlyWindow
    worker = WindowWorker(rec.process, rec.publish, truth_wait_s=0.0)
    worker.submit_early([EarlyWindow(1, {})])
    worker.submit([window(1)])
    assert wait_until(lambda: len(rec.published) == 1)
    assert worker.close()
    assert rec.published == [(1, None)] and worker.prepared_used == 0


def test_timing_stats_carry_the_records_own_stage_times():
    """The node's diagnostics report the median wall and CPU time of both stages from the
    records themselves (processing_time_s, processing_cpu_s)."""
    times = [(0.030, 0.012), (0.050, 0.020), (0.040, 0.016)]
    records = iter(SimpleNamespace(event={'processing_time_s': w, 'processing_cpu_s': c}) for w, c in times)
    published = []
    worker = WindowWorker(lambda win, truth: next(records), published.append, truth_wait_s=1.0)
    worker.submit([window(i * 10**9) for i in range(3)])
    assert wait_until(lambda: len(published) == 3)
    stats = worker.timing_stats()
    assert stats['stages_wall_median_s'] == 0.040 and stats['stages_cpu_median_s'] == 0.016
    assert worker.close()
