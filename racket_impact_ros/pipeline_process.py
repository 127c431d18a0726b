"""The impact pipeline in a child process, for the live node.

The impact node's executor thread decodes and detects 3 x 20 kHz streams;
a fit run in a thread of the same process shares its interpreter lock, and
in-node measurements showed the estimate stage taking 36-226 ms of wall
time there (25-112 ms of its thread's CPU) against 19 ms CPU alone.
:class:`PipelineProcess` runs the two pipeline stages (:meth:`ImpactPipeline.estimate_window` and
:meth:`ImpactPipeline.process`) in one child process instead (started with
'spawn': the node's DDS threads are not forked), which has its own
interpreter and can run on another core. Windows and results cross as
pickles (about 0.1 MB per impact).

If the child cannot be started or dies, every later call runs in the
calling process on the ``fallback`` pipeline (the node's own), so an impact
is never lost to it; ``failed`` says why. The child ends itself within
``PARENT_POLL_S`` when its parent is gone (a node killed with SIGKILL
leaves no orphan behind). ROS-free.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Optional

from racket_impact_ros.blas_threads import default_single_thread
from racket_impact_ros.pipeline import ImpactPipeline, ImpactResult, PresetNames, WindowEstimate
from racket_impact_ros.signal.detect import DetectorConfig

#: The child process's pipeline (set once by ``_start`` in the child; never used in the parent).
_CHILD_PIPELINE: Optional[ImpactPipeline] = None
#: How often (s) the child checks that its parent still exists.
PARENT_POLL_S = 0.5


def _exit_with_parent(parent_pid: int) -> None:
    """Child thread: end the process once it has been re-parented (its parent died)."""
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(0)


def _start(presets: PresetNames, detector_config: DetectorConfig, support: str) -> None:
    """Child initializer: one BLAS thread, then the pipeline (the surrogate comes from the disk cache).

    Ctrl-C in a terminal reaches the whole process group: the child ignores SIGINT and is
    stopped by its parent's shutdown (which first finishes the impacts still pending)."""
    global _CHILD_PIPELINE
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), name='exit_with_parent', daemon=True).start()
    default_single_thread()
    _CHILD_PIPELINE = ImpactPipeline(presets, detector_config, support=support)


def _estimate_window(window) -> WindowEstimate:
    return _CHILD_PIPELINE.estimate_window(window)


def _process(window, truth, early) -> ImpactResult:
    return _CHILD_PIPELINE.process(window, truth, early)


def _ready() -> bool:
    return _CHILD_PIPELINE is not None


class PipelineProcess:
    """``estimate_window`` and ``process`` of an ImpactPipeline, run in a child process.

    fallback: the caller's own pipeline; the child builds one with its presets, detector
    configuration (early windows included) and support, and the caller's is used when the
    child is unavailable.
    start_timeout_s (s): longest wait for the child to build its pipeline.
    on_failure(reason): told once when the child is given up (at start or later).
    """

    def __init__(self, fallback: ImpactPipeline, start_timeout_s: float = 120.0,
                 on_failure: Callable[[str], None] = lambda reason: None):
        self.fallback = fallback
        self.failed: Optional[str] = None
        self._on_failure = on_failure
        self._pool: Optional[ProcessPoolExecutor] = None
        try:
            self._pool = ProcessPoolExecutor(
                max_workers=1, mp_context=multiprocessing.get_context('spawn'), initializer=_start,
                initargs=(fallback.presets, fallback.detector_config, fallback.support))
            if not self._pool.submit(_ready).result(timeout=start_timeout_s):
                raise RuntimeError('the child built no pipeline')
        except Exception as exc:  # noqa: BLE001 - no child: run in this process
            self._give_up(exc)

    @property
    def in_child(self) -> bool:
        """Whether calls currently run in the child process."""
        return self._pool is not None

    def estimate_window(self, window) -> WindowEstimate:
        """:meth:`ImpactPipeline.estimate_window`, in the child."""
        return self._call(_estimate_window, self.fallback.estimate_window, window)

    def process(self, window, truth: Optional[dict] = None, early: Optional[WindowEstimate] = None) -> ImpactResult:
        """:meth:`ImpactPipeline.process`, in the child."""
        return self._call(_process, self.fallback.process, window, truth, early)

    def close(self) -> None:
        """Stop the child (waits for the call in progress)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def _call(self, remote, local, *args):
        if self._pool is not None:
            try:
                return self._pool.submit(remote, *args).result()
            except BrokenProcessPool as exc:
                self._give_up(exc)
        return local(*args)

    def _give_up(self, exc: BaseException) -> None:
        self.failed = f'{type(exc).__name__}: {exc}'
        if self._pool is not None:
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
        self._on_failure(self.failed)
