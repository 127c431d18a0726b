"""Helpers shared by the three nodes: parameter declaration with descriptors
and ranges, QoS from parameters, and the Jazzy-style ``main`` runner.

Everything here is thin glue around rclpy; the physics and signal processing
live in ROS-free modules.
"""
from __future__ import annotations

import signal
import sys
from typing import Any, Callable, List, Optional, Sequence

import rclpy
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from racket_impact_ros.config import ConfigError
from racket_impact_ros.gc_freeze import freeze_startup_objects


class ParameterChoices:
    """Keeps the allowed values of string parameters and refuses others at run time."""

    def __init__(self, node: Node):
        self._choices: dict = {}
        self._read_only: set = set()
        node.add_on_set_parameters_callback(self._check)

    def add(self, name: str, choices: Sequence[str]) -> None:
        """Allow only ``choices`` for string parameter ``name`` from now on."""
        self._choices[name] = tuple(choices)

    def _check(self, params) -> SetParametersResult:
        for param in params:
            allowed = self._choices.get(param.name)
            if allowed is not None and param.value not in allowed:
                return SetParametersResult(
                    successful=False,
                    reason=f'{param.name} = {param.value!r}: must be one of {", ".join(allowed)}')
        return SetParametersResult(successful=True)


def declare(node: Node, name: str, default: Any, description: str, *,
            lo: Optional[float] = None, hi: Optional[float] = None,
            choices: Optional[Sequence[str]] = None, registry: Optional[ParameterChoices] = None,
            read_only: bool = False) -> Any:
    """Declare one parameter with a descriptor (and range) and return its value.

    Out-of-range overrides raise ``InvalidParameterValueException`` naming
    the parameter (rclpy checks the descriptor's range); string choices are
    checked here and by ``registry`` for later changes.
    """
    extra = ''
    descriptor = ParameterDescriptor(description=description, read_only=read_only)
    if lo is not None and hi is not None:
        if isinstance(default, bool):
            raise TypeError(f'{name}: a range makes no sense for a bool')
        if isinstance(default, int):
            descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=0)]
        else:
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
        extra = f' Range [{lo}, {hi}].'
    if choices:
        extra = f' One of: {", ".join(choices)}.'
    descriptor.description = description + extra
    value = node.declare_parameter(name, default, descriptor).value
    if choices:
        if value not in choices:
            raise InvalidParameterValueException(name, value, f'must be one of {", ".join(choices)}')
        if registry is not None:
            registry.add(name, choices)
    return value


def qos_from(reliable: bool, depth: int, transient_local: bool = False) -> QoSProfile:
    """QoS profile for sensor and event topics (reliable by default)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE,
    )


#: Default history depth of the sensor topics per encoding: a block message carries about 10 ms, an Imu
#: message one sample, so a per-sample stream needs far more depth for the same time (20000 = 10 s at 2 kHz;
#: with the block depth, 3 x 2 kHz per-sample streams lose samples whenever an impact is processed).
SENSOR_DEPTH = {'block': 1000, 'imu': 20000}


def sensor_depth(parameter: int, encoding: str) -> int:
    """History depth for a sensor topic: the ``qos_depth`` parameter, or the encoding's default when 0."""
    return int(parameter) if parameter > 0 else SENSOR_DEPTH[encoding]


#: History kept by the per-impact record publishers (events, report records, waveforms).
RECORD_DEPTH = 1000
#: History of the waveform topics (about 20 kB a message at 20 kHz).
WAVEFORM_DEPTH = 100


def record_qos(depth: int = RECORD_DEPTH) -> QoSProfile:
    """QoS of the per-impact record topics (events, report records, waveforms).

    Reliable and transient-local: discovery is asynchronous, so a subscriber
    that the publisher has not matched yet when an impact is published would
    miss it on a volatile topic; with transient-local it receives the last
    ``depth`` records at matching. Volatile subscribers stay compatible (they
    get no history).
    """
    return qos_from(True, depth, transient_local=True)


def run_node(factory: Callable[[], Node], args: Optional[List[str]] = None, use_events_executor: bool = True) -> int:
    """Create, spin and tear down one node the way ros2/demos (jazzy) does.

    SIGINT and SIGTERM end the spin loop between callbacks (never in the
    middle of one), then ``node.close()`` (if any) runs: pending work is
    flushed and files are closed. Parameter and config errors at start print
    one line and return 2. Once started, the objects alive are frozen out of the
    garbage collector's passes (``racket_impact_ros.gc_freeze``).
    """
    stop = {'requested': False}

    def request_stop(signum, frame):  # noqa: ARG001 - signal handler signature
        stop['requested'] = True

    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    previous = {sig: signal.signal(sig, request_stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    node = None
    code = 0
    try:
        node = factory()
        if use_events_executor:
            from rclpy.experimental import EventsExecutor

            executor = EventsExecutor()
        else:
            from rclpy.executors import SingleThreadedExecutor

            executor = SingleThreadedExecutor()
        executor.add_node(node)
        freeze_startup_objects()
        while rclpy.ok() and not stop['requested'] and not getattr(node, 'done', False):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (InvalidParameterValueException, ParameterException, ConfigError, ValueError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            closer = getattr(node, 'close', None)
            if closer is not None:
                closer()
            node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return code
