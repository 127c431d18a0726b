"""Rigid swing kinematics in the sensor frames: centripetal, tangential, gravity, idle sway.

The arm-racket line rotates about the shoulder in a horizontal plane; a sensor
at distance R from the shoulder along the line reads (sensor frame, CONTRACTS):
x = -omega^2 R (centripetal, towards the shoulder), z = -alpha R (the swing
moves the racket along -z; forward swing alpha > 0, follow-through alpha < 0),
plus gravity for the line tilted by delta below horizontal and the face rolled
by rho: f_x = -g sin(delta), f_y = g cos(delta) cos(rho), f_z = -g cos(delta) sin(rho).
"""
from __future__ import annotations

from typing import Sequence, Tuple

import numpy as np
from scipy.interpolate import PchipInterpolator

from racket_impact_ros.sim.parameters import SwingModel
from racket_impact_ros.sim.sensors import G0


class SwingTrack:
    def __init__(self, impacts: Sequence[Tuple[float, float]], model: SwingModel, duration_s: float, seed: int):
        """impacts: (impact time s, angular velocity at impact rad/s) per stroke."""
        self.model = model
        self.impacts = sorted((float(t), float(w)) for t, w in impacts)
        self._impact_times_s = np.array([t for t, _ in self.impacts], dtype=float)
        tf, td = model.forward_swing_s, model.follow_through_s
        keys = {0.0: 0.4}
        for t, _ in self.impacts:
            keys[t - tf - 0.3] = 0.4
            keys[t - tf] = 1.0
            keys[t] = 0.0
            keys[t + td] = -1.0
            keys[t + td + 0.5] = 0.4
        keys[max(duration_s, max(keys) + 1.0)] = 0.4
        xs = np.array(sorted(keys))
        ys = np.array([keys[x] for x in xs])
        good = np.concatenate(([True], np.diff(xs) > 1e-6))
        self._tilt = PchipInterpolator(xs[good], ys[good], extrapolate=True)
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), 11])))
        self._idle_f = model.idle_motion_hz * rng.uniform(0.5, 1.5, (3, 3))
        self._idle_p = rng.uniform(0, 2 * np.pi, (3, 3))
        self._idle_a = model.idle_motion_mps2 * np.sqrt(2.0 / 3.0)

    def _impacts_near(self, t: np.ndarray) -> Sequence[Tuple[float, float]]:
        """The strokes whose forward swing or follow-through overlaps the times ``t`` (s); the
        others contribute exactly nothing to them (a chunk's cost must not grow with the
        session's number of strokes)."""
        if t.size == 0:
            return []
        tf, td = self.model.forward_swing_s, self.model.follow_through_s
        i0 = int(np.searchsorted(self._impact_times_s, float(t.min()) - td, side='left'))
        i1 = int(np.searchsorted(self._impact_times_s, float(t.max()) + tf, side='right'))
        return self.impacts[i0:i1]

    def omega_alpha(self, t: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Angular velocity (rad/s) and acceleration (rad/s^2) of the swing at times ``t`` (s)."""
        t = np.asarray(t, dtype=float)
        w = np.zeros_like(t)
        a = np.zeros_like(t)
        tf, td = self.model.forward_swing_s, self.model.follow_through_s
        for ti, wi in self._impacts_near(t):
            f = (t >= ti - tf) & (t < ti)
            u = (t[f] - (ti - tf)) / tf
            w[f] += wi * 0.5 * (1 - np.cos(np.pi * u))
            a[f] += wi * np.pi / (2 * tf) * np.sin(np.pi * u)
            b = (t >= ti) & (t < ti + td)
            u = (t[b] - ti) / td
            w[b] += wi * 0.5 * (1 + np.cos(np.pi * u))
            a[b] -= wi * np.pi / (2 * td) * np.sin(np.pi * u)
        return w, a

    def specific_force(self, t: np.ndarray, radius_m: float, phase: int = 0) -> np.ndarray:
        """(N, 3) specific force (m/s^2) at a sensor ``radius_m`` from the shoulder."""
        t = np.asarray(t, dtype=float)
        w, a = self.omega_alpha(t)
        m = self.model
        delta = np.radians(m.tilt_at_impact_deg + m.tilt_swing_deg * self._tilt(t))
        rho = np.radians(m.face_roll_deg)
        out = np.empty((len(t), 3))
        out[:, 0] = -w * w * radius_m - G0 * np.sin(delta)
        out[:, 1] = G0 * np.cos(delta) * np.cos(rho)
        out[:, 2] = -a * radius_m - G0 * np.cos(delta) * np.sin(rho)
        fr, ph = self._idle_f, self._idle_p
        for axis in range(3):
            for j in range(3):
                out[:, axis] += self._idle_a / np.sqrt(3) * np.sin(2 * np.pi * fr[axis, j] * t + ph[axis, j] + phase)
        return out
