"""``shock_report``: predicted versus measured wrist shock and rebound estimates.

Subscribes to the event records and the per-impact waveform topics, builds
one report per impact with the ROS-free :func:`racket_impact_ros.report.build_report`
and publishes it as JSON plus stamped scalar topics (geometry_msgs/Vector3Stamped,
plottable in PlotJuggler or Foxglove), a session summary at a low rate, and
optionally a session folder (CSV, plots, summary) and a segmented recording
of the inputs and every derived topic.
"""
from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from sensor_msgs.msg import Imu, PointCloud2
from std_msgs.msg import String

from racket_impact_ros import config, jsonutil
from racket_impact_ros.bag import encodings
from racket_impact_ros.bag.writer import SegmentedRecorder
from racket_impact_ros.derived import REPORT_TOPIC, SCALAR_TOPICS, SUMMARY_TOPIC, VECTOR_TYPE, scalar_raws
from racket_impact_ros.nodes.common import (RECORD_DEPTH, WAVEFORM_DEPTH, ParameterChoices, declare, qos_from,
                                            record_qos, run_node, sensor_depth)
from racket_impact_ros.report import build_report
from racket_impact_ros.session_folder import SessionFolder
from racket_impact_ros.streams import (BLOCK_TYPE, ENCODINGS, EVENTS_TOPIC, IMU_TYPE, SENSOR_TOPICS, SENSORS,
                                       STRING_TYPE, TRUTH_TOPIC, waveform_topic)

class ShockReport(Node):
    """Per-impact comparison and session statistics, as a node."""

    def __init__(self):
        super().__init__('shock_report')
        choices = ParameterChoices(self)
        d = lambda *a, **k: declare(self, *a, registry=choices, **k)  # noqa: E731
        racket = config.resolve('racket', d('racket', 'seed_graphite', 'Racket preset (face zones).',
                                            read_only=True))
        self.face_centre_m = racket.face_centre_from_grip_end_m
        self.wait_s = d('waveform_timeout_s', 2.0, 'Report without waveforms after this wait (s).', lo=0.05,
                        hi=60.0)
        output_dir = d('output_dir', '', 'Session folder for CSV, plots and summary (empty: none).',
                       read_only=True)
        plots = d('plots', True, 'Write PNG plots into the session folder.', read_only=True)
        record_dir = d('record_dir', '', 'Record inputs and derived topics here (empty: no recording).',
                       read_only=True)
        storage = d('record_storage', 'mcap', 'Storage of the recording.', choices=('mcap', 'sqlite3'),
                    read_only=True)
        segment_s = d('record_segment_s', 10.0, 'Recording segment length (s); an abrupt stop loses at most one.',
                      lo=0.5, hi=3600.0, read_only=True)
        period = d('summary_period_s', 1.0, 'Period of the session summary topic (s).', lo=0.1, hi=600.0,
                   read_only=True)
        events_topic = d('events_topic', EVENTS_TOPIC, 'Event records (JSON).', read_only=True)
        qos = qos_from(True, 1000)
        self.report_pub = self.create_publisher(String, REPORT_TOPIC, record_qos())
        self.summary_pub = self.create_publisher(String, SUMMARY_TOPIC, qos_from(True, 10))
        self.scalar_pubs = {topic: self.create_publisher(Vector3Stamped, topic, qos) for topic in SCALAR_TOPICS}
        self.folder = SessionFolder(Path(output_dir), plots=plots) if output_dir else None
        self.recorder = SegmentedRecorder(record_dir, storage=storage, segment_s=segment_s) if record_dir else None
        self.waves: Dict[Tuple[str, str, int], np.ndarray] = {}
        self.pending: Dict[int, Tuple[float, dict]] = {}
        self.reports = 0
        self.rejected_events = 0
        self.seen_events: set = set()     # (impact_id, onset_ns): a transient-local replay is not reported twice
        latched = d('records_transient_local', True, 'Subscribe to events and waveforms transient-local (as '
                    'impact_predictor publishes them: no record lost to late matching); false for volatile '
                    'publishers.', read_only=True)
        self.create_subscription(String, events_topic, lambda raw: self._on_event(raw, events_topic),
                                 qos_from(True, RECORD_DEPTH, transient_local=latched), raw=True)
        for sensor in SENSORS:
            for kind in ('predicted', 'measured'):
                topic = waveform_topic(sensor, kind)
                self.create_subscription(PointCloud2, topic,
                                         lambda raw, s=sensor, k=kind, t=topic: self._on_wave(s, k, t, raw),
                                         qos_from(True, WAVEFORM_DEPTH, transient_local=latched), raw=True)
        if self.recorder is not None:
            self._record_inputs(d)
        self.create_timer(0.05, self._flush_pending)
        self.create_timer(period, self._publish_summary)
        from racket_impact_ros.report import SessionStats

        self.stats = self.folder.stats if self.folder else SessionStats()

    def _record_inputs(self, d) -> None:
        """Subscribe raw to the sensor and truth topics for the recording."""
        for sensor in SENSORS:
            topic = d(f'{sensor}_topic', SENSOR_TOPICS[sensor], f'{sensor} topic to record.', read_only=True)
            encoding = d(f'{sensor}_encoding', 'block', f'{sensor} stream encoding.', choices=ENCODINGS,
                         read_only=True)
            msg_class, typename = (PointCloud2, BLOCK_TYPE) if encoding == 'block' else (Imu, IMU_TYPE)
            self.recorder.add_topic(topic, typename, encodings.msgdef_for(typename)[0])
            self.create_subscription(msg_class, topic, lambda raw, t=topic: self._record(t, raw),
                                     qos_from(True, sensor_depth(0, encoding)), raw=True)
        self.recorder.add_topic(TRUTH_TOPIC, STRING_TYPE, encodings.msgdef_for(STRING_TYPE)[0])
        self.create_subscription(String, TRUTH_TOPIC, lambda raw: self._record(TRUTH_TOPIC, raw),
                                 qos_from(True, 1000), raw=True)
        for topic, typename in ([(EVENTS_TOPIC, STRING_TYPE), (REPORT_TOPIC, STRING_TYPE),
                                 (SUMMARY_TOPIC, STRING_TYPE)]
                                + [(waveform_topic(s, k), BLOCK_TYPE) for s in SENSORS for k in ('predicted', 'measured')]
                                + [(t, VECTOR_TYPE) for t in SCALAR_TOPICS]):
            self.recorder.add_topic(topic, typename, encodings.msgdef_for(typename)[0])

    def _record(self, topic: str, raw: bytes) -> None:
        if self.recorder is not None:
            self.recorder.write(topic, self.get_clock().now().nanoseconds, bytes(raw))

    def _on_wave(self, sensor: str, kind: str, topic: str, raw: bytes) -> None:
        self._record(topic, raw)
        try:
            block = encodings.decode_block(raw, sensor)
        except encodings.EncodingError as exc:
            self.get_logger().warning(f'undecodable waveform on {topic}: {exc}')
            return
        self.waves[(sensor, kind, block.stamp_ns)] = (block.t_offset_s.astype(np.float64), block.accel[:, 2])

    def _on_event(self, raw: bytes, topic: str) -> None:
        self._record(topic, raw)
        try:
            event = json.loads(encodings.decode_string(raw))
            impact_id = int(event['impact_id'])
            key = (impact_id, int(event.get('onset_ns', -1)))
        except (ValueError, KeyError, TypeError, encodings.EncodingError) as exc:
            self.get_logger().warning(f'ignored a malformed event: {exc}')
            return
        if key in self.seen_events:
            return
        self.seen_events.add(key)
        self.pending[impact_id] = (time.monotonic(), event)
        self._flush_pending()

    def _waveforms_for(self, event: dict) -> Optional[Dict[str, Dict[str, np.ndarray]]]:
        """The event's waveforms if all have arrived (None while some are missing)."""
        stamps = event.get('waveform_stamps_ns') or {}
        out = {}
        for sensor, stamp in stamps.items():
            measured = self.waves.get((sensor, 'measured', int(stamp)))
            predicted = self.waves.get((sensor, 'predicted', int(stamp)))
            if measured is None or predicted is None:
                return None
            start = (int(stamp) - int(event['onset_ns'])) * 1e-9
            out[sensor] = {'t_s': measured[0] + start, 'measured': measured[1], 'predicted': predicted[1]}
        return out

    def _flush_pending(self) -> None:
        now = time.monotonic()
        for impact_id in sorted(self.pending):
            arrived, event = self.pending[impact_id]
            try:
                waveforms = self._waveforms_for(event)
            except (KeyError, TypeError, ValueError, AttributeError):
                waveforms = {}      # malformed waveform references: no wait, the report decides below
            if waveforms is None and now - arrived < self.wait_s:
                continue
            del self.pending[impact_id]
            try:
                for sensor, stamp in (event.get('waveform_stamps_ns') or {}).items():
                    for kind in ('predicted', 'measured'):
                        self.waves.pop((sensor, kind, int(stamp)), None)
                self._report(event, waveforms or {})
            except (KeyError, TypeError, ValueError, AttributeError) as exc:
                self.rejected_events += 1
                self.get_logger().warning(f'event {impact_id} not reportable ({type(exc).__name__}: {exc})')

    def _report(self, event: dict, waveforms: Dict[str, Dict[str, np.ndarray]]) -> None:
        report = build_report(event, waveforms, self.face_centre_m)
        raw = encodings.encode_string(jsonutil.dumps(report))
        self.report_pub.publish(raw)
        self._record(REPORT_TOPIC, raw)
        for topic, scalar in scalar_raws(report, int(event['onset_ns'])).items():
            self.scalar_pubs[topic].publish(scalar)
            self._record(topic, scalar)
        if self.folder is not None:
            self.folder.add(event, report, waveforms)
        else:
            self.stats.add(report)
        self.reports += 1

    def _publish_summary(self) -> None:
        raw = encodings.encode_string(jsonutil.dumps(self.stats.summary()))
        self.summary_pub.publish(raw)
        self._record(SUMMARY_TOPIC, raw)

    def close(self) -> None:
        """Report what is still pending, write the session folder, close the recording."""
        self.wait_s = 0.0
        self._flush_pending()
        if self.folder is not None:
            summary = self.folder.close(self.face_centre_m)
            self.get_logger().info(f'session folder written: {self.folder.root} ({summary["impacts"]} impacts)')
        if self.recorder is not None:
            self.recorder.close()


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of ``shock_report``."""
    return run_node(ShockReport, args)


if __name__ == '__main__':
    raise SystemExit(main())
