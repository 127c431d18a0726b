"""Processing of detected impact windows off the executor thread (live node).

The impact node's subscription callbacks only decode, buffer and detect.
Each detected window goes to a :class:`WindowWorker`, whose own thread holds
it briefly for its ground-truth record when a truth publisher exists, runs
``ImpactPipeline.process`` on it and hands the result to a publish callback.
The inverse fit (10-20 ms per impact) therefore never holds the executor:
input keeps being taken while an impact is processed (the GIL is switched
every few ms between the two threads). Windows are processed strictly in
the order they were detected, so event ids come out in order.

Early windows (the detector's first ``early_post_s`` after an onset) go in
through :meth:`WindowWorker.submit_early`: the worker runs ``prepare`` on
them (the pipeline's estimate stage) as soon as they arrive, while the rest
of the window is still being recorded, and hands the result to ``process``
with the impact's whole window (matched on the onset), so that after the
window closes only the short final stage is left. ROS-free.
"""
from __future__ import annotations

import queue
import threading
import time
from collections import OrderedDict, deque
from typing import Any, Callable, Deque, Iterable, Optional, Tuple

import numpy as np

from racket_impact_ros.pipeline import ImpactResult, TruthIndex
from racket_impact_ros.signal.detect import EarlyWindow, ImpactWindow

_WAKE = object()   # queue item: a truth record arrived, look at the held windows again
_STOP = object()   # queue item: process what is left without waiting, then end
#: early results kept for their whole windows (oldest dropped beyond this)
PREPARED_LIMIT = 64


def truth_expected(use_truth: bool, truth_publishers: int, since_first_input_s: Optional[float],
                   settle_s: float) -> bool:
    """Whether windows should be held for their truth records (``WindowWorker.expect_truth``).

    True when truth is used and a truth publisher is known, and also while the input
    is younger than ``settle_s`` (s; None: no input yet): a stream's sensor data can
    reach the node before discovery lists the same stream's truth publisher, so the
    first impacts of a replay on a busy machine would otherwise go out without
    their truth. Without any truth publisher, an impact in that first interval
    waits at most the worker's truth_wait_s.
    """
    if not use_truth:
        return False
    return truth_publishers > 0 or since_first_input_s is None or since_first_input_s < settle_s


class WindowWorker:
    """One thread that turns detected windows into published results.

    process(window, truth) -> ImpactResult (the pipeline); publish(result)
    sends it; on_error(exc) is told about a window whose processing raised
    (the window is dropped, the worker goes on). truth_wait_s (s): longest
    hold of a window for its truth record while ``expect_truth`` is set.
    prepare(early_window[, truth]) -> any: work done on an early window (with its truth
    record when that has arrived by then, as the pipeline's estimate stage takes it); its result
    is passed as process(window, truth, prepared) for the whole window of
    the same onset (None: nothing prepared; a failing prepare is counted in
    ``prepare_errors``; either way the whole window is processed without it).
    """

    def __init__(self, process: Callable[..., ImpactResult],
                 publish: Callable[[ImpactResult], None], truth_wait_s: float,
                 on_error: Callable[[BaseException], None] = lambda exc: None, history: int = 1000,
                 prepare: Optional[Callable[[EarlyWindow], Any]] = None):
        self._process = process
        self._publish = publish
        self._on_error = on_error
        self._prepare = prepare
        self._prepared: 'OrderedDict[int, Any]' = OrderedDict()
        self.prepare_errors = 0
        self.prepared_used = 0
        self.truth_wait_s = float(truth_wait_s)
        self.expect_truth = False
        self._truth = TruthIndex()
        self._truth_lock = threading.Lock()
        self._queue: 'queue.SimpleQueue' = queue.SimpleQueue()
        self._held: Deque[Tuple[float, ImpactWindow]] = deque()
        self._outstanding = 0                 # submitted, not yet published or dropped
        self._count_lock = threading.Lock()
        self.errors = 0
        #: (submit-to-publish delay (s), process() time (s), the record's processing_time_s and
        #: processing_cpu_s (s; NaN without)) of the last ``history`` windows
        self.timings: Deque[Tuple[float, float, float, float]] = deque(maxlen=history)
        self._thread = threading.Thread(target=self._run, name='impact_window_worker', daemon=True)
        self._thread.start()

    @property
    def truth_rejected(self) -> int:
        """Truth records refused as incomplete."""
        return self._truth.rejected

    @property
    def outstanding(self) -> int:
        """Windows submitted and not yet published (queued, held for truth or being processed)."""
        with self._count_lock:
            return self._outstanding

    def add_truth(self, record: dict) -> bool:
        """Remember a truth record (False when incomplete) and re-examine the held windows."""
        with self._truth_lock:
            ok = self._truth.add(record)
        if ok:
            self._queue.put(_WAKE)
        return ok

    def submit(self, windows: Iterable[ImpactWindow]) -> None:
        """Queue detected windows (called from the executor thread)."""
        for window in windows:
            with self._count_lock:
                self._outstanding += 1
            self._queue.put((time.monotonic(), window))

    def submit_early(self, windows: Iterable[EarlyWindow]) -> None:
        """Queue early windows for ``prepare`` (called from the executor thread; ignored without one)."""
        if self._prepare is None:
            return
        for window in windows:
            self._queue.put(window)

    def close(self, timeout_s: float = 30.0) -> bool:
        """Process everything still queued or held without waiting for truth; True when done in time."""
        self._queue.put(_STOP)
        self._thread.join(timeout=timeout_s)
        return not self._thread.is_alive()

    def timing_stats(self) -> dict:
        """Median and p99 (s) of the submit-to-publish delay and of process() over the history,
        the longest delay, and the medians of the records' own processing_time_s and
        processing_cpu_s (both stages: wall time, and CPU time of the thread that ran them;
        NaN where a record lacks them). A wall time well above the CPU time means the
        stages waited for a core (or the prediction helper), not that they computed long."""
        with self._count_lock:
            values = np.asarray(self.timings, dtype=float)
        if not len(values):
            return {'delay_median_s': None, 'delay_p99_s': None, 'delay_max_s': None, 'process_median_s': None,
                    'process_p99_s': None, 'stages_wall_median_s': None, 'stages_cpu_median_s': None}
        med, p99 = np.median(values, axis=0), np.percentile(values, 99, axis=0)
        return {'delay_median_s': float(med[0]), 'delay_p99_s': float(p99[0]), 'delay_max_s': float(values[:, 0].max()),
                'process_median_s': float(med[1]), 'process_p99_s': float(p99[1]),
                'stages_wall_median_s': float(med[2]), 'stages_cpu_median_s': float(med[3])}

    def _run(self) -> None:
        stopping = False
        while True:
            item = self._next_item(stopping)
            if item is _STOP:
                stopping = True
            elif isinstance(item, EarlyWindow):
                self._run_prepare(item)
            elif item is not None and item is not _WAKE:
                self._held.append(item)
            self._drain(force=stopping)
            if stopping and not self._held:
                return

    def _next_item(self, stopping: bool):
        if stopping:
            try:
                return self._queue.get_nowait()
            except queue.Empty:
                return None
        # while a window is held for its truth, look again at least every 10 ms (its wait may run out)
        try:
            return self._queue.get(timeout=0.01 if self._held else 0.5)
        except queue.Empty:
            return None

    def _drain(self, force: bool) -> None:
        """Process held windows in order; stop at the first that still waits for its truth."""
        while self._held:
            submitted, window = self._held[0]
            with self._truth_lock:
                truth = self._truth.match_window(window)
            waiting = time.monotonic() - submitted < self.truth_wait_s
            if truth is None and self.expect_truth and waiting and not force:
                return
            self._held.popleft()
            self._handle(submitted, window, truth)

    def _run_prepare(self, window: EarlyWindow) -> None:
        with self._truth_lock:
            truth = self._truth.match_window(window)
        try:
            prepared = self._prepare(window) if truth is None else self._prepare(window, truth)
        except Exception:  # noqa: BLE001 - the whole window is processed without it
            self.prepare_errors += 1
            return
        if prepared is None:   # nothing to prepare from this early window (e.g. a slow sensor)
            return
        self._prepared[window.onset_ns] = prepared
        while len(self._prepared) > PREPARED_LIMIT:
            self._prepared.popitem(last=False)

    def _handle(self, submitted: float, window: ImpactWindow, truth: Optional[dict]) -> None:
        started = time.perf_counter()
        prepared = self._prepared.pop(window.onset_ns, None)
        try:
            if prepared is None:
                result = self._process(window, truth)
            else:
                self.prepared_used += 1
                result = self._process(window, truth, prepared)
            processed = time.perf_counter() - started
            self._publish(result)
            event = getattr(result, 'event', None) or {}
            stages = [np.nan if event.get(key) is None else float(event[key])
                      for key in ('processing_time_s', 'processing_cpu_s')]
            with self._count_lock:
                self.timings.append((time.monotonic() - submitted, processed, *stages))
        except Exception as exc:  # noqa: BLE001 - one bad window must not end the live session
            self.errors += 1
            self._on_error(exc)
        finally:
            with self._count_lock:
                self._outstanding -= 1

