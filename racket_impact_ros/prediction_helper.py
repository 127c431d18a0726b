"""The five predictions of an impact's ``prediction_sigma``, shared with a helper process.

In the live node's pipeline child the estimate stage is the inverse fit, then the
estimator's consistency refits, then five predictions (``prediction_points``): the
prediction at the estimate and four difference points around it. They need only the
fit's solution and its statistical covariance, which are known before the consistency
refits start (``ImpactEstimator.estimate``'s ``on_solution``), so the child hands them to
this helper, which starts on them on the other core while the child finishes the
estimate (and the prediction at the truth). When the child is done with that, it joins
in: the helper works through the difference points from the first, the child from the
last, each point made once unless both reach it together, and the child tells the
helper to stop when all are in. The result is the same as making them in turn
(``prediction_points.sigma_points``: the same functions on the same inputs), whoever
made which.

Messages go over a ``multiprocessing`` pipe written and read by the calling thread
('spawn' context, as ``pipeline_process``, which starts the helper beside the pipeline
child and hands the child the pipe), each tagged with its request's number. Per request
the helper sends ('plan', n, SigmaPlan) -- the central prediction and where the
difference points lie --, then ('point', n, k, PointValues) for k = 0, 1, ... and
('end', n, None); ('error', n, exception) ends a request whose predictions raised.
Before each prediction it looks at the pipe: a newer request (the estimator announces
its best fit before it refines a runner-up, and the runner-up if that wins) or a stop
ends the current one. ``collect`` reads the last request's messages and drops the
others. A helper that cannot start or dies is given up: ``submit`` then returns False and
the caller makes the predictions itself, so nothing is lost (as for a request whose
predictions raised). The helper ends at end of file on its pipe (its parent is gone) or
at a None message. ROS-free.
"""
from __future__ import annotations

import multiprocessing
import signal
from collections import deque
from typing import TYPE_CHECKING, Callable, Dict, Optional, Tuple

from racket_impact_ros.model.predictor import Predictor
from racket_impact_ros.prediction_points import (PointValues, SigmaPlan, SigmaPoints, assemble, difference_point,
                                                 sigma_plan)
from racket_impact_ros.process_stop import stop_over_pipe

if TYPE_CHECKING:
    from multiprocessing.connection import Connection
    from multiprocessing.process import BaseProcess

#: Longest wait (s) for the helper to build its predictor, and for it to end at ``close``.
START_TIMEOUT_S = 60.0
CLOSE_TIMEOUT_S = 5.0

#: A share of the difference points: (plan, k) -> the PointValues of point k (the caller's own predictor).
PointMaker = Callable[[SigmaPlan, int], PointValues]


def _serve(conn, predictor: Predictor, support: str, request, inbox: deque) -> None:
    """Send one request's plan and points; before each prediction a message waiting on the
    pipe (a newer request, a stop) ends the request and is kept in ``inbox``."""
    _, n, location_m, speed_mps, steps, roll = request

    def interrupted() -> bool:
        if conn.poll(0):
            inbox.append(conn.recv())
            return True
        return False

    if interrupted():
        return
    plan = sigma_plan(predictor, support, location_m, speed_mps, steps, roll)
    conn.send(('plan', n, plan))
    for k in range(len(plan.points)):
        if interrupted():
            return
        conn.send(('point', n, k, difference_point(predictor, support, plan, k)))


def _helper_main(conn, objects: dict, support: str) -> None:
    """The helper: a Predictor of ``objects`` (Predictor's keyword arguments), 'ready', then
    per ('request', n, location m, speed m/s, steps, roll compliance 1/kg) message its plan, points and end (see the
    module), until end of file or a None message; ('stop', n) ends request n early."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # stopped by its parent, like the pipeline child
    predictor = Predictor(**objects)
    inbox: deque = deque()
    try:
        conn.send(('ready', None))
        while True:
            message = inbox.popleft() if inbox else conn.recv()
            if message is None:
                return
            if message[0] != 'request':
                continue   # a stop that came after its request ended
            try:
                _serve(conn, predictor, support, message, inbox)
            except (EOFError, OSError):
                raise
            except Exception as exc:  # noqa: BLE001 - raised again in the caller's fallback
                conn.send(('error', message[1], exc))
            conn.send(('end', message[1], None))
    except (EOFError, OSError, ValueError):
        return


def start_helper_process(objects: dict, support: str) -> Tuple[BaseProcess, Connection]:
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
    """``prediction_points.sigma_points`` shared with a helper process over ``conn`` (from
    :func:`start_helper_process`): ``submit`` starts the helper on a request, ``collect``
    gathers the last request's predictions, making its share of them itself.

    process: the helper's Process when it is this process's child (then ``close`` waits for
    it), else None. on_failure(reason) is told once when the helper is given up; ``failed``
    says why. ``spawn`` starts a helper and its client at once.
    """

    def __init__(self, conn: Optional[Connection], process: Optional[BaseProcess] = None,
                 start_timeout_s: float = START_TIMEOUT_S,
                 on_failure: Callable[[str], None] = lambda reason: None) -> None:
        self.failed: Optional[str] = None
        self._on_failure = on_failure
        self._conn = conn
        self._process = process
        self._ready = False
        self._start_timeout_s = float(start_timeout_s)
        self._request = 0    # number of the last request sent
        self._open = False   # whether that request is not collected yet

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

    def submit(self, location_m: float, relative_speed_mps: float, steps: Optional[Tuple[float, float]],
               roll_compliance_per_kg: float = 0.0) -> bool:
        """Start the predictions at (location m, relative speed m/s) with difference ``steps``
        (and an off-axis hit's roll compliance, 1/kg) without waiting for any earlier request
        (the helper ends one that a newer request supersedes); False when the helper is
        unavailable (nothing was started)."""
        if not self.wait_ready():
            return False
        try:
            self._conn.send(('request', self._request + 1, float(location_m), float(relative_speed_mps), steps,
                             float(roll_compliance_per_kg)))
        except (OSError, ValueError) as exc:
            self._give_up(exc)
            return False
        self._request += 1
        self._open = True
        return True

    def collect(self, make_point: Optional[PointMaker] = None) -> Optional[SigmaPoints]:
        """The last submitted request's SigmaPoints; None when nothing is pending, the
        predictions raised, or the helper is gone (it is then given up). Waits for the
        helper's plan (the central prediction); with ``make_point`` this caller then makes
        difference points itself, from the last one down, while the helper makes them from
        the first, and stops the helper once all are in; without it, waits for them all.
        Messages of earlier requests are read and dropped."""
        if not self._open or self._conn is None:
            return None
        self._open = False
        n = self._request
        plan: Optional[SigmaPlan] = None
        points: Dict[int, PointValues] = {}
        ended = False
        try:
            while plan is None or len(points) < len(plan.points):
                if ended:
                    return None   # the helper ended the request without all of it (it raised)
                if plan is not None and make_point is not None and not self._conn.poll(0):
                    k = max(set(range(len(plan.points))) - set(points))
                    try:
                        points[k] = make_point(plan, k)
                    except Exception:  # noqa: BLE001 - the caller predicts again and meets it itself
                        self._conn.send(('stop', n))
                        return None
                    continue
                message = self._conn.recv()
                if message[1] != n:
                    continue
                if message[0] == 'plan':
                    plan = message[2]
                elif message[0] == 'point':
                    points[message[2]] = message[3]
                elif message[0] in ('error', 'end'):
                    ended = True
            if not ended:
                self._conn.send(('stop', n))
        except (EOFError, OSError, ValueError) as exc:
            self._give_up(exc)
            return None
        return assemble(plan, [points[k] for k in range(len(plan.points))])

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
        if conn is not None:
            conn.close()
        if process is not None:
            if process.is_alive():
                process.terminate()
            process.join(CLOSE_TIMEOUT_S)
        if first:
            self._on_failure(reason)
