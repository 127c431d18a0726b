"""Relative speed and contact start from the grip's velocity step (pure numpy, no ROS).

The inverse fit (``signal.inverse``) needs the contact resolved: at 500 Hz a
4-5 ms contact spans two samples and the fit has too few of them (the impact
is detected and flagged, no estimate). One quantity survives any sample
rate: the velocity change of the handle. Every linear filter with unit gain
at DC -- a sensor's bandwidth, an anti-alias filter, zero-phase or causal --
keeps the area under the acceleration pulse, so the integrated, baseline-free
grip acceleration still steps by

    dV = J(x, v) * r_g(x),   J the impulse, r_g the rigid-body velocity of
                             the racket + hand at the grip per unit impulse,

after the contact, whatever the rate. Over the face the two factors move in
opposite directions: the impulse falls towards the tip (the racket's
effective mass there is lower), the grip's response per unit impulse rises
(the hit is further from the centre of mass, Eq 29's x term). Their product
per unit speed, k(x, v) = dV / v (m/s of handle per m/s of ball), is
stationary near the face centre and changes by only a few % over +-8 cm
(seed racket, 10-25 ms window: 0.141-0.149), so dV gives the relative speed
even when the location is known only as a prior.

Measurement (``measure_velocity_step``):

1. baseline: the mean acceleration of the samples before both the
   detector's onset and the contact start (swing, gravity and bias; a
   constant, since at low rates a few samples cannot carry a slope that is
   safe to extrapolate over 30 ms). Before the onset too, because a
   zero-phase (linear-phase) anti-alias filter spreads the pulse ahead of the
   contact, and the detector's onset is where that spread starts. A swing
   whose acceleration changes over the window biases the step: on the
   simulator's swing (tangential acceleration through zero at the impact,
   slope 1070 m/s^3 before, 550 after) by about +5 % against a linear
   baseline's -2 %, but a line through the few samples of a 10 ms
   pre-trigger window at 500 Hz scatters by tens of %;
2. velocity: the baseline-free acceleration integrated (trapezoid on the
   sample times), zero on average before the contact;
3. step: the velocity's mean over ``window_s`` after the contact start
   (default 10-25 ms: after the modes' first periods and the filters'
   spread, before the arm has taken much of the momentum);
4. contact start: where the velocity first reaches half the step, minus the
   model's own half-rise time after contact start (a symmetric, zero-phase
   filter leaves that time in place; a causal filter's group delay is a stamp
   delay, which the detector removes upstream). Steps 1-4 are repeated from
   the new contact start a few times.

Model (``VelocityStepModel``): the same statistic, taken on the forward
model's grip waveform (``forward(location, speed, t) -> {'grip': ...}``, e.g.
``Predictor.waveforms``), tabulated on a location x speed grid; ``speed``
inverts dV = v k(x, v) for the speed, averaged over a location prior
(normal, truncated to the grid).

Estimate (``StepEstimator``): an ``Estimate`` record, method
'velocity_step', flagged ``low_fidelity`` and ``location_from_prior``: the
location is the prior's (face centre, sigma = face half-length / 3, so that
the face holds 3 sigma), the speed is the prior mean of dV / k(x, v) with
the prior's spread and the measurement's scatter as its sigma, the onset
shift is the contact start found in step 4 (1-sigma: the crossing's scatter
and 20 % of the model's half-rise time, for pulse shapes and filters the
model does not hold). On the simulator's lab sessions sampled at 500 Hz
(seeds 7-9, 68 string hits, the detector's onsets): speed +4.2 % mean,
7.8 % RMS (reported sigma 10 % median); contact start +0.26 ms mean,
0.56 ms RMS, where the detector's onset is 5.7 ms early in the median.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from racket_impact_ros.signal.estimate import Estimate, nan_estimate
from racket_impact_ros.signal.window_math import clipped_samples, cumtrapz

ForwardModel = Callable[[float, float, np.ndarray], Dict[str, np.ndarray]]

#: plateau window after the contact start (s)
DEFAULT_WINDOW_S = (0.010, 0.025)
#: time step of the tabulated model waveforms (s)
MODEL_STEP_S = 2.0e-5
#: 1-sigma of the model's half-rise time, as a fraction of it (pulse shape, filters)
HALF_RISE_MODEL_FRACTION = 0.2
#: the location prior's sigma, as a fraction of the face's half-length
PRIOR_SIGMA_FRACTION = 1.0 / 3.0


@dataclass(frozen=True)
class StepMeasurement:
    """The measured velocity step of one impact.

    velocity_step_mps: mean velocity over the plateau window after the contact start (m/s);
    sigma_mps: its 1-sigma from the baseline's scatter (m/s);
    contact_start_s: contact start, on the input times' axis (s);
    contact_start_sigma_s: its 1-sigma (s); n_baseline: samples in the baseline.
    """

    velocity_step_mps: float
    sigma_mps: float
    contact_start_s: float
    contact_start_sigma_s: float
    n_baseline: int


@dataclass(frozen=True)
class StepSpeed:
    """Relative speed from a velocity step, over a location prior.

    speed_mps: prior mean of the speed (m/s); sigma_mps: its 1-sigma, the measurement's and
    the prior's spread (m/s); half_rise_s: the model's half-rise time there (s)."""

    speed_mps: float
    sigma_mps: float
    half_rise_s: float


def velocity_curve(t_s: np.ndarray, accel_mps2: np.ndarray, before_s: float) -> Tuple[np.ndarray, float, int]:
    """(velocity m/s at the sample times, baseline scatter m/s^2, samples in the baseline):
    the acceleration minus its mean before ``before_s`` (s), integrated, zero on average there."""
    pre = t_s < before_s
    n_pre = int(np.count_nonzero(pre))
    if n_pre < 2:
        return np.full_like(t_s, np.nan), math.nan, n_pre
    velocity = cumtrapz(accel_mps2 - float(np.mean(accel_mps2[pre])), np.diff(t_s))
    velocity -= float(np.mean(velocity[pre]))
    return velocity, float(np.std(accel_mps2[pre], ddof=1)), n_pre


def plateau_and_half_time(t_s: np.ndarray, velocity_mps: np.ndarray, start_s: float,
                          window_s: Sequence[float], step_s: float) -> Tuple[float, float]:
    """(mean velocity over ``window_s`` after ``start_s`` in m/s, first time it reaches half
    that mean in s), on a grid of ``step_s`` (s) between the samples (linear interpolation)."""
    fine = np.arange(t_s[0], t_s[-1], step_s)
    vf = np.interp(fine, t_s, velocity_mps)
    inside = (fine >= start_s + window_s[0]) & (fine <= start_s + window_s[1])
    if not inside.any():
        return math.nan, math.nan
    plateau = float(np.mean(vf[inside]))
    reached = np.flatnonzero(np.sign(plateau) * vf >= 0.5 * abs(plateau))
    return plateau, (float(fine[reached[0]]) if reached.size else math.nan)


def has_gap(t_s: np.ndarray, t0_s: float, t1_s: float, period_s: float) -> bool:
    """Whether samples are missing (a spacing above 1.5 periods) between t0_s and t1_s (s): a
    pulse sample lost there takes its area with it."""
    inside = (t_s >= t0_s) & (t_s <= t1_s)
    idx = np.flatnonzero(inside)
    if idx.size == 0:
        return True
    lo, hi = max(idx[0] - 1, 0), min(idx[-1] + 1, t_s.size - 1)
    return bool(np.any(np.diff(t_s[lo:hi + 1]) > 1.5 * period_s))


def measure_velocity_step(t_s: np.ndarray, accel_mps2: np.ndarray, half_rise_s: float, *,
                          window_s: Sequence[float] = DEFAULT_WINDOW_S, guard_s: float = 0.002,
                          iterations: int = 4) -> Optional[StepMeasurement]:
    """The velocity step of one impact from shock-axis samples (m/s^2) at times ``t_s`` (s,
    t = 0 the detector's onset), or None when the samples cannot hold it (fewer than two
    before the contact, the window not covered, samples missing between the baseline and the
    window's end; non-finite samples are dropped first, so a NaN there counts as missing).

    half_rise_s: the model's half-rise time after contact start (s, ``VelocityStepModel``);
    guard_s: samples later than contact start - guard_s, or than the onset (t = 0), are not
    baseline (s)."""
    t = np.asarray(t_s, dtype=np.float64)
    a = np.asarray(accel_mps2, dtype=np.float64)
    good = np.isfinite(t) & np.isfinite(a)
    t, a = t[good], a[good]
    if t.size < 4 or np.any(np.diff(t) <= 0):
        return None
    dt = float(np.median(np.diff(t)))
    fine_step = min(dt / 8.0, 1.0e-4)
    start, plateau, scatter, n_pre = 0.0, math.nan, math.nan, 0
    for _ in range(max(int(iterations), 1)):
        baseline_end = min(0.0, start - guard_s)
        velocity, scatter, n_pre = velocity_curve(t, a, baseline_end)
        if n_pre < 2 or t[-1] < start + window_s[1]:
            return None
        plateau, half_time = plateau_and_half_time(t, velocity, start, window_s, fine_step)
        if not (math.isfinite(plateau) and math.isfinite(half_time)) or plateau == 0.0:
            return None
        start = half_time - half_rise_s
    if has_gap(t, baseline_end, start + window_s[1], dt):
        return None
    # the baseline's error integrates over the time from the baseline to the window (a slope
    # in velocity); white scatter of the samples themselves adds dt * sqrt(n) per window
    lever = start + 0.5 * (window_s[0] + window_s[1]) - float(np.mean(t[t < baseline_end]))
    sigma = math.hypot(scatter / math.sqrt(n_pre) * lever, scatter * dt * math.sqrt(max(lever / dt, 1.0)))
    slope = abs(plateau) / max(2.0 * half_rise_s, dt)   # velocity rise rate at the half point
    start_sigma = float(np.linalg.norm([0.5 * sigma / slope, 0.25 * dt, HALF_RISE_MODEL_FRACTION * half_rise_s]))
    return StepMeasurement(plateau, sigma, start, start_sigma, n_pre)


class VelocityStepModel:
    """The forward model's velocity step per unit speed and half-rise time, tabulated.

    forward(location m, speed m/s, t s) -> {sensor: shock-axis m/s^2}, t = 0 at contact
    start; locations_m, speeds_mps: the grid (m, m/s, speeds ascending);
    window_s: the plateau window (s); sensor: the forward model's output to use."""

    def __init__(self, forward: ForwardModel, locations_m: Sequence[float], speeds_mps: Sequence[float], *,
                 window_s: Sequence[float] = DEFAULT_WINDOW_S, sensor: str = 'grip') -> None:
        self.locations_m = np.asarray(locations_m, dtype=np.float64)
        self.speeds_mps = np.asarray(speeds_mps, dtype=np.float64)
        if self.locations_m.size < 2 or np.any(np.diff(self.locations_m) <= 0):
            raise ValueError('VelocityStepModel: locations_m must hold at least two ascending locations')
        if self.speeds_mps.size < 2 or np.any(np.diff(self.speeds_mps) <= 0) or self.speeds_mps[0] <= 0:
            raise ValueError('VelocityStepModel: speeds_mps must hold at least two ascending speeds > 0')
        if not 0.0 <= window_s[0] < window_s[1]:
            raise ValueError(f'VelocityStepModel: window_s must be (start, end) with 0 <= start < end, got {window_s}')
        self.window_s = (float(window_s[0]), float(window_s[1]))
        self.sensor = sensor
        t = np.arange(0.0, self.window_s[1] + MODEL_STEP_S, MODEL_STEP_S)
        shape = (self.locations_m.size, self.speeds_mps.size)
        #: velocity step per unit speed (m/s per m/s) and half-rise time (s) on the grid
        self.step_per_speed = np.empty(shape)
        self.half_rise_s = np.empty(shape)
        for i, x in enumerate(self.locations_m):
            for j, v in enumerate(self.speeds_mps):
                velocity = cumtrapz(forward(float(x), float(v), t)[sensor], MODEL_STEP_S)
                plateau, half = plateau_and_half_time(t, velocity, 0.0, self.window_s, MODEL_STEP_S)
                self.step_per_speed[i, j] = plateau / v
                self.half_rise_s[i, j] = half
        if not (np.all(np.isfinite(self.step_per_speed)) and np.all(self.step_per_speed > 0)):
            raise ValueError(f'VelocityStepModel: the forward model\'s {sensor} velocity step is not positive '
                             'everywhere on the grid')

    def speeds_at(self, step_mps: float) -> np.ndarray:
        """Speed (m/s) giving the velocity step ``step_mps`` (m/s) at every grid location:
        dV = v k(x, v) solved along the speed grid (linear in the step between nodes,
        extrapolated with the end node's k outside it)."""
        steps = self.step_per_speed * self.speeds_mps[None, :]
        out = np.array([np.interp(step_mps, row, self.speeds_mps) for row in steps])
        below, above = step_mps <= steps[:, 0], step_mps >= steps[:, -1]
        out[below] = step_mps / self.step_per_speed[below, 0]
        out[above] = step_mps / self.step_per_speed[above, -1]
        return out

    def speed(self, measurement: StepMeasurement, location_m: float, location_sigma_m: float) -> StepSpeed:
        """Relative speed (m/s) from a measured step, for an impact at ``location_m`` +-
        ``location_sigma_m`` (m; normal prior truncated to the grid; sigma 0: that location)."""
        v_x = self.speeds_at(measurement.velocity_step_mps)
        w = np.exp(-0.5 * ((self.locations_m - location_m) / location_sigma_m) ** 2) if location_sigma_m > 0 \
            else np.zeros(self.locations_m.size)
        if np.any(w > 1e-12):
            w = w / w.sum()
            v = float(w @ v_x)
            spread = float(np.sqrt(max(w @ (v_x - v) ** 2, 0.0)))
        else:       # sigma 0, or a prior off the grid: the speed at that location
            v, spread = float(np.interp(location_m, self.locations_m, v_x)), 0.0
        k = measurement.velocity_step_mps / v if v else math.nan
        sigma = math.hypot(spread, measurement.sigma_mps / k) if k else math.nan
        return StepSpeed(v, sigma, self.half_rise_at(location_m, v))

    def half_rise_at(self, location_m: float, speed_mps: float) -> float:
        """The model's half-rise time (s) after contact start at (location m, speed m/s)."""
        per_location = [np.interp(speed_mps, self.speeds_mps, row) for row in self.half_rise_s]
        return float(np.interp(location_m, self.locations_m, per_location))


class StepEstimator:
    """Low-fidelity estimate of one impact from the grip's velocity step (module docstring).

    forward: the forward model (``VelocityStepModel``); face_centre_m, face_half_length_m: the
    strung face along the long axis (m from the grip end; the location prior and the model's
    location grid); bounds_speed_mps: the model's speed range (m/s); saturation_run: samples on
    the window's extreme that make it clipped (``window_math.clipped_samples``)."""

    method = 'velocity_step'

    def __init__(self, forward: ForwardModel, face_centre_m: float, face_half_length_m: float, *,
                 bounds_speed_mps: Tuple[float, float] = (5.0, 80.0), sensor: str = 'grip',
                 window_s: Sequence[float] = DEFAULT_WINDOW_S, saturation_run: int = 3,
                 nominal_speed_mps: float = 25.0) -> None:
        if not (face_half_length_m > 0 and math.isfinite(face_centre_m)):
            raise ValueError('StepEstimator: the face needs a finite centre and a half-length > 0 m')
        self.sensor = sensor
        self.prior_location_m = float(face_centre_m)
        self.prior_sigma_m = PRIOR_SIGMA_FRACTION * float(face_half_length_m)
        self.saturation_run = int(saturation_run)
        self.nominal_speed_mps = float(nominal_speed_mps)
        self.model = VelocityStepModel(forward, np.linspace(face_centre_m - face_half_length_m,
                                                            face_centre_m + face_half_length_m, 17),
                                       np.geomspace(bounds_speed_mps[0], bounds_speed_mps[1], 6),
                                       window_s=window_s, sensor=sensor)

    def estimate(self, times_s: np.ndarray, accel_z_mps2: np.ndarray, flags: Sequence[str] = (),
                 saturated: bool = False) -> Estimate:
        """The estimate from the sensor's shock-axis samples (m/s^2) at ``times_s`` (s after the
        detected onset, reaching the plateau window past the contact); ``flags``: upstream
        flags, passed through; saturated: the samples are known to reach the sensor's range
        (a clipped pulse has lost area; at low rates it may be one sample, which
        ``clipped_samples`` cannot tell from a peak). Never raises on bad data: a NaN
        estimate flagged ``insufficient_data`` (``saturated:<sensor>`` when the sensor clipped)."""
        start = time.perf_counter()
        out_flags = [str(f) for f in flags]
        t = np.asarray(times_s, dtype=np.float64).reshape(-1)
        a = np.asarray(accel_z_mps2, dtype=np.float64).reshape(-1)
        found = None
        if t.size == a.size and t.size >= 4:
            if saturated or clipped_samples(a, np.isfinite(a), self.saturation_run).any():
                out_flags.append(f'saturated:{self.sensor}')
            else:
                found = self._measure(t, a)
        if found is None:
            return nan_estimate(self.method, [*out_flags, 'insufficient_data'], (self.sensor,),
                                time.perf_counter() - start)
        measurement, speed = found
        cov = np.diag([self.prior_sigma_m ** 2, speed.sigma_mps ** 2, measurement.contact_start_sigma_s ** 2])
        return Estimate(self.prior_location_m, self.prior_sigma_m, speed.speed_mps, speed.sigma_mps,
                        measurement.contact_start_s, measurement.contact_start_sigma_s, {}, cov, True, 2,
                        self.method, tuple(dict.fromkeys([*out_flags, 'low_fidelity', 'location_from_prior'])),
                        sensors_used=(self.sensor,), elapsed_s=time.perf_counter() - start)

    def _measure(self, t: np.ndarray, a: np.ndarray) -> Optional[Tuple[StepMeasurement, StepSpeed]]:
        """The step measured with the half-rise time of the nominal speed, then again with that
        of the speed it gave: (measurement, speed), or None."""
        half_rise = self.model.half_rise_at(self.prior_location_m, self.nominal_speed_mps)
        found = None
        for _ in range(2):
            measurement = measure_velocity_step(t, a, half_rise, window_s=self.model.window_s)
            if measurement is None:
                return None
            speed = self.model.speed(measurement, self.prior_location_m, self.prior_sigma_m)
            if not (math.isfinite(speed.speed_mps) and speed.speed_mps > 0):
                return None
            found, half_rise = (measurement, speed), speed.half_rise_s
        return found
