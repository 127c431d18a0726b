"""``accel_stream``: publishes grip, wrist and elbow accelerometer streams.

Sources: ``sim`` (the independent lab simulator, streamed chunk by chunk) or
``bag`` (a recorded rosbag2 bag, republished from its raw CDR bytes). The
messages come from ``racket_impact_ros.sources`` (ROS-free); this node only
paces them against the wall clock (``rate_factor``; 0 = as fast as flow
control allows) and publishes them.
"""
from __future__ import annotations

import os
import time
from typing import Dict, List, Optional

from rclpy.duration import Duration
from rclpy.node import Node
from sensor_msgs.msg import Imu, PointCloud2
from std_msgs.msg import String

from racket_impact_ros import sources
from racket_impact_ros.nodes.common import ParameterChoices, declare, qos_from, sensor_depth, run_node
from racket_impact_ros.nodes.dds_profile import use_stream_writer_profile
from racket_impact_ros.streams import ENCODINGS, SENSOR_TOPICS, SENSORS, TRUTH_TOPIC

MSG_CLASSES = {'block': PointCloud2, 'imu': Imu}


class AccelStream(Node):
    """Paced publisher of simulated or replayed accelerometer streams."""

    def __init__(self):
        super().__init__('accel_stream')
        choices = ParameterChoices(self)
        d = lambda *a, **k: declare(self, *a, registry=choices, **k)  # noqa: E731
        self.source_kind = d('source', 'sim', 'Where samples come from.', choices=('sim', 'bag'), read_only=True)
        self.bag_path = d('bag_path', '', 'rosbag2 directory to replay (source=bag).', read_only=True)
        self.rate_factor = d('rate_factor', 1.0, 'Session time per wall-clock time; 0 = as fast as possible.',
                             lo=0.0, hi=100.0)
        self.max_burst = d('max_messages_per_tick', 400, 'Flow control: most messages published per tick.',
                           lo=1, hi=100000)
        self.tick_s = d('tick_s', 0.005, 'Publishing timer period (s).', lo=0.001, hi=0.1, read_only=True)
        self.wait_for = d('wait_for_subscribers', 0, 'Hold publishing until this many subscribers match every sensor topic (and one the truth topic).',
                          lo=0, hi=16, read_only=True)
        self.wait_timeout_s = d('wait_timeout_s', 10.0, 'Give up waiting for subscribers after this long (s).',
                                lo=0.0, hi=600.0, read_only=True)
        self.exit_when_done = d('exit_when_done', True, 'Shut the node down when the source is exhausted.')
        self.linger_s = d('linger_s', 10.0, 'Longest wait after the last message for reliable delivery (s).',
                          lo=0.0, hi=600.0)
        depth = d('qos_depth', 0, 'History depth of the sensor publishers (0: 1000 for block, 20000 for imu).',
                  lo=0, hi=100000, read_only=True)
        reliable = d('qos_reliable', True, 'Reliable (true) or best-effort (false) QoS.', read_only=True)
        topics: Dict[str, str] = {}
        encodings: Dict[str, str] = {}
        for sensor in SENSORS:
            topics[sensor] = d(f'{sensor}_topic', SENSOR_TOPICS[sensor], f'{sensor} accelerometer topic.',
                               read_only=True)
            encodings[sensor] = d(f'{sensor}_encoding', 'block', f'{sensor} stream encoding.', choices=ENCODINGS,
                                  read_only=True)
        truth_topic = d('truth_topic', TRUTH_TOPIC, 'Simulator ground truth topic (JSON).', read_only=True)
        self.message_source = self._make_source(d, encodings)
        encodings.update({s: e for s, e in self.message_source.encodings.items() if s in SENSORS})
        self.pubs = {s: self.create_publisher(MSG_CLASSES[encodings[s]], topics[s],
                                              qos_from(reliable, sensor_depth(depth, encodings[s])))
                     for s in SENSORS}
        self.pubs['truth'] = self.create_publisher(String, truth_topic, qos_from(True, 1000))
        self.counts = {key: 0 for key in self.pubs}
        self.done = False
        self._pending: Optional[sources.OutMessage] = None
        self._clock_start: Optional[float] = None
        self._session_start_ns: Optional[int] = None
        self._finished_at: Optional[float] = None
        self._created = time.monotonic()
        self.timer = self.create_timer(self.tick_s, self._tick)
        self.get_logger().info(f'{self.source_kind} source ready: {self.message_source.describe()}')

    def _make_source(self, d, encodings: Dict[str, str]) -> sources.MessageSource:
        """Declare the source's own parameters and build it."""
        if self.source_kind == 'bag':
            mapping = {s: d(f'bag_{s}_topic', '', f'Topic in the bag that carries {s} (empty: find by name/type).',
                            read_only=True) for s in SENSORS}
            return sources.BagMessageSource(
                self.bag_path,
                mapping={s: t for s, t in mapping.items() if t},
                start_offset_s=d('start_offset_s', 0.0, 'Skip this much of the bag (s).', lo=0.0, hi=1e6,
                                 read_only=True),
                duration_s=d('duration_s', 0.0, 'Replay at most this long (s); 0 = all.', lo=0.0, hi=1e6,
                             read_only=True),
                loop=d('loop', False, 'Start again at the end of the bag.', read_only=True))
        settings = sources.SimSettings(
            strokes=d('strokes', 20, 'Strokes in the simulated session (0: use duration_s).', lo=0, hi=100000,
                      read_only=True),
            duration_s=d('duration_s', 0.0, 'Simulated session length (s) when strokes is 0.', lo=0.0, hi=1e6,
                         read_only=True),
            seed=d('seed', 1, 'Random seed of the session plan.', lo=0, hi=2**31 - 1, read_only=True),
            sample_rate_hz=d('sample_rate_hz', 20000.0, 'Sample rate of every sensor (Hz).', lo=500.0, hi=50000.0,
                             read_only=True),
            block_duration_s=d('block_duration_s', 0.01, 'Duration of one block message (s).', lo=0.001, hi=0.1,
                               read_only=True),
            sensor_set=d('sensor_set', 'lab', 'Simulated sensor model preset (config/sim.yaml).', read_only=True),
            session_preset=d('session_preset', 'default_lab', 'Session plan preset (config/sim.yaml).',
                             read_only=True),
            racket=d('racket', 'seed_graphite', 'Racket preset or YAML file.', read_only=True),
            ball=d('ball', 'itf_standard', 'Ball preset or YAML file.', read_only=True),
            strings=d('strings', 'nylon', 'Strings preset or YAML file.', read_only=True),
            arm=d('arm', 'adult_male', 'Arm preset or YAML file.', read_only=True),
            layout=d('layout', 'paper_layout', 'Sensor layout preset or YAML file.', read_only=True),
            encodings=encodings,
        )
        return sources.SimMessageSource(settings)

    def _ready(self) -> bool:
        if self.wait_for <= 0:
            return True
        sensors_matched = all(self.pubs[s].get_subscription_count() >= self.wait_for for s in SENSORS)
        truth_matched = self.pubs['truth'].get_subscription_count() >= 1
        if sensors_matched and truth_matched:
            return True
        return time.monotonic() - self._created > self.wait_timeout_s

    def _tick(self) -> None:
        """Publish every message whose session time has come."""
        if self.done:
            return
        if self._finished_at is not None:
            waited = time.monotonic() - self._finished_at
            if self._all_acked() or waited >= self.linger_s:
                self.get_logger().info(f'source exhausted; published {self.counts}'
                                       + ('' if self._all_acked() else '; some messages were not acknowledged'))
                self.done = self.exit_when_done
            return
        if self._clock_start is None:
            if not self._ready():
                return
            self._clock_start = time.monotonic()
        if self.rate_factor == 0.0 and not self._all_acked():
            return  # as fast as possible, but never faster than the subscribers acknowledge
        budget = self.max_burst
        while budget > 0:
            message = self._pending or self.message_source.next()
            self._pending = None
            if message is None:
                self._finished_at = time.monotonic()
                return
            if self._session_start_ns is None:
                self._session_start_ns = message.time_ns
            if self.rate_factor > 0.0:
                due = self._clock_start + (message.time_ns - self._session_start_ns) * 1e-9 / self.rate_factor
                if due > time.monotonic():
                    self._pending = message
                    return
            self.pubs[message.key].publish(message.raw)
            self.counts[message.key] += 1
            budget -= 1

    def _all_acked(self) -> bool:
        """True when every reliable publisher's data has been acknowledged by its subscribers."""
        return all(pub.wait_for_all_acked(Duration(seconds=0)) for pub in self.pubs.values())

    def close(self) -> None:
        """Release the source (bag files, simulator)."""
        self.message_source.close()


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of ``accel_stream`` (its writers get the Fast DDS profile of
    ``racket_impact_ros.nodes.dds_profile`` unless one is set)."""
    use_stream_writer_profile(os.environ)
    return run_node(AccelStream, args)


if __name__ == '__main__':
    raise SystemExit(main())
