"""Sensor mounting: which axis of a sensor's own frame is the racket's shock axis.

The pipeline works in the racket convention of DESIGN.md: the shock axis
(face normal, positive along the incoming ball's travel) is z. A lab may
mount an accelerometer with another of its axes, or the opposite sign, on the
face normal. The sensor layout names that axis per sensor (``'+z'`` is the
convention itself; ``'-x'`` means the sensor's -x points along the ball's
travel), and every block is turned into the racket convention before
detection: a proper rotation by a signed permutation of the axes (the two
other axes keep their cyclic order, so the frame stays right-handed), one
vectorised gather and multiply per block. Detection, the onset, the estimate
and the records then see the same numbers as from a sensor mounted the
conventional way. Pure numpy.
"""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np

from racket_impact_ros.model.properties import SHOCK_AXIS_CHOICES, SensorLayout

__all__ = ['SHOCK_AXIS_CHOICES', 'mounted_shock_axes', 'racket_from_sensor', 'rotation_matrix']

_INDEX = {'x': 0, 'y': 1, 'z': 2}


def racket_from_sensor(shock_axis: str) -> Tuple[np.ndarray, np.ndarray]:
    """(index (3,), sign (3,)) such that ``accel[:, index] * sign`` is a sensor's (N, 3)
    acceleration (m/s^2) in the racket convention, for a sensor whose signed axis
    ``shock_axis`` (one of SHOCK_AXIS_CHOICES) lies along the shock axis."""
    if shock_axis not in SHOCK_AXIS_CHOICES:
        raise ValueError(f'shock axis must be one of {", ".join(SHOCK_AXIS_CHOICES)}, got {shock_axis!r}')
    a = _INDEX[shock_axis[1]]
    s = 1.0 if shock_axis[0] == '+' else -1.0
    # rows of the rotation: racket x, y, z = s e_b, e_c, s e_a with (a, b, c) cyclic
    index = np.array([(a + 1) % 3, (a + 2) % 3, a])
    sign = np.array([s, 1.0, s], dtype=np.float32)
    return index, sign


def rotation_matrix(shock_axis: str) -> np.ndarray:
    """The 3 x 3 rotation R with v_racket = R v_sensor (for tests and documentation)."""
    index, sign = racket_from_sensor(shock_axis)
    r = np.zeros((3, 3))
    r[np.arange(3), index] = sign
    return r


def mounted_shock_axes(layout: SensorLayout) -> Dict[str, str]:
    """{sensor: its signed axis on the shock axis} of the layout's sensors not mounted with +z there."""
    return layout.per_sensor_changes('_shock_axis')
