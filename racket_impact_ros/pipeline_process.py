"""The impact pipeline in a child process, for the live node.

The impact node's executor thread decodes and detects 3 x 20 kHz streams;
a fit run in a thread of the same process shares its interpreter lock, and
in-node measurements showed the estimate stage taking 36-226 ms of wall
time there (25-112 ms of its thread's CPU) against 19 ms CPU alone.
:class:`PipelineProcess` runs the two pipeline stages (:meth:`ImpactPipeline.estimate_window` and
:meth:`ImpactPipeline.process`) in one child process instead (started with
'spawn': the node's DDS threads are not forked), which has its own
interpreter and can run on another core. The child keeps each estimate stage's
result and hands the parent only its :class:`EarlyHandle`, and it encodes each
event as JSON itself (:class:`ChildStages`), so the node's interpreter, busy
with the streams, neither pickles the estimate back and forth nor encodes the
record. Windows and results cross a
``multiprocessing`` pipe as pickles (about 0.1 MB per impact), sent and
received by the calling thread itself: a ``ProcessPoolExecutor`` hands each
call and each result through helper threads of the calling process, and
every hand-over waits for the interpreter lock, which the executor's decode
loop holds most of the time (measured with a busy thread in the caller: 23 ms
of overhead per call with the pool, 17 ms with the pipe, 4 ms with the pipe
and the node's 1 ms switch interval).

If the child cannot be started or dies, every later call runs in the
calling process on the ``fallback`` pipeline (the node's own), so an impact
is never lost to it; ``failed`` says why. The child ends itself when its
parent is gone (end of file or a broken pipe: the parent holds the only other
end), so a node killed with SIGKILL leaves no orphan behind. The child
inherits the node's environment, one BLAS thread included
(``racket_impact_ros.blas_threads``). ROS-free.
"""
from __future__ import annotations

import multiprocessing
import signal
import sys
import threading
from collections import OrderedDict
from dataclasses import dataclass
from multiprocessing.reduction import ForkingPickler
from typing import Callable, Optional, Union

from racket_impact_ros import jsonutil
from racket_impact_ros.gc_freeze import freeze_startup_objects
from racket_impact_ros.pipeline import ImpactPipeline, ImpactResult, PresetNames, WindowEstimate
from racket_impact_ros.prediction_helper import PredictionHelper, start_helper_process
from racket_impact_ros.process_stop import stop_over_pipe
from racket_impact_ros.signal.detect import DetectorConfig, EarlyWindow, ImpactWindow
from racket_impact_ros.window_worker import PREPARED_LIMIT

#: Longest wait (s) for the child to end at ``close`` before it is terminated.
CLOSE_TIMEOUT_S = 30.0
#: Longest wait (s) for the prediction helper to end once the child has.
HELPER_END_TIMEOUT_S = 5.0


def _encoded(reply) -> bytes:
    """``reply`` pickled as ``Connection.send`` would; one that cannot be pickled (its result or
    exception) becomes an error naming why."""
    try:
        return ForkingPickler.dumps(reply)
    except Exception as exc:  # noqa: BLE001 - any pickling failure
        return ForkingPickler.dumps(('error', RuntimeError(f'{type(exc).__name__}: {exc}')))


@dataclass(frozen=True)
class PipelineRecipe:
    """What an ImpactPipeline is built from (its constructor's arguments), sent to the child."""

    presets: PresetNames
    detector_config: Optional[DetectorConfig] = None
    support: str = 'free'
    early_windows: bool = False

    @classmethod
    def of(cls, pipeline: ImpactPipeline) -> 'PipelineRecipe':
        """The recipe of a built pipeline (its detector configuration as derived)."""
        return cls(pipeline.presets, pipeline.detector_config, pipeline.support)

    def build(self) -> ImpactPipeline:
        """The pipeline."""
        return ImpactPipeline(self.presets, self.detector_config, support=self.support,
                              early_windows=self.early_windows)


@dataclass(frozen=True)
class EarlyHandle:
    """What the parent gets for an estimate stage run in the child: the child keeps the
    WindowEstimate itself (its samples and results), so it crosses the pipe neither to the
    parent nor back with the impact's whole window; ``key`` names it there."""

    key: int


class ChildStages:
    """The two stages as the child serves them: ``estimate_window`` keeps its result (at most
    ``limit``, the oldest dropped) and returns an EarlyHandle; ``process`` takes the handle in
    its place (one no longer kept counts as none: the whole window is then estimated) and
    returns the result with its event already encoded as JSON."""

    def __init__(self, pipeline: ImpactPipeline, limit: int = PREPARED_LIMIT):
        self.pipeline = pipeline
        self._limit = int(limit)
        self._kept: 'OrderedDict[int, WindowEstimate]' = OrderedDict()
        self._next_key = 0

    def estimate_window(self, window: Union[ImpactWindow, EarlyWindow],
                        truth: Optional[dict] = None) -> Optional[EarlyHandle]:
        """:meth:`ImpactPipeline.estimate_window`, kept here; None when it gives none."""
        early = self.pipeline.estimate_window(window, truth)
        if early is None:
            return None
        self._next_key += 1
        self._kept[self._next_key] = early
        while len(self._kept) > self._limit:
            self._kept.popitem(last=False)
        return EarlyHandle(self._next_key)

    def process(self, window: ImpactWindow, truth: Optional[dict] = None,
                early: Optional[EarlyHandle] = None) -> ImpactResult:
        """:meth:`ImpactPipeline.process` with the kept estimate stage of ``early``."""
        kept = self._kept.pop(early.key, None) if isinstance(early, EarlyHandle) else None
        result = self.pipeline.process(window, truth, kept)
        result.encoded_event = jsonutil.dumps(result.event)
        return result


def _child_main(conn, recipe: PipelineRecipe, helper_conn=None) -> None:
    """The child: the pipeline (the surrogate comes from the disk cache) with the prediction
    helper process at the other end of ``helper_conn`` (``prediction_helper``: the estimate
    stage's predictions overlap the estimator's consistency refits; None: none), run once on a
    synthetic impact
    (``ImpactPipeline.warm_up``), 'ready', then one reply per request until the pipe closes
    (the parent is gone) or a None request arrives.

    The objects alive once the pipeline is built are frozen out of the garbage collector's
    passes (``racket_impact_ros.gc_freeze``: a full pass would otherwise cost ~21 ms inside
    an impact's estimate now and then).

    Ctrl-C in a terminal reaches the whole process group: the child ignores SIGINT and is
    stopped by its parent's shutdown (which first finishes the impacts still pending)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    helper = PredictionHelper(helper_conn, on_failure=_report_helper_failure)
    pipeline = recipe.build()   # while the helper starts
    pipeline.prediction_helper = helper if helper.wait_ready() else None
    try:
        pipeline.warm_up()
        child = ChildStages(pipeline)
        stages = {'estimate_window': child.estimate_window, 'process': child.process}
        freeze_startup_objects()
        reply = ('ready', None)
        while True:
            try:
                conn.send_bytes(_encoded(reply))
                request = conn.recv()
            except (EOFError, OSError, ValueError):
                return   # the parent is gone
            if request is None:
                return
            name, args = request
            try:
                reply = ('ok', stages[name](*args))
            except Exception as exc:  # noqa: BLE001 - raised again in the parent
                reply = ('error', exc)
    finally:
        helper.close()


def _report_helper_failure(reason: str) -> None:
    """The child's prediction helper was given up: say so on the node's stderr (the predictions
    are then made in the child itself, in turn)."""
    print(f'impact_pipeline: prediction helper unavailable, predicting in turn ({reason})', file=sys.stderr)


class PipelineProcess:
    """``estimate_window`` and ``process`` of an ImpactPipeline, run in a child process.

    fallback: the caller's own pipeline, used when the child is unavailable; or the
    :class:`PipelineRecipe` of one, which is then built here while the child starts (the
    node's start: the child's imports and build overlap the caller's build). The child builds
    the same pipeline (presets, detector configuration with its early windows, support).
    start_timeout_s (s): longest wait for the child to build its pipeline.
    on_failure(reason): told once when the child is given up (at start or later).
    Calls may come from any thread; they are served one at a time.
    """

    def __init__(self, fallback: Union[ImpactPipeline, PipelineRecipe], start_timeout_s: float = 120.0,
                 on_failure: Callable[[str], None] = lambda reason: None):
        given = fallback if isinstance(fallback, ImpactPipeline) else None
        recipe = PipelineRecipe.of(given) if given is not None else fallback
        self.failed: Optional[str] = None
        self._on_failure = on_failure
        self._lock = threading.Lock()
        self._conn = None
        self._process = None
        self._helper = None
        started = self._start(recipe, recipe.presets.resolve())   # a preset error is raised here
        #: the caller's pipeline
        self.fallback: ImpactPipeline = given if given is not None else recipe.build()
        if started:
            self._await_ready(start_timeout_s)

    def _start(self, recipe: PipelineRecipe, objects: dict) -> bool:
        """Start the prediction helper (for the preset ``objects``) and the child; False when
        the child could not be started."""
        try:
            self._helper, helper_conn = start_helper_process(objects, recipe.support)
        except Exception as exc:  # noqa: BLE001 - no helper: the child predicts in turn
            helper_conn = None
            _report_helper_failure(f'{type(exc).__name__}: {exc}')
        try:
            context = multiprocessing.get_context('spawn')
            self._conn, child_end = context.Pipe(duplex=True)
            self._process = context.Process(target=_child_main, name='impact_pipeline', daemon=True,
                                            args=(child_end, recipe, helper_conn))
            self._process.start()
            child_end.close()
            if helper_conn is not None:
                helper_conn.close()   # the child's now: the helper sees end of file when the child ends
        except Exception as exc:  # noqa: BLE001 - no child: run in this process
            self._give_up(exc)
            return False
        return True

    def _await_ready(self, start_timeout_s: float) -> None:
        """Wait for the child's 'ready'; give it up when it does not come."""
        try:
            if not self._conn.poll(start_timeout_s):
                raise TimeoutError(f'the child built no pipeline within {start_timeout_s:g} s')
            if self._conn.recv()[0] != 'ready':
                raise RuntimeError('the child built no pipeline')
        except Exception as exc:  # noqa: BLE001 - no child: run in this process
            self._give_up(exc)

    @property
    def in_child(self) -> bool:
        """Whether calls currently run in the child process."""
        return self._conn is not None

    @property
    def pid(self) -> Optional[int]:
        """The child's process id (None when there is no child)."""
        return self._process.pid if self._process is not None else None

    @property
    def helper_pid(self) -> Optional[int]:
        """The child's prediction helper's process id (None when there is none)."""
        return self._helper.pid if self._helper is not None else None

    def estimate_window(self, window: Union[ImpactWindow, EarlyWindow],
                        truth: Optional[dict] = None) -> Union[EarlyHandle, WindowEstimate, None]:
        """:meth:`ImpactPipeline.estimate_window`, in the child (which keeps the result and gives
        its EarlyHandle; the fallback's is the WindowEstimate itself)."""
        return self._call('estimate_window', self.fallback.estimate_window, window, truth)

    def process(self, window: ImpactWindow, truth: Optional[dict] = None,
                early: Union[EarlyHandle, WindowEstimate, None] = None) -> ImpactResult:
        """:meth:`ImpactPipeline.process`, in the child. early: what ``estimate_window`` gave
        (an EarlyHandle from the child; a WindowEstimate when the fallback made it); one the
        place that runs the call does not hold counts as none."""
        local = lambda w, t, e: self.fallback.process(w, t, e if isinstance(e, WindowEstimate) else None)  # noqa: E731
        return self._call('process', local, window, truth, early)

    def close(self) -> None:
        """Stop the child (after the call in progress)."""
        with self._lock:
            conn, process = self._conn, self._process
            self._conn = self._process = None
        stop_over_pipe(conn, process, CLOSE_TIMEOUT_S)
        self._end_helper()

    def _end_helper(self) -> None:
        """Wait for the helper, which ends when the child does (end of file on its pipe)."""
        helper, self._helper = self._helper, None
        stop_over_pipe(None, helper, HELPER_END_TIMEOUT_S)

    def _call(self, name: str, local, *args):
        with self._lock:
            if self._conn is not None:
                try:
                    self._conn.send((name, args))
                    status, value = self._conn.recv()
                except (EOFError, OSError) as exc:
                    code = self._process.exitcode if self._process is not None else None
                    self._give_up(ChildProcessError(f'the pipeline child process ended (exit code {code}; '
                                                    f'{type(exc).__name__})'))
                else:
                    if status == 'error':
                        raise value
                    return value
        return local(*args)

    def _give_up(self, exc: BaseException) -> None:
        self.failed = f'{type(exc).__name__}: {exc}'
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        process, self._process = self._process, None
        if process is not None and process.pid is not None:   # pid: None unless started
            if process.is_alive():
                process.kill()
            process.join(5.0)
        self._end_helper()
        self._on_failure(self.failed)
