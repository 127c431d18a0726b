"""Runs a whole session as separate node processes on one ROS domain.

Used by ``racket-impact live`` and ``racket-impact replay``: starts
``shock_report`` and ``impact_predictor`` (and ``accel_stream`` unless the
sensors are real topics), listens to the reports and diagnostics in this
process to print a line per impact and progress, stops every process
cleanly when the source is exhausted or on Ctrl-C, and prints the summary.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional

from racket_impact_ros.errors import UserError
from racket_impact_ros.report import SessionStats, impact_line

#: Longest wait (s) for the nodes to end after SIGINT before they are killed (shock_report writes the
#: session folder as it ends; 5 s was seen to run out on a loaded 2-core machine).
STOP_TIMEOUT_S = 15.0
#: After the source ended: stop once every event has its report and nothing arrived for this long (s) ...
SETTLE_QUIET_S = 3.0
#: ... or, when a report never arrives here, after this long without any event or report (s).
SETTLE_GIVE_UP_S = 20.0


@dataclass
class SessionSpec:
    """What to run: source ('sim', 'bag' or 'topics') and each node's parameters."""

    source: str
    out_dir: Path
    stream_params: Dict[str, object] = field(default_factory=dict)
    impact_params: Dict[str, object] = field(default_factory=dict)
    report_params: Dict[str, object] = field(default_factory=dict)
    params_file: Optional[str] = None
    duration_s: float = 0.0
    quiet: bool = False
    progress_s: float = 5.0


def settle_verdict(events: int, reports: int, quiet_s: float) -> Optional[str]:
    """Whether a session whose source has ended is over: 'settled' once every event seen has its report
    and nothing arrived for SETTLE_QUIET_S, 'gave_up' after SETTLE_GIVE_UP_S without any event or report
    (a report that never reached the listener must not keep the session open), else None (keep waiting).
    quiet_s: time since the last event or report (s)."""
    if reports >= events and quiet_s > SETTLE_QUIET_S:
        return 'settled'
    if quiet_s > SETTLE_GIVE_UP_S:
        return 'gave_up'
    return None


def node_command(name: str, params: Dict[str, object], params_file: Optional[str]) -> List[str]:
    """The command line of node ``name`` (``python -m racket_impact_ros.nodes NAME``: its spawned
    processes do not import the node's module again, see ``nodes.entry_points``)."""
    args = [sys.executable, '-m', 'racket_impact_ros.nodes', name, '--ros-args', '--log-level', 'warn']
    if params_file:
        args += ['--params-file', params_file]
    for key, value in params.items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        args += ['-p', f'{key}:={value}']
    return args


def _relay(proc: subprocess.Popen) -> None:
    """Copy a node's stderr to ours, keeping its one-line start error (``error: ...``) aside."""
    for line in proc.stderr:
        if line.startswith('error: ') and proc.start_error is None:
            proc.start_error = line[len('error: '):].strip()
            continue
        sys.stderr.write(line)
    proc.stderr.close()


def _die_with_runner() -> None:
    """In the child before exec (Linux): SIGTERM when the runner dies, even by SIGKILL, so that no
    node is left running on the domain; SIGTERM stops a node cleanly (recording closed)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))   # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _start(name: str, params: Dict[str, object], params_file: Optional[str]) -> subprocess.Popen:
    proc = subprocess.Popen(node_command(name, params, params_file), stdin=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, errors='replace',
                            env=dict(os.environ, PYTHONUNBUFFERED='1'), start_new_session=True,
                            preexec_fn=_die_with_runner if sys.platform.startswith('linux') else None)
    proc.start_error = None
    proc.relay = threading.Thread(target=_relay, args=(proc,), daemon=True)
    proc.relay.start()
    return proc


class StartError(UserError):
    """A node refused its parameters at start (exit code 2): one line naming the node and the file."""


def _start_error(name: str, proc: subprocess.Popen, params_file: Optional[str]) -> StartError:
    proc.relay.join(timeout=2.0)
    reason = proc.start_error or 'invalid parameters'
    where = f' (parameters from {params_file})' if params_file else ''
    return StartError(f'{name} refused its parameters{where}: {reason}')


def _check(processes: Dict[str, subprocess.Popen], params_file: Optional[str]) -> None:
    """Raise when a node refused its parameters (exit 2) or ended abnormally."""
    for name, proc in processes.items():
        code = proc.poll()
        if code == 2:
            raise _start_error(name, proc, params_file)
        if code not in (None, 0):
            raise RuntimeError(f'{name} exited with code {code}')


def _stop(processes: Dict[str, subprocess.Popen], signum: int = signal.SIGINT) -> Dict[str, int]:
    """Send ``signum`` (SIGINT: the nodes' orderly shutdown) to every still-running process,
    wait, then kill stragglers; exit codes. A session aborted at start uses SIGTERM: a node
    still importing its modules then ends silently, where SIGINT would make it print a
    KeyboardInterrupt traceback into the one-line error (the nodes handle both alike once up)."""
    for proc in processes.values():
        if proc.poll() is None:
            proc.send_signal(signum)
    deadline = time.monotonic() + STOP_TIMEOUT_S
    codes = {}
    for name, proc in processes.items():
        try:
            codes[name] = proc.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            proc.kill()
            codes[name] = proc.wait()
    return codes


class _Listener:
    """In-process rclpy node that prints reports and progress."""

    def __init__(self, quiet: bool):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from std_msgs.msg import String

        from racket_impact_ros.derived import REPORT_TOPIC
        from racket_impact_ros.nodes.common import qos_from, record_qos
        from racket_impact_ros.streams import EVENTS_TOPIC

        rclpy.init(args=[])
        self.rclpy = rclpy
        self.node = rclpy.create_node('racket_impact_session')
        self.quiet = quiet
        self.stats = SessionStats()
        self.events = 0
        self.last_activity = time.monotonic()
        self.diagnostics: Dict[str, Dict[str, str]] = {}
        self.node.create_subscription(String, REPORT_TOPIC, self._on_report, record_qos())
        self.node.create_subscription(String, EVENTS_TOPIC, self._on_event, record_qos())
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diag, qos_from(True, 10))
        self.ready = lambda: (self.node.count_publishers(REPORT_TOPIC) > 0
                              and self.node.count_publishers(EVENTS_TOPIC) > 0)

    def _on_event(self, msg) -> None:
        self.events += 1
        self.last_activity = time.monotonic()

    def _on_report(self, msg) -> None:
        report = json.loads(msg.data)
        self.stats.add(report)
        self.last_activity = time.monotonic()
        if not self.quiet:
            print(impact_line(report), flush=True)

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            self.diagnostics[status.name] = {kv.key: kv.value for kv in status.values}

    def spin_for(self, seconds: float) -> None:
        """Handle incoming reports, events and diagnostics for ``seconds`` (s)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.rclpy.spin_once(self.node, timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def progress(self, elapsed: float) -> str:
        """Progress line at ``elapsed`` (s): impacts, reports, input rate per sensor (Hz) and samples
        missing or dropped so far."""
        rates = []
        drops = 0
        for name, values in sorted(self.diagnostics.items()):
            if name.endswith(' input'):
                sensor = name.split(': ')[1].split(' ')[0]
                rate = values.get('rate_hz', 'None')
                rates.append(f'{sensor} {float(rate):.0f} Hz' if rate not in ('None', '') else f'{sensor} --')
                drops += int(values.get('missing_samples', 0) or 0) + int(values.get('out_of_order_dropped', 0) or 0)
        return (f'[{elapsed:6.1f} s] impacts {self.events}, reports {len(self.stats.reports)}; '
                f'{", ".join(rates) or "no sensor data yet"}; missing/dropped samples {drops}')

    def close(self) -> None:
        """Destroy the listener node and shut rclpy down."""
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def run_session(spec: SessionSpec) -> int:
    """Run the session; returns 0 when every process ended cleanly."""
    spec.out_dir.mkdir(parents=True, exist_ok=True)
    listener = _Listener(spec.quiet)
    processes: Dict[str, subprocess.Popen] = {}
    started = time.monotonic()
    interrupted = False
    try:
        processes['shock_report'] = _start('shock_report', spec.report_params, spec.params_file)
        processes['impact_predictor'] = _start('impact_predictor', spec.impact_params, spec.params_file)
        if spec.source != 'topics':
            subscribers = 2 if spec.report_params.get('record_dir') else 1
            processes['accel_stream'] = _start('accel_stream', dict(spec.stream_params, wait_for_subscribers=subscribers,
                                                                    wait_timeout_s=120.0),
                                               spec.params_file)
        while not listener.ready():  # the nodes build their models first; time starts when they are up
            listener.spin_for(0.2)
            _check(processes, spec.params_file)
        if spec.source == 'topics':
            started = time.monotonic()
            if not spec.quiet:
                print('impact_predictor and shock_report are up: listening to the sensor topics', flush=True)
        last_progress = time.monotonic()
        while True:
            listener.spin_for(0.2)
            now = time.monotonic()
            _check(processes, spec.params_file)
            if now - last_progress >= spec.progress_s and not spec.quiet:
                print(listener.progress(now - started), flush=True)
                last_progress = now
            if spec.duration_s and now - started >= spec.duration_s and spec.source == 'topics':
                break
            stream = processes.get('accel_stream')
            if stream is not None and stream.poll() is not None:
                if stream.returncode != 0:
                    raise RuntimeError(f'accel_stream exited with code {stream.returncode}')
                verdict = settle_verdict(listener.events, len(listener.stats.reports), now - listener.last_activity)
                if verdict == 'gave_up':
                    print(f'warning: {listener.events - len(listener.stats.reports)} of {listener.events} '
                          f'reports did not reach this listener in {SETTLE_GIVE_UP_S:.0f} s; the session '
                          'folder has every report shock_report made', file=sys.stderr)
                if verdict is not None:
                    break
    except KeyboardInterrupt:
        interrupted = True
        print('\ninterrupted: stopping the session', file=sys.stderr)
    except StartError:
        _stop(processes, signal.SIGTERM)
        listener.close()
        raise
    except RuntimeError as exc:
        print(f'error: {exc}', file=sys.stderr)
        _stop(processes)
        listener.close()
        return 1
    codes = _stop(processes)
    listener.spin_for(0.5)
    summary = listener.stats.summary()
    listener.close()
    print_summary(summary, spec.out_dir, time.monotonic() - started)
    bad = {name: code for name, code in codes.items() if code not in (0, -signal.SIGINT, 130)}
    if bad:
        print(f'warning: processes ended with {bad}', file=sys.stderr)
    return 130 if interrupted else (1 if bad else 0)


def print_summary(summary: dict, out_dir: Path, elapsed_s: float) -> None:
    """The session summary block printed at the end of live/replay."""
    def stat(key: str, spec: str = '.3f') -> str:
        value = summary[key]
        if value['mean'] is None:
            return '--'
        return f"{value['mean']:{spec}} +- {value['std']:{spec}} (n={value['n']})"
    print('== session summary')
    print(f"impacts reported       {summary['impacts']} (with prediction {summary['with_prediction']})")
    print(f"rebound coefficient e  {stat('e')}")
    print(f"ball speed out (m/s)   {stat('ball_speed_out_mps', '.2f')}")
    print(f"wrist peak meas (m/s2) {stat('wrist_peak_measured_mps2', '.0f')}")
    print(f"wrist peak pred (m/s2) {stat('wrist_peak_predicted_mps2', '.0f')}")
    print(f"location error (m)     {stat('location_error_m', '.4f')}")
    print(f"speed error (rel)      {stat('relative_speed_error_rel', '.3f')}")
    if summary['flags']:
        print('flags                  ' + ', '.join(f'{k} x{v}' for k, v in sorted(summary['flags'].items())))
    print(f'session folder         {out_dir} ({elapsed_s:.1f} s)')
