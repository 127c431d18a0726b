"""Sensor stamp delays: how late each sensor's stamps are against the motion they record.

The detector aligns the three sensors on their stamps. A sensor whose samples
come out of a causal filter (a MEMS IMU's digital low-pass: a group delay of
a few ms at 500 Hz - 1 kHz output rates, given in its datasheet) or over a link
that stamps them on arrival carries a fixed delay that the stamps do not show.
The sensor layout names it per sensor (``grip_stamp_delay_s``,
``wrist_stamp_delay_s``, ``elbow_stamp_delay_s``; 0 by default, negative for a
sensor stamped early), and every block of that sensor is moved back by it at
push, before detection: windows, onsets, the estimate and the records are on
the corrected (racket) clock, live and offline alike. Pure Python.
"""
from __future__ import annotations

import dataclasses
from typing import Dict

import numpy as np

from racket_impact_ros.model.properties import MAX_STAMP_DELAY_S, SensorLayout
from racket_impact_ros.streams import SampleBlock

__all__ = ['MAX_STAMP_DELAY_S', 'stamp_delays_s', 'in_ns', 'corrected']


def stamp_delays_s(layout: SensorLayout) -> Dict[str, float]:
    """{sensor: its stamp delay (s)} of the layout's sensors whose delay is not zero."""
    return {sensor: float(delay) for sensor, delay in layout.per_sensor_changes('_stamp_delay_s').items()}


def in_ns(delays_s: Dict[str, float]) -> Dict[str, int]:
    """{sensor: delay (ns, rounded)} of the non-zero delays (s) in ``delays_s``."""
    return {sensor: int(round(delay * 1e9)) for sensor, delay in delays_s.items() if delay != 0.0}


def corrected(block: SampleBlock, delay_ns: int) -> SampleBlock:
    """``block`` with its stamp moved back by ``delay_ns`` (ns) onto the racket clock (a block
    whose stamp is not an integer is passed on as it is, for the buffer to reject)."""
    if isinstance(block.stamp_ns, bool) or not isinstance(block.stamp_ns, (int, np.integer)):
        return block
    return dataclasses.replace(block, stamp_ns=int(block.stamp_ns) - delay_ns)
