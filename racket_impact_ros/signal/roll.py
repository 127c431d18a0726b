"""Off-axis hits: the racket's roll about its long axis, read on the grip sensor (pure numpy).

The paper's model is one-dimensional: the ball hits the long axis, and the
racket's apparent mass there is the reduced mass M_r of Eq 23. A ball that
hits ``y`` off the axis also turns the racket about its long axis (roll
inertia I_roll, the racket's "twistweight"); for a rigid racket that adds
y^2 / I_roll to 1 / M_r, so the same relative speed gives a smaller impulse and
an inverse fit that ignores the roll reads the speed low (on the simulator's
sessions by about 26 y^2, y in m: 1.3 % at 22 mm, 6.5 % at 50 mm).

A grip accelerometer mounted ``h`` from the long axis on the face-normal (+z)
side sees the roll as a tangential acceleration on its y axis, a_y = -h d(omega)/dt
(x along the long axis towards the tip, z the shock axis, y = z x x: the frame
of DESIGN.md; a roll omega > 0 moves the face's +y side along +z). So

* ``omega(t)`` is the integrated a_y (its pre-impact linear baseline, the swing,
  removed) over -h;
* the hand holds the handle through soft tissue and takes the roll up after the
  contact (tens of Hz: on the simulator's hand the roll rate 3 ms after the
  contact is down to about 0.6 of the racket's own). Modelled as a roll inertia
  I_h on a torsional spring (Omega^2 = k (1 / I_roll + 1 / I_h)), a half-sine
  roll torque y F(t) of duration T leaves the racket rolling at

      omega(t) = y J / (I_roll + I_h) [1 + (I_h / I_roll) g(Omega T) cos(Omega (t - T / 2))]

  after the contact, g(u) = cos(u / 2) / (1 - (u / pi)^2) the half-sine's
  spectrum over J. ``held_roll_fit`` fits A + B cos(Omega (t - T / 2)) over
  ``ROLL_WINDOW_S`` after the contact (a grid in Omega, A and B by linear least
  squares; the window averages the frame's torsional modes, hundreds of Hz),
  so I_h / I_roll = B / (A g) and the racket's own roll rate from the impulse
  is omega_0 = A (1 + I_h / I_roll);
* the lateral offset is y = I_roll omega_0 / J (m);
* the energy the roll takes from the ball, as an extra compliance
  delta = 2 (work of the roll torque) / J^2 = y^2 / (I_roll + I_h) [1 + (I_h / I_roll) g^2]
  (1/kg; y^2 / I_roll for a free racket or a slow hand); the impulse per relative
  speed is then smaller by 1 + delta mu (mu = m_B M_r / (m_B + M_r), the
  ball-racket reduced mass), and the fitted speed is larger by that factor.

On the simulator's hand (which also has a pronation spring to the body and a
torsionally flexible handle) y reads 0.8 of the true offset; a hand that rolls
exactly as modelled is read to 0.2 % (``test/signal/test_roll.py``).

Needs I_roll (racket preset ``roll_inertia_kgm2``) and h (layout
``grip_sensor_height_m``); 0 in either turns the correction off. An offset read
beyond the face's half width (``max_offset_m``) is no ball on the strings: the y
axis then carries something else (a sensor turned about its shock axis, the
frame's in-plane vibration, a knock on the handle), and the correction is
rejected (speed factor 1, compliance 0, ``rejected`` = REJECTED_BEYOND_FACE, the
estimate flagged so).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Dict, Optional, Tuple

import numpy as np

from racket_impact_ros.signal.estimate import Estimate
from racket_impact_ros.signal.window_math import clipped_samples

#: how long after the contact the held roll's response is fitted over (s)
ROLL_WINDOW_S = 0.010
#: the pre-impact baseline ends this long before the onset (s)
BASELINE_GUARD_S = 0.0005
#: fewest samples in the baseline and in the window after the contact
MIN_SAMPLES = 4
#: the correction's own 1-sigma, as a fraction of the speed change it makes (the fit does not
#: follow the impulse alone: on the simulator's hits it over-corrects by about 15 %, in the
#: predictor's own world the fit reads off-axis hits high)
CORRECTION_SIGMA_FRACTION = 0.5
#: ``RollCorrection.rejected`` (and the estimate's flag) for an offset read beyond the face
REJECTED_BEYOND_FACE = 'roll_beyond_face'


@dataclass(frozen=True)
class RollCorrection:
    """The roll read on the grip and what it does to the fitted speed.

    roll_rate_radps: the racket's own roll rate from the impulse, omega_0 (rad/s, + turns the
    face's +y side along +z);
    lateral_offset_m: I_roll omega / J (m along y);
    roll_energy_j: the work of the roll torque, delta J^2 / 2 (J); compliance_per_kg: delta
    (1/kg, what the predictor adds to 1 / M_r, ``Predictor.predict``); speed_factor:
    1 + delta mu (>= 1); hand_share: the fitted I_h / I_roll (0: no hand seen);
    window_s: (start, end) of the window the line is fitted over (s after the contact start);
    rejected: '' for a correction that is made, else why not (its speed factor is then 1 and its
    compliance 0; the other fields are what was read).
    """

    roll_rate_radps: float
    lateral_offset_m: float
    roll_energy_j: float
    compliance_per_kg: float
    speed_factor: float
    window_s: tuple
    hand_share: float = 0.0
    rejected: str = ''

    def to_dict(self) -> Dict[str, object]:
        """The fields as a plain (JSON-ready) dict, same units; ``window_s`` (s) as a list."""
        return {'roll_rate_radps': self.roll_rate_radps, 'lateral_offset_m': self.lateral_offset_m,
                'roll_energy_j': self.roll_energy_j, 'compliance_per_kg': self.compliance_per_kg,
                'speed_factor': self.speed_factor, 'hand_share': self.hand_share,
                'window_s': list(self.window_s), 'rejected': self.rejected}


def roll_rate(t_s: np.ndarray, accel_y_mps2: np.ndarray, height_m: float) -> Optional[np.ndarray]:
    """Roll rate omega(t) (rad/s, 0 at t = 0) from a grip sensor's tangential (y) axis.

    t_s: sample times (s from the contact start); accel_y_mps2: its y samples (m/s^2);
    height_m: the sensor's distance from the long axis on the +z side (m, negative on the
    -z side). The linear baseline of the samples before -BASELINE_GUARD_S is removed, then
    the rest is integrated (trapezoids). None without enough finite baseline samples or with
    a non-finite sample after the baseline.
    """
    t = np.asarray(t_s, dtype=float)
    a = np.asarray(accel_y_mps2, dtype=float)
    pre = t < -BASELINE_GUARD_S
    if np.count_nonzero(pre & np.isfinite(a)) < MIN_SAMPLES or not np.all(np.isfinite(a[~pre])) or height_m == 0:
        return None
    ok = pre & np.isfinite(a)
    slope, offset = np.polyfit(t[ok], a[ok], 1)
    r = np.where(np.isfinite(a), a - (offset + slope * t), 0.0)
    v = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(t))])
    return -(v - np.interp(0.0, t, v)) / height_m


def roll_correction(t_s: np.ndarray, accel_y_mps2: np.ndarray, *, height_m: float, roll_inertia_kgm2: float,
                    contact_time_s: float, impulse_ns: float, ball_mass_kg: float,
                    reduced_mass_kg: float, saturation_run: int = 3,
                    max_offset_m: float = math.inf) -> Optional[RollCorrection]:
    """The roll correction of one impact (see the module docstring), or None where it cannot be
    made (no height or roll inertia, too few or non-finite samples, no impulse, or the y axis
    clipped at the sensor's range: held on its extreme for ``saturation_run`` samples,
    ``window_math.clipped_samples``; a clipped roll would read low).

    t_s, accel_y_mps2: the grip's y axis (s from the contact start, m/s^2); contact_time_s:
    the contact's duration (s); impulse_ns: the ball's impulse (N s) and reduced_mass_kg the
    racket's apparent mass M_r (kg) at the fitted location and speed; ball_mass_kg: m_B (kg);
    max_offset_m: the largest offset a ball on the strings can have (m, the face's half
    width): beyond it the correction is rejected (REJECTED_BEYOND_FACE).
    """
    if roll_inertia_kgm2 <= 0 or impulse_ns <= 0 or not math.isfinite(impulse_ns):
        return None
    omega = roll_rate(t_s, accel_y_mps2, height_m)
    if omega is None:
        return None
    t = np.asarray(t_s, dtype=float)
    a = np.asarray(accel_y_mps2, dtype=float)
    if np.any(clipped_samples(a, np.isfinite(a), saturation_run) & (t >= -BASELINE_GUARD_S)):
        return None
    window = (float(contact_time_s), float(contact_time_s) + ROLL_WINDOW_S)
    sel = (t >= window[0]) & (t <= window[1])
    if np.count_nonzero(sel) < MIN_SAMPLES:
        return None
    level, swing, rate = held_roll_fit(t[sel] - 0.5 * contact_time_s, omega[sel], contact_time_s)
    g = half_sine_gain(rate * contact_time_s)
    share = max(swing / (level * g), 0.0) if level != 0 and g > 0 else 0.0     # I_hand / I_roll
    w = level * (1.0 + share)                      # the racket's own roll rate from the impulse
    y = roll_inertia_kgm2 * w / impulse_ns
    delta = y * y / (roll_inertia_kgm2 * (1.0 + share)) * (1.0 + share * g * g)
    mu = ball_mass_kg * reduced_mass_kg / (ball_mass_kg + reduced_mass_kg)
    rejected = REJECTED_BEYOND_FACE if abs(y) > max_offset_m else ''
    if rejected:
        delta = 0.0
    return RollCorrection(roll_rate_radps=w, lateral_offset_m=y,
                          roll_energy_j=0.5 * delta * impulse_ns ** 2, compliance_per_kg=delta,
                          speed_factor=1.0 + delta * mu, window_s=window, hand_share=share, rejected=rejected)


def half_sine_gain(u: float) -> float:
    """|F(Omega)| / J of a half-sine force of duration T at u = Omega T (rad):
    cos(u / 2) / (1 - (u / pi)^2), 1 at u = 0, 0 at u = pi."""
    if abs(abs(u) - math.pi) < 1e-9:
        return math.pi / 4.0
    return math.cos(0.5 * u) / (1.0 - (u / math.pi) ** 2)


#: Omega grid of ``held_roll_fit``: points per level, levels (each zooms to +-1 step of the last)
GRID_POINTS = 24
GRID_LEVELS = 3


def _cosine_fits(t: np.ndarray, w: np.ndarray, rates: np.ndarray):
    """Per Omega of ``rates`` (rad/s): (A, B, SSE) of the least-squares fit of A + B cos(Omega t)
    to ``w`` (SSE inf where the two columns are degenerate)."""
    c = np.cos(np.outer(rates, t))                 # (rates, samples)
    n = t.size
    sc, scc = c.sum(axis=1), np.einsum('ij,ij->i', c, c)
    sw, scw = w.sum(), c @ w
    det = n * scc - sc * sc
    ok = det > 1e-9 * n * n
    b = np.where(ok, (n * scw - sc * sw) / np.where(ok, det, 1.0), 0.0)
    a = (sw - b * sc) / n
    resid = w[None, :] - a[:, None] - b[:, None] * c
    return a, b, np.where(ok, np.einsum('ij,ij->i', resid, resid), np.inf)


def held_roll_fit(t_s: np.ndarray, omega_radps: np.ndarray, contact_time_s: float) -> Tuple[float, float, float]:
    """(A, B, Omega) of omega(t) = A + B cos(Omega t) fitted by least squares to the roll rate
    after the contact (t_s: s from the middle of the contact): Omega (rad/s) on a grid up to
    where the contact's half-sine stops exciting the hand (Omega T < pi), zoomed in
    GRID_LEVELS times around the best point; A and B linear."""
    t = np.asarray(t_s, dtype=float)
    w = np.asarray(omega_radps, dtype=float)
    lo, hi = 1.0, 0.95 * math.pi / max(contact_time_s, 1e-4)
    best = None
    for _ in range(GRID_LEVELS):
        rates = np.linspace(lo, hi, GRID_POINTS)
        a, b, sse = _cosine_fits(t, w, rates)
        k = int(np.argmin(sse))
        if np.isfinite(sse[k]):
            best = (float(a[k]), float(b[k]), float(rates[k]))
        step = rates[1] - rates[0]
        lo, hi = max(1.0, rates[k] - step), rates[k] + step
    return best if best is not None else (float(np.mean(w)), 0.0, 0.0)


def speed_scaled(covariance: Optional[np.ndarray], factor: float) -> Optional[np.ndarray]:
    """A 3x3 covariance over (location, speed, onset shift) with the speed scaled by ``factor``."""
    if covariance is None:
        return None
    scale = np.array([1.0, factor, 1.0])
    return np.asarray(covariance, dtype=float) * np.outer(scale, scale)


def corrected_estimate(estimate: Estimate, correction: RollCorrection) -> Estimate:
    """``estimate`` with its speed multiplied by the correction's ``speed_factor``: covariances
    scaled alike, the reported one widened by CORRECTION_SIGMA_FRACTION of the change, and
    the correction in ``roll``; a rejected correction leaves the numbers and adds its reason to
    the flags."""
    if correction.rejected:
        return dataclasses.replace(estimate, roll=correction.to_dict(),
                                   flags=tuple(dict.fromkeys([*estimate.flags, correction.rejected])))
    f = correction.speed_factor
    speed = estimate.relative_speed_mps * f
    cov = speed_scaled(estimate.covariance, f)
    cov[1, 1] += (CORRECTION_SIGMA_FRACTION * (speed - estimate.relative_speed_mps)) ** 2
    return dataclasses.replace(estimate, relative_speed_mps=speed,
                               relative_speed_sigma_mps=float(math.sqrt(max(cov[1, 1], 0.0))), covariance=cov,
                               statistical_covariance=speed_scaled(estimate.statistical_covariance, f),
                               roll=correction.to_dict())


def roll_compliance_of(estimate: Estimate) -> float:
    """The roll compliance (1/kg) an estimate's predictions are made with: its roll
    correction's, 0 without one."""
    return float(estimate.roll['compliance_per_kg']) if estimate.roll else 0.0
