"""The five predictions of an impact's ``prediction_sigma``, made in a helper process.

In the live node's pipeline child the estimate stage is the inverse fit, then the
estimator's consistency refits, then five predictions (``prediction_points``): about a
third of the stage. Those predictions need only the fit's solution and its statistical
covariance, which are known before the consistency refits start
(``ImpactEstimator.estimate``'s ``on_solution``), so the child hands them to this
helper, which makes them on the other core while the child finishes the estimate (and
the prediction at the truth), and collects them afterwards. The result is the same as
making them in turn (:func:`prediction_points.sigma_points` either way).

Requests go over a ``multiprocessing`` pipe written and read by the calling thread
('spawn' context, as ``pipeline_process``, which starts the helper beside the pipeline
child and hands the child the pipe) and are served in order; the estimator may announce
its best fit before it refines a runner-up and announce the runner-up if that wins, so a
request may be superseded: the helper skips one whose successor is already waiting, and
``collect`` returns the last one's predictions. A helper that cannot start or dies is
given up: ``submit`` then returns False and the caller makes the predictions itself, so
nothing is lost (as for a request whose predictions raised). The helper ends at end of file on its pipe (its parent is
gone). ROS-free.
"""
from __future__ import annotations

import multiprocessing
import signal
from typing import Callable, Optional, Tuple

from racket_impact_ros.model.predictor import Predictor
from racket_impact_ros.prediction_points import SigmaPoints, sigma_points
from racket_impact_ros.process_stop import stop_over_pipe

#: Longest wait (s) for the helper to build its predictor, and for it to end at ``close``.
START_TIMEOUT_S = 60.0
CLOSE_TIMEOUT_S = 5.0


def _helper_main(conn, objects: dict, support: str) -> None:
    """The helper: a Predictor of ``objects`` (Predictor's keyword arguments), 'ready', then
    one reply per (location m, speed m/s, steps) request until end of file or a None request:
    its SigmaPoints (or the exception), or 'superseded' without computing when a newer
    request is already waiting."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # stopped by its parent, like the pipeline child
    predictor = Predictor(**objects)
    reply = ('ready', None)
    while True:
        try:
            conn.send(reply)
            request = conn.recv()
        except (EOFError, OSError, ValueError):
            return
        if request is None:
            return
        if conn.poll(0):
            reply = ('superseded', None)   # a newer request is waiting: only its points are wanted
            continue
        try:
            reply = ('ok', sigma_points(predictor, support, *request))
        except Exception as exc:  # noqa: BLE001 - raised again in the caller's fallback
            reply = ('error', exc)


def start_helper_process(objects: dict, support: str):
    """Start a helper process ('spawn', daemonic) for a Predictor of ``objects`` (its keyword
    arguments: racket, ball, strings, arm, layout) with rebound numbers for ``support``;
    returns (process, connection): the connection is the requests' end, to be handed to a
    :class:`PredictionHelper` in this or another process (the live node starts the helper
    beside its pipeline child, which a daemonic process could not do, and passes it over)."""
    context = multiprocessing.get_context('spawn')
    conn, helper_end = context.Pipe(duplex=True)
    process = context.Process(target=_helper_main, name='impact_predictions', daemon=True,
                              args=(helper_end, objects, support))
    process.start()
    helper_end.close()
    return process, conn


class PredictionHelper:
    """``prediction_points.sigma_points`` in a helper process, requests served in order, over
    ``conn`` (from :func:`start_helper_process`).

    process: the helper's Process when it is this process's child (then ``close`` waits for
    it), else None. on_failure(reason) is told once when the helper is given up; ``failed``
    says why. ``spawn`` starts a helper and its client at once.
    """

    def __init__(self, conn, process=None, start_timeout_s: float = START_TIMEOUT_S,
                 on_failure: Callable[[str], None] = lambda reason: None):
        self.failed: Optional[str] = None
        self._on_failure = on_failure
        self._conn = conn
        self._process = process
        self._ready = False
        self._start_timeout_s = float(start_timeout_s)
        self._pending = 0   # requests sent whose replies are not read yet

    @classmethod
    def spawn(cls, objects: dict, support: str, **kwargs) -> 'PredictionHelper':
        """A helper process of this process and its client, ready (or given up)."""
        try:
            process, conn = start_helper_process(objects, support)
        except Exception as exc:  # noqa: BLE001 - no helper: the caller predicts itself
            helper = cls(None, **kwargs)
            helper._give_up(exc)
            return helper
        helper = cls(conn, process, **kwargs)
        helper.wait_ready()
        return helper

    def wait_ready(self) -> bool:
        """Wait (up to the start timeout) until the helper has built its predictor; False when it
        is unavailable (given up)."""
        if self._conn is None or self._ready:
            return self._ready and self._conn is not None
        try:
            if not self._conn.poll(self._start_timeout_s):
                raise TimeoutError(f'the helper built no predictor within {self._start_timeout_s:g} s')
            if self._conn.recv()[0] != 'ready':
                raise RuntimeError('the helper built no predictor')
        except Exception as exc:  # noqa: BLE001 - no helper: the caller predicts itself
            self._give_up(exc)
            return False
        self._ready = True
        return True

    @property
    def available(self) -> bool:
        """Whether requests go to the helper process (started and not given up)."""
        return self._conn is not None

    @property
    def pid(self) -> Optional[int]:
        """The helper's process id when it is this process's child (else None)."""
        return self._process.pid if self._process is not None else None

    def submit(self, location_m: float, relative_speed_mps: float, steps: Optional[Tuple[float, float]]) -> bool:
        """Start the predictions at (location m, relative speed m/s) with difference ``steps``
        without waiting for any earlier request (the helper skips one that a newer request
        supersedes before it starts on it); False when the helper is unavailable (nothing
        was started)."""
        if not self.wait_ready():
            return False
        try:
            self._conn.send((float(location_m), float(relative_speed_mps), steps))
        except (OSError, ValueError) as exc:
            self._give_up(exc)
            return False
        self._pending += 1
        return True

    def collect(self) -> Optional[SigmaPoints]:
        """The last submitted request's SigmaPoints (waiting for them; earlier replies are read
        and dropped); None when nothing is pending, the predictions raised, or the helper is
        gone (it is then given up)."""
        status, payload = 'none', None
        while self._pending and self._conn is not None:
            self._pending -= 1
            try:
                status, payload = self._conn.recv()
            except (EOFError, OSError, ValueError) as exc:
                self._give_up(exc)
                return None
        return payload if status == 'ok' else None   # the caller predicts again (and meets the error itself)

    def close(self) -> None:
        """Stop the helper."""
        conn, process = self._conn, self._process
        self._conn = self._process = None
        stop_over_pipe(conn, process, CLOSE_TIMEOUT_S)

    def _give_up(self, exc) -> None:
        reason = f'{type(exc).__name__}: {exc}'
        first = self.failed is None
        self.failed = reason
        conn, process = self._conn, self._process
        self._conn = self._process = None
        self._pending = 0
        if conn is not None:
            conn.close()
        if process is not None:
            if process.is_alive():
                process.terminate()
            process.join(CLOSE_TIMEOUT_S)
        if first:
            self._on_failure(reason)
