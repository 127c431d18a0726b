"""A real impact_predictor process fed crafted raw CDR bytes from this process.

Each rig starts its own node on the run's isolated domain (test/conftest.py),
publishes a :class:`faults.Feed` paced against the wall clock, and collects
the event records and /diagnostics.
"""
from __future__ import annotations

import json
import time
from typing import Dict, List, Optional, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import Imu, PointCloud2
from std_msgs.msg import String

from faults import Feed, Msg
from node_helpers import Collector, NodeProcess
from racket_impact_ros.bag import encodings
from racket_impact_ros.streams import DIAGNOSTICS_TOPIC, EVENTS_TOPIC, SENSOR_TOPICS, SENSORS

START_TIMEOUT_S = 180.0


class PredictorRig:
    """impact_predictor under test plus a publisher per sensor topic and a collector."""

    def __init__(self, params: Optional[dict] = None, encoding: Optional[Dict[str, str]] = None,
                 prefix: Sequence[str] = ()):
        params = dict(params or {})
        self.encoding = {s: 'block' for s in SENSORS}
        self.encoding.update(encoding or {})
        params.update({f'{s}_encoding': e for s, e in self.encoding.items()})
        params.setdefault('diagnostics_period_s', 0.2)
        self.collector = Collector({EVENTS_TOPIC: String, DIAGNOSTICS_TOPIC: DiagnosticArray})
        self.pubs = {s: self.collector.publisher(SENSOR_TOPICS[s], PointCloud2 if e == 'block' else Imu)
                     for s, e in self.encoding.items()}
        self.node = NodeProcess('impact_predictor', params, prefix=prefix)
        self.started = time.monotonic()
        ok = self.collector.wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in self.pubs.values())
            and self.collector.count(DIAGNOSTICS_TOPIC) > 0 or self.node.proc.poll() is not None,
            START_TIMEOUT_S)
        self.startup_s = time.monotonic() - self.started
        if not ok or not self.alive():
            code, err = self.close()
            raise AssertionError(f'impact_predictor did not come up (exit {code}): {err[-2000:]}')

    # ------------------------------------------------------------------ input
    def play(self, feed: Feed, rate_factor: float = 2.0) -> None:
        """Publish the feed's messages at session time / rate_factor (pauses are wall clock)."""
        t_wall = time.monotonic()
        t_sess = None
        for item in feed.items:
            if isinstance(item, tuple) and item[0] == 'pause':
                time.sleep(item[1])
                t_wall, t_sess = time.monotonic(), None
                continue
            msg: Msg = item
            if t_sess is None:
                t_sess = msg.time_s
            due = t_wall + max(0.0, msg.time_s - t_sess) / rate_factor
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            self.pubs[msg.key].publish(msg.raw)

    # ------------------------------------------------------------------ output
    def events(self) -> List[dict]:
        """Event records published so far (anything else on the topic, e.g. a test's garbage, skipped)."""
        out = []
        for raw in self.collector.raws(EVENTS_TOPIC):
            try:
                record = json.loads(encodings.decode_string(raw))
            except ValueError:
                continue
            if isinstance(record, dict) and record.get('schema') == 'racket_impact/event':
                out.append(record)
        return out

    def wait_events(self, n: int, timeout: float = 30.0, settle_s: float = 1.5) -> List[dict]:
        """Wait for n events, then a little longer so that extra (duplicate) events would show."""
        self.collector.wait_for(lambda: len(self.events()) >= n, timeout)
        self.collector.wait_for(lambda: False, settle_s)
        return self.events()

    def diagnostics(self) -> Dict[str, dict]:
        """The latest status per name: {'level', 'message', 'values': {key: value}}."""
        out: Dict[str, dict] = {}
        for raw in self.collector.raws(DIAGNOSTICS_TOPIC):
            array = deserialize_message(raw, DiagnosticArray)
            for st in array.status:
                out[st.name] = {'level': int.from_bytes(st.level, 'little') if isinstance(st.level, bytes)
                                else int(st.level), 'message': st.message,
                                'values': {kv.key: kv.value for kv in st.values}}
        return out

    def sensor_diag(self, sensor: str) -> dict:
        return self.diagnostics()[f'impact_predictor: {sensor} input']

    def fresh_diagnostics(self, wait_s: float = 0.6) -> Dict[str, dict]:
        """Diagnostics published after everything sent so far was processed."""
        n = self.collector.count(DIAGNOSTICS_TOPIC)
        self.collector.wait_for(lambda: self.collector.count(DIAGNOSTICS_TOPIC) >= n + 2, wait_s + 5.0)
        return self.diagnostics()

    def alive(self) -> bool:
        return self.node.proc.poll() is None

    def close(self):
        """Stop the node (SIGINT); returns (exit code, stderr)."""
        code, _, err = self.node.stop()
        self.collector.close()
        return code, err


def event_for(events: List[dict], impact_ns: int, tolerance_s: float = 0.005) -> List[dict]:
    """Events whose onset is within tolerance of a truth impact time."""
    return [e for e in events if abs(int(e['onset_ns']) - int(impact_ns)) <= tolerance_s * 1e9]


STALE = 3
RATE = 2.0   # session time per wall time while feeding


def counts(rig, wait=True):
    diags = rig.fresh_diagnostics() if wait else rig.diagnostics()
    out = {}
    for sensor in SENSORS:
        values = diags[f'impact_predictor: {sensor} input']['values']
        out[sensor] = {k: (int(v) if v.lstrip('-').isdigit() else v) for k, v in values.items()}
    return out


def delta(before, after, sensor, key):
    return int(after[sensor][key]) - int(before[sensor][key])


def one_each(events, truth):
    """Every stroke of the copy reported exactly once; returns the events in stroke order."""
    out = []
    for record in truth:
        hits = event_for(events, record['impact_time_ns'])
        assert len(hits) == 1, f"stroke {record['stroke_index']}: {len(hits)} events " \
                               f"({[(e['onset_ns'], e['flags']) for e in events]})"
        out.append(hits[0])
    assert len(events) == len(truth), [(e['onset_ns'], e['flags']) for e in events]
    return out
