"""Helpers of the node tests: start nodes as processes, collect topics in-process.

Every test run has its own ROS_DOMAIN_ID and localhost-only discovery
(test/conftest.py), inherited by the node processes started here.
"""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import rclpy
from rclpy.executors import SingleThreadedExecutor

from racket_impact_ros.derived import RECORD_TOPICS
from racket_impact_ros.nodes.common import qos_from, record_qos
from racket_impact_ros.session_runner import node_command
from racket_impact_ros.streams import EVENTS_TOPIC

REPO = Path(__file__).resolve().parents[2]
BAGS = REPO / 'bags'


class NodeProcess:
    """One node in its own process; stopped with SIGINT (then SIGKILL) at exit. ``prefix``: a command
    that runs it (e.g. one that drops a privilege)."""

    def __init__(self, name: str, params: Optional[dict] = None, params_file: Optional[str] = None,
                 prefix: Sequence[str] = ()):
        self.name = name
        self.proc = subprocess.Popen([*prefix, *node_command(name, params or {}, params_file)],
                                     stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env=dict(os.environ, PYTHONUNBUFFERED='1'), start_new_session=True)

    def wait(self, timeout: float) -> int:
        """Wait for the process to exit by itself."""
        return self.proc.wait(timeout=timeout)

    def stop(self, timeout: float = 5.0) -> Tuple[int, str, str]:
        """SIGINT, wait, kill if needed; (exit code, stdout, stderr)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, err = self.proc.communicate()
        return self.proc.returncode, out, err


def refused_start(name: str, params: dict, timeout: float) -> Tuple[int, str]:
    """Start a node expected to refuse its parameters and end by itself: (exit code, stderr)."""
    proc = NodeProcess(name, params)
    code = proc.wait(timeout)
    _, _, err = proc.stop()
    return code, err


class Collector:
    """An in-process node that records raw messages of given topics.

    topics: {topic: message class}. Messages are stored as (receive time, raw bytes).
    Record topics (events, reports, waveforms) are subscribed transient-local like the nodes publish them.
    """

    def __init__(self, topics: Dict[str, type], depth: int = 5000):
        self.context = rclpy.Context()
        rclpy.init(args=[], context=self.context)
        self.node = rclpy.create_node('test_collector', context=self.context)
        self.messages: Dict[str, List[Tuple[float, bytes]]] = {}
        self._lock = threading.Lock()
        self.depth = depth
        for topic, cls in topics.items():
            self.subscribe(topic, cls)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._running = True
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def subscribe(self, topic: str, cls: type) -> None:
        """Start recording one more topic (also after the collector has been running)."""
        with self._lock:
            self.messages.setdefault(topic, [])
        qos = record_qos() if topic in RECORD_TOPICS else qos_from(True, self.depth)
        self.node.create_subscription(cls, topic, lambda raw, t=topic: self._store(t, raw), qos, raw=True)

    def _store(self, topic: str, raw: bytes) -> None:
        with self._lock:
            self.messages[topic].append((time.monotonic(), bytes(raw)))

    def _spin(self) -> None:
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def publisher(self, topic: str, cls: type):
        """A reliable publisher on the collector's node (publish raw bytes or messages);
        transient-local on record topics, as the nodes publish them."""
        return self.node.create_publisher(cls, topic, record_qos() if topic in RECORD_TOPICS else qos_from(True, 1000))

    def count(self, topic: str) -> int:
        with self._lock:
            return len(self.messages[topic])

    def raws(self, topic: str) -> List[bytes]:
        with self._lock:
            return [raw for _, raw in self.messages[topic]]

    def wait_for(self, predicate, timeout: float) -> bool:
        """Poll ``predicate()`` until true or timeout (s)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            time.sleep(0.05)
        return predicate()

    def close(self) -> None:
        """Stop spinning, then take the node out of its executor before destroying it. A spin
        thread still inside a callback after 30 s keeps the node (the process's exit ends it):
        destroying a node under a running wait set is what rcl must not see."""
        self._running = False
        self._thread.join(timeout=30.0)
        if self._thread.is_alive():
            return
        self.executor.remove_node(self.node)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def stream_into_predictor(collector: 'Collector', stream_params: dict, expected_events: int,
                          timeout: float = 180.0, impact_params: Optional[dict] = None) -> None:
    """Run impact_predictor (``impact_params``) and accel_stream (``stream_params``, waiting for
    one subscriber) until the stream ends and ``expected_events`` events reached ``collector``,
    two seconds more for anything extra (duplicates), then stop both and close the collector;
    asserts that the stream and the predictor exited cleanly."""
    impact = NodeProcess('impact_predictor', impact_params or {})
    stream = NodeProcess('accel_stream', dict({'wait_for_subscribers': 1, 'wait_timeout_s': 120.0}, **stream_params))
    try:
        assert stream.wait(timeout) == 0
        collector.wait_for(lambda: collector.count(EVENTS_TOPIC) >= expected_events, 15.0)
        collector.wait_for(lambda: False, 2.0)
    finally:
        stream.stop()
        code, _, err = impact.stop()
        collector.close()
    assert code == 0, err
