"""``impact_predictor``: detects impacts in the sensor streams and predicts.

Raw subscriptions to the grip, wrist and elbow topics (block or imu encoding)
feed the ROS-free :class:`racket_impact_ros.pipeline.ImpactPipeline`: the
streaming detector, the inverse estimate and the Kawazoe predictor. Each
impact is published as one JSON event record, plus the aligned predicted and
measured waveforms (block encoding) and periodic ``/diagnostics``.
"""
from __future__ import annotations

import json
import sys
import time
from typing import Dict, List, Optional

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node
from sensor_msgs.msg import Imu, PointCloud2
from std_msgs.msg import String

from racket_impact_ros.bag import encodings
from racket_impact_ros.derived import waveform_raw
from racket_impact_ros.nodes.common import (WAVEFORM_DEPTH, ParameterChoices, declare, qos_from, record_qos, run_node,
                                            sensor_depth)
from racket_impact_ros.pipeline import MIN_FIDELITY_RATE_HZ, ImpactResult, PresetNames
from racket_impact_ros.pipeline_process import PipelineProcess, PipelineRecipe
from racket_impact_ros.realtime import MAX_PRIORITY, apply_realtime_priority, scheduling_of
from racket_impact_ros.signal.detect import DetectorConfig
from racket_impact_ros.window_worker import WindowWorker, truth_expected
from racket_impact_ros.streams import (DIAGNOSTICS_TOPIC, ENCODINGS, EVENTS_TOPIC, SENSOR_TOPICS, SENSORS,
                                       TRUTH_TOPIC, waveform_topic)

MSG_CLASSES = {'block': PointCloud2, 'imu': Imu}
#: Interpreter thread switch interval of the node's process (s; Python's default 0.005), see main().
SWITCH_INTERVAL_S = 0.001
DECODERS = {'block': encodings.decode_block, 'imu': encodings.decode_imu}


class ImpactPredictor(Node):
    """Detection, inverse estimate and prediction per impact, as a node."""

    def __init__(self):
        super().__init__('impact_predictor')
        choices = ParameterChoices(self)
        d = lambda *a, **k: declare(self, *a, registry=choices, **k)  # noqa: E731
        presets = PresetNames(**{kind: d(kind, getattr(PresetNames, kind), f'{kind} preset name or YAML file.',
                                         read_only=True)
                                 for kind in ('racket', 'ball', 'strings', 'arm', 'layout')})
        support = d('support', 'free', 'Reduced mass for rebound numbers: free racket or hand-held.',
                    choices=('free', 'hand'), read_only=True)
        detector = self._detector_config(d)
        early = d('early_estimate', True, 'Start the inverse estimate once the data reach its input horizon '
                  '(about 22.5 ms after the onset), while the post-trigger window is still filling.', read_only=True)
        recipe = PipelineRecipe(presets, detector, support=support, early_windows=early)
        # before the child starts: it inherits the policy (so does its prediction helper)
        self._apply_scheduling(d)
        stages = self._start_pipeline(d, recipe)
        self.detector = self.pipeline.new_detector()
        self.idle_flush_s = d('idle_flush_s', 1.0, 'Resolve pending impacts after this long without input (s).',
                              lo=0.05, hi=60.0)
        self.publish_waveforms = d('publish_waveforms', True, 'Publish per-impact predicted/measured waveforms.')
        use_truth = d('use_truth', True, 'Attach simulator ground truth and predict at it when present.',
                      read_only=True)
        period = d('diagnostics_period_s', 1.0, 'Period of /diagnostics (s).', lo=0.1, hi=60.0, read_only=True)
        self._subscribe_sensors(d)
        self.truth_topic = d('truth_topic', TRUTH_TOPIC, 'Ground truth topic.', read_only=True)
        truth_wait_s = d('truth_wait_s', 2.0, 'Longest hold of an impact for its ground truth when a truth '
                         'publisher exists, or in the first truth_wait_s of input (s).', lo=0.0, hi=10.0, read_only=True)
        self.use_truth = use_truth
        # detection runs in the callbacks; the inverse fit and prediction in the worker's thread
        self.worker = WindowWorker(stages.process, self._publish, truth_wait_s, on_error=self._on_process_error,
                                   prepare=stages.estimate_window)
        self.first_input: Optional[float] = None    # monotonic time (s) of the first sensor message
        self.worker.expect_truth = truth_expected(use_truth, 0, None, truth_wait_s)
        if use_truth:
            self.create_subscription(String, self.truth_topic, self._on_truth, qos_from(True, 1000), raw=True)
        self.events_pub = self.create_publisher(String, d('events_topic', EVENTS_TOPIC, 'Event records (JSON).',
                                                          read_only=True), record_qos())
        self.frames = {s: getattr(self.pipeline.objects['layout'], f'{s}_frame_id') for s in SENSORS}
        self.wave_pubs = {(s, k): self.create_publisher(PointCloud2, waveform_topic(s, k), record_qos(WAVEFORM_DEPTH))
                          for s in SENSORS for k in ('predicted', 'measured')}
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, qos_from(True, 10))
        self.decode_errors: Dict[str, int] = {s: 0 for s in SENSORS}
        self.last_error: Dict[str, str] = {s: '' for s in SENSORS}
        self.imu_unmarked: Dict[str, int] = {s: 0 for s in SENSORS}
        self.last_input = time.monotonic()
        self.pending_input = False
        self.events = 0
        self.create_timer(0.02, self._on_timer)
        self.create_timer(period, self._publish_diagnostics)
        self.get_logger().info(f'impact pipeline ready: racket {presets.racket}, support {support}')

    @staticmethod
    def _detector_config(d) -> DetectorConfig:
        """The live detector's settings from the node's parameters (``d`` declares one)."""
        return DetectorConfig(
            clock='watermark',
            watermark_lag_s=d('sensor_lag_tolerance_s', 2.0, 'How far (wall time) one sensor may lag the others '
                              'before its windows are cut without it (s).', lo=0.05, hi=30.0, read_only=True),
            buffer_s=d('buffer_s', 4.0, 'Samples kept per sensor (s); must cover the lag tolerance.', lo=1.0,
                       hi=60.0, read_only=True),
            pre_trigger_s=d('pre_trigger_s', 0.010, 'Window before the onset (s).', lo=0.001, hi=0.1, read_only=True),
            post_trigger_s=d('post_trigger_s', 0.050, 'Window after the onset (s).', lo=0.01, hi=0.5, read_only=True),
            refractory_s=d('refractory_s', 0.3, 'Dead time after an impact (s).', lo=0.01, hi=5.0, read_only=True),
            threshold_ratio=d('threshold_ratio', 8.0, 'Trigger level over the adaptive noise floor.', lo=2.0,
                              hi=1000.0, read_only=True),
            max_wait_s=d('max_wait_s', 0.25, 'Longest wait for a lagging sensor before flagging it (s).', lo=0.0,
                         hi=10.0, read_only=True),
        )

    def _apply_scheduling(self, d) -> None:
        """SCHED_FIFO for this process's threads when ``realtime_priority`` > 0 and allowed."""
        self.scheduling = apply_realtime_priority(d(
            'realtime_priority', 0, 'SCHED_FIFO priority of every thread of this node and of its child '
            'processes (0: normal scheduling). Keeps the event latency when other programs load the cores; '
            'needs root, CAP_SYS_NICE or an rtprio limit, else a warning and normal scheduling.',
            lo=0, hi=MAX_PRIORITY, read_only=True))
        if self.scheduling.requested and not self.scheduling.applied:
            self.get_logger().warn(self.scheduling.describe())
        elif self.scheduling.applied:
            self.get_logger().info(self.scheduling.describe())

    def _start_pipeline(self, d, recipe: PipelineRecipe):
        """The pipeline child process (or, with ``child_process`` false, the pipeline in this
        process) warmed up; returns what runs the stages (the child or the pipeline)."""
        self.child = None
        if d('child_process', True, 'Run the inverse estimate and the record in a child process (its own '
             'interpreter, another core); false: in a thread of this node.', read_only=True):
            self.child = PipelineProcess(recipe, on_failure=self._on_child_failure)
        self.pipeline = self.child.fallback if self.child else recipe.build()
        if not (self.child and self.child.in_child):
            self.pipeline.warm_up()   # the child warms its own pipeline up before it is ready
        return self.child or self.pipeline

    def _subscribe_sensors(self, d) -> None:
        """One raw subscription per sensor, with its topic, encoding and QoS parameters."""
        depth = d('qos_depth', 0, 'History depth of sensor subscriptions (0: 1000 for block, 20000 for imu).',
                  lo=0, hi=100000, read_only=True)
        reliable = d('qos_reliable', True, 'Reliable (true) or best-effort (false) sensor QoS.', read_only=True)
        self.decoders = {}
        self.unstamped: Dict[str, int] = {s: 0 for s in SENSORS}
        self.imu_sensors = set()
        self.subs = []
        for sensor in SENSORS:
            topic = d(f'{sensor}_topic', SENSOR_TOPICS[sensor], f'{sensor} accelerometer topic.', read_only=True)
            encoding = d(f'{sensor}_encoding', 'block', f'{sensor} stream encoding.', choices=ENCODINGS,
                         read_only=True)
            self.decoders[sensor] = DECODERS[encoding]
            if encoding == 'imu':
                self.imu_sensors.add(sensor)
            qos = qos_from(reliable, sensor_depth(depth, encoding))
            self.subs.append(self.create_subscription(MSG_CLASSES[encoding], topic,
                                                      lambda raw, s=sensor: self._on_sensor(s, raw), qos, raw=True))

    def _on_sensor(self, sensor: str, raw: bytes) -> None:
        """Decode one message, push it and emit any impact whose window closed."""
        try:
            block = self.decoders[sensor](raw, sensor)
            if block.stamp_ns == 0:
                self.unstamped[sensor] += 1
            if sensor in self.imu_sensors:
                orientation, gyro, accel = encodings.imu_covariance_markers(raw)
                if accel == -1.0:
                    raise encodings.EncodingError('Imu linear_acceleration marked absent (covariance[0] = -1)')
                if orientation != -1.0 or gyro != -1.0:
                    self.imu_unmarked[sensor] += 1
        except encodings.EncodingError as exc:
            self.decode_errors[sensor] += 1
            self.last_error[sensor] = str(exc)
            return
        self.last_input = time.monotonic()
        if self.first_input is None:
            self.first_input = self.last_input
        self.pending_input = True
        self.detector.push(block)
        if sensor == 'grip' or len(block) > 1:
            self._emit(self.detector.poll())

    def _on_truth(self, raw: bytes) -> None:
        try:
            record = json.loads(encodings.decode_string(raw))
        except (ValueError, encodings.EncodingError):
            record = None
        if not self.worker.add_truth(record):
            self.get_logger().warning('ignored a malformed truth record')

    def _on_timer(self) -> None:
        """Poll for timed-out sensors; flush when the input has gone quiet."""
        since = None if self.first_input is None else time.monotonic() - self.first_input
        self.worker.expect_truth = truth_expected(self.use_truth, self.count_publishers(self.truth_topic), since,
                                                  self.worker.truth_wait_s)
        self._emit(self.detector.poll())
        if self.pending_input and time.monotonic() - self.last_input > self.idle_flush_s:
            self.pending_input = False
            self._emit(self.detector.flush())

    def _emit(self, windows) -> None:
        """Hand early windows, then detected windows to the worker (it holds each briefly for its truth record)."""
        early = self.detector.take_early()
        if early:
            self.worker.submit_early(early)
        if windows:
            self.worker.submit(windows)

    def _on_child_failure(self, reason: str) -> None:
        self.get_logger().warning(f'no child process for the pipeline ({reason}); running it in a thread of this node')

    def _on_process_error(self, exc: BaseException) -> None:
        self.get_logger().error(f'an impact could not be processed ({type(exc).__name__}: {exc}); dropped')

    def _publish(self, result: ImpactResult) -> None:
        """Publish one result (called in the worker's thread; rclpy publishers are thread-safe)."""
        event = result.event
        self.events_pub.publish(encodings.encode_string(result.event_json()))
        self.events += 1
        if self.publish_waveforms:
            for sensor, wave in result.waveforms.items():
                for kind in ('measured', 'predicted'):
                    self.wave_pubs[(sensor, kind)].publish(
                        waveform_raw(sensor, self.frames[sensor], event['onset_ns'], wave['t_s'], wave[kind]))
        self.get_logger().debug(f'impact {event["impact_id"]} published')

    def _publish_diagnostics(self) -> None:
        """One DiagnosticArray: a status per sensor input and one for the processing."""
        stats = self.detector.stats()
        array = DiagnosticArray()
        array.header.stamp = self.get_clock().now().to_msg()
        array.status = [self._sensor_status(sensor, st) for sensor, st in stats['sensors'].items()]
        array.status.append(self._processing_status(stats))
        self.diag_pub.publish(array)

    def _sensor_status(self, sensor: str, st: dict) -> DiagnosticStatus:
        """A sensor input's health: STALE without data or when stale, WARN with problems
        (gaps, NaN, saturation, duplicates, out-of-order blocks, clock jumps, undecodable
        messages, a rate too low for the contact, Imu messages without REP-145 markers)."""
        status = DiagnosticStatus(name=f'impact_predictor: {sensor} input', hardware_id=self.frames[sensor])
        problems = []
        if st['samples_received'] == 0:
            problems.append('no data yet')
        elif st['stale']:
            problems.append('stale')
        if self.decode_errors[sensor]:
            problems.append(f'{self.decode_errors[sensor]} undecodable: {self.last_error[sensor]}')
        for key in ('gaps', 'nonfinite', 'saturated', 'duplicates', 'out_of_order_blocks', 'clock_jumps'):
            if st[key]:
                problems.append(f'{key} {st[key]}')
        rate = st['nominal_rate_hz']
        if rate is not None and rate < MIN_FIDELITY_RATE_HZ:
            problems.append(f'rate {rate:.0f} Hz below {MIN_FIDELITY_RATE_HZ:.0f} Hz (events flagged '
                            'low_sample_rate)')
        if self.unstamped[sensor] > 1:   # a session clock starting at 0 stamps its first message 0
            problems.append(f'{self.unstamped[sensor]} messages without a header stamp (0): their samples cannot be '
                            'aligned live (stamp them in the driver; offline analysis of a recorded bag stamps them '
                            'from its receive times)')
        if self.imu_unmarked[sensor]:
            problems.append(f'{self.imu_unmarked[sensor]} Imu messages without the REP-145 absent markers '
                            '(orientation/gyro covariance[0] != -1): only linear_acceleration used')
        status.level = DiagnosticStatus.STALE if st['stale'] or not st['samples_received'] else (
            DiagnosticStatus.WARN if problems else DiagnosticStatus.OK)
        status.message = '; '.join(problems) or 'ok'
        status.values = [KeyValue(key=k, value=str(v)) for k, v in st.items()]
        status.values.append(KeyValue(key='decode_errors', value=str(self.decode_errors[sensor])))
        status.values.append(KeyValue(key='imu_without_rep145_markers', value=str(self.imu_unmarked[sensor])))
        status.values.append(KeyValue(key='messages_without_stamp', value=str(self.unstamped[sensor])))
        return status

    def _processing_status(self, stats: dict) -> DiagnosticStatus:
        """The processing's health: events, pending impacts, errors, the pipeline child and its
        helper, scheduling, and the per-impact timing (s)."""
        timing = self.worker.timing_stats()
        errors = self.worker.errors
        status = DiagnosticStatus(name='impact_predictor: processing', hardware_id='impact_predictor',
                                  level=DiagnosticStatus.WARN if errors else DiagnosticStatus.OK,
                                  message=f'{errors} impacts failed to process' if errors else 'ok')
        child = self.child if self.child and self.child.in_child else None   # its process ids, when it runs
        status.values = [KeyValue(key='events', value=str(self.events)),
                         KeyValue(key='impacts_pending', value=str(stats['impacts_pending'] + self.worker.outstanding)),
                         KeyValue(key='processing_errors', value=str(errors)),
                         KeyValue(key='early_estimates_used', value=str(self.worker.prepared_used)),
                         KeyValue(key='early_estimate_errors', value=str(self.worker.prepare_errors)),
                         KeyValue(key='pipeline_in_child_process', value=str(child is not None)),
                         KeyValue(key='child_process_failure', value=(self.child.failed or '') if self.child else ''),
                         KeyValue(key='pipeline_child_pid', value=_pid_text(child and child.pid)),
                         KeyValue(key='prediction_helper_pid', value=_pid_text(child and child.helper_pid)),
                         KeyValue(key='scheduling', value=scheduling_of(0)),
                         KeyValue(key='pipeline_child_scheduling', value=_scheduling_text(child and child.pid)),
                         KeyValue(key='realtime_priority_error', value=self.scheduling.error)]
        status.values += [KeyValue(key=key, value='None' if value is None else f'{value:.6f}')
                          for key, value in (('processing_median_s', timing['process_median_s']),
                                             ('processing_p99_s', timing['process_p99_s']),
                                             ('stages_wall_median_s', timing['stages_wall_median_s']),
                                             ('stages_cpu_median_s', timing['stages_cpu_median_s']),
                                             ('detect_to_publish_median_s', timing['delay_median_s']),
                                             ('detect_to_publish_p99_s', timing['delay_p99_s']),
                                             ('detect_to_publish_max_s', timing['delay_max_s']))]
        status.values += [KeyValue(key='invalid_blocks', value=str(stats['invalid_blocks'])),
                          KeyValue(key='truth_records_rejected', value=str(self.worker.truth_rejected)),
                          KeyValue(key='too_slow_to_detect', value=','.join(stats['too_slow_to_detect']))]
        return status

    def close(self) -> None:
        """End of life: resolve whatever is still pending so nothing is lost."""
        try:
            self._emit(self.detector.flush())
        except Exception as exc:  # noqa: BLE001 - shutting down; report, do not mask the exit
            self.get_logger().error(f'flush at shutdown failed: {exc}')
        if not self.worker.close():
            self.get_logger().error('impacts still being processed at shutdown were lost')
        if self.child is not None:
            self.child.close()


def _pid_text(pid: Optional[int]) -> str:
    """A process id as a diagnostics value ('' for none)."""
    return '' if pid is None else str(pid)


def _scheduling_text(pid: Optional[int]) -> str:
    """A process's scheduling policy and priority as a diagnostics value ('' for none or gone)."""
    try:
        return '' if pid is None else scheduling_of(pid)
    except OSError:
        return ''


def main(args: Optional[List[str]] = None) -> int:
    """Entry point of ``impact_predictor``.

    The interpreter's thread switch interval is lowered to ``SWITCH_INTERVAL_S``: the worker
    thread that talks to the pipeline's child waits for the interpreter lock each time a
    pipe read returns, while the executor thread decoding the streams holds it; at the
    default 5 ms a call to the child cost 17 ms of such waits against a busy thread, 4 ms at 1 ms.
    """
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    return run_node(ImpactPredictor, args)


if __name__ == '__main__':
    raise SystemExit(main())
