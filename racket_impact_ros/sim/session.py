"""Session plans, the streaming session engine and the truth records.

``iter_session_chunks`` produces successive time chunks (bounded memory);
``simulate_session`` concatenates them. Both are deterministic for a seed and
independent of the chunk length: every random draw is keyed by the seed and a
fixed sample segment, never by the chunking.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any, Dict, Iterator, List, Optional, Tuple, Union

import numpy as np

from racket_impact_ros.model.properties import Arm, Ball, Racket, SensorLayout, Strings
from racket_impact_ros.signal.orientation import mounted_shock_axes, rotation_matrix
from racket_impact_ros.signal.stamp_delay import in_ns, stamp_delays_s
from racket_impact_ros.sim.parameters import SensorSet, SimParameters, load_sim_parameters
from racket_impact_ros.sim.sensors import (NOISE_SEGMENT, adc, anti_alias_sos, segment_draws, sensor_dynamics,
                                           zero_phase)
from racket_impact_ros.sim.stroke import StrokeResult, _preset, simulate_stroke
from racket_impact_ros.sim.swing import SwingTrack
from racket_impact_ros.streams import SENSORS, SHOCK_AXIS, SensorStream, SimulatedSession

TRUTH_SCHEMA = 'racket_impact/truth'
TRUTH_VERSION = 1
PEAK_WINDOW_S = 0.050
SATURATION_PRE_S = 0.005
# which structural channel feeds which sensor axis
_AXES = {'grip': {1: 'grip_y', 2: 'grip_z'}, 'wrist': {2: 'wrist_z'}, 'elbow': {2: 'elbow_z'}}


@dataclass
class SessionPlan:
    """What the simulated lab does in one session (defaults: sim.yaml ``sessions.default_lab``).

    n_strokes, or duration_s > 0 to fill a duration; spacing uniform in
    [spacing_min_s, spacing_max_s]; ball speed and racket angular velocity
    (about the shoulder) normal; impact point normal around the face centre
    (+ location_offset_m), resampled inside the strung face; a fraction of
    strokes hit the rim instead; tension normal. sample_rate_hz None = the
    sensor set's rate. support: 'hand' (held by the simulated hand and arm) or
    'free' (freely suspended, the paper's modal test: no arm, no swing, so the
    racket's angular velocity must be 0; the wrist and elbow sensors then
    record only their noise, bias and gravity).
    """

    n_strokes: int = 24
    duration_s: float = 0.0
    lead_in_s: float = 1.0
    spacing_min_s: float = 2.0
    spacing_max_s: float = 4.0
    tail_s: float = 1.0
    ball_speed_mean_mps: float = 12.0
    ball_speed_sd_mps: float = 3.0
    racket_angular_velocity_mean_radps: float = 17.0
    racket_angular_velocity_sd_radps: float = 2.5
    location_offset_m: float = 0.0
    location_sd_m: float = 0.035
    lateral_sd_m: float = 0.025
    frame_hit_fraction: float = 0.05
    string_tension_lb: float = 60.0
    string_tension_sd_lb: float = 0.0
    seed: int = 0
    sample_rate_hz: Optional[float] = None
    sensor_set: Union[str, SensorSet] = 'lab'
    start_ns: int = 0
    strokes: Optional[List[dict]] = None  # explicit strokes (keys of StrokeSpec) instead of random draws
    support: str = 'hand'

    @classmethod
    def from_preset(cls, name: str = 'default_lab', params: Optional[SimParameters] = None,
                    **overrides: Any) -> 'SessionPlan':
        """Plan from the sim.yaml session preset ``name``, with fields replaced by ``overrides``."""
        params = params or load_sim_parameters()
        preset = params.session(name)
        values = {f.name: getattr(preset, f.name) for f in dataclasses.fields(preset) if f.name != 'description'}
        values['n_strokes'] = int(values['n_strokes'])
        values.update(overrides)
        return cls(**values)


@dataclass
class StrokeSpec:
    index: int
    impact_time_s: float
    ball_speed_mps: float
    angular_velocity_radps: float
    location_m: float
    lateral_m: float
    tension_lb: float


def draw_schedule(plan: SessionPlan, racket: Racket) -> List[StrokeSpec]:
    """The session's strokes (impact time s, ball speed m/s, angular velocity rad/s, location m, tension lb):
    ``plan.strokes`` if given, else drawn from the plan's distributions (reproducible for the seed)."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(plan.seed), 999])))
    specs: List[StrokeSpec] = []
    if plan.strokes is not None:
        for i, s in enumerate(plan.strokes):
            specs.append(StrokeSpec(index=i, impact_time_s=float(s['impact_time_s']),
                                    ball_speed_mps=float(s.get('ball_speed_mps', plan.ball_speed_mean_mps)),
                                    angular_velocity_radps=float(s.get('angular_velocity_radps',
                                                                       plan.racket_angular_velocity_mean_radps)),
                                    location_m=float(s.get('location_m', racket.face_centre_from_grip_end_m)),
                                    lateral_m=float(s.get('lateral_m', 0.0)),
                                    tension_lb=float(s.get('tension_lb', plan.string_tension_lb))))
        return specs
    t = plan.lead_in_s
    xc, lf, wf = racket.face_centre_from_grip_end_m, racket.face_half_length_m, racket.face_half_width_m
    i = 0
    while True:
        if plan.duration_s > 0:
            if t + plan.tail_s > plan.duration_s:
                break
        elif i >= plan.n_strokes:
            break
        v = max(1.0, rng.normal(plan.ball_speed_mean_mps, plan.ball_speed_sd_mps))
        w = max(0.0, rng.normal(plan.racket_angular_velocity_mean_radps, plan.racket_angular_velocity_sd_radps))
        if rng.random() < plan.frame_hit_fraction:
            theta = rng.uniform(-np.radians(100), np.radians(100))
            r = 1.0 + rng.uniform(0.02, 0.2)
            x = min(xc + lf * r * np.cos(theta), racket.length_m)
            y = wf * r * np.sin(theta)
        else:
            for _ in range(50):
                x = xc + plan.location_offset_m + rng.normal(0.0, plan.location_sd_m)
                y = rng.normal(0.0, plan.lateral_sd_m)
                if ((x - xc) / lf) ** 2 + (y / wf) ** 2 < 0.95:
                    break
            else:
                x, y = xc, 0.0
        tension = float(np.clip(rng.normal(plan.string_tension_lb, plan.string_tension_sd_lb)
                                if plan.string_tension_sd_lb > 0 else plan.string_tension_lb, 30.0, 65.0))
        specs.append(StrokeSpec(i, t, float(v), float(w), float(x), float(y), tension))
        t += rng.uniform(plan.spacing_min_s, plan.spacing_max_s)
        i += 1
    return specs


@dataclass
class _StrokeSignals:
    spec: StrokeSpec
    result: StrokeResult
    t0_s: float                       # absolute time of the first fine sample
    rate: float
    clean: Dict[str, np.ndarray]      # sensor -> (N, 3) anti-aliased structural accel
    measured: Dict[str, np.ndarray]   # sensor -> (N, 3) mount + bandwidth + anti-alias
    end_s: float
    truth: Optional[dict] = None


@dataclass
class SessionChunk:
    """One time slice of a session: [t0_ns, t1_ns) on the session clock."""

    index: int
    t0_ns: int
    t1_ns: int
    streams: Dict[str, SensorStream]
    clean: Dict[str, np.ndarray]
    truth: List[dict]


def _check_support(plan: SessionPlan) -> None:
    """ValueError for a support other than 'hand' / 'free', or a swung free racket."""
    if plan.support not in ('hand', 'free'):
        raise ValueError(f"support = {plan.support!r}: must be 'hand' or 'free'")
    if plan.support == 'free' and (plan.racket_angular_velocity_mean_radps or plan.racket_angular_velocity_sd_radps):
        raise ValueError('support = free: a freely suspended racket is not swung (racket angular velocity '
                         f'{plan.racket_angular_velocity_mean_radps} +- {plan.racket_angular_velocity_sd_radps} '
                         'rad/s must be 0)')


class SessionEngine:
    """Lazily simulated session; samples of any index range on demand."""

    def __init__(self, plan: SessionPlan, racket: Union[str, Racket, None] = None, ball: Union[str, Ball, None] = None,
                 strings: Union[str, Strings, None] = None, arm: Union[str, Arm, None] = None,
                 layout: Union[str, SensorLayout, None] = None, params: Optional[SimParameters] = None):
        self.params = params or load_sim_parameters()
        self.plan = plan
        self.racket: Racket = _preset('racket', racket)
        self.ball: Ball = _preset('ball', ball)
        self.strings: Strings = _preset('strings', strings)
        self.arm: Arm = _preset('arm', arm)
        self.layout: SensorLayout = _preset('layout', layout)
        self.sensor_set: SensorSet = (plan.sensor_set if isinstance(plan.sensor_set, SensorSet)
                                      else self.params.sensor_set(plan.sensor_set))
        self.fs = float(plan.sample_rate_hz or self.sensor_set.sample_rate_hz)
        _check_support(plan)
        if not 500.0 <= self.fs <= 50000.0:
            raise ValueError(f'sample_rate_hz = {self.fs}: out of range [500, 50000] Hz')
        self.models = {s: getattr(self.sensor_set, s) for s in SENSORS}
        self.schedule = draw_schedule(plan, self.racket)
        sw = self.params.swing
        last = max([s.impact_time_s for s in self.schedule], default=plan.lead_in_s)
        self.duration_s = plan.duration_s if plan.duration_s > 0 else last + sw.follow_through_s + plan.tail_s
        self.n_samples = int(np.floor(self.duration_s * self.fs))
        att = self.params.arm
        p1 = self.layout.hand_grip_from_grip_end_m
        self.x_wrist = p1 - att.wrist_joint_from_grip_point_m
        self.x_elbow = self.x_wrist - self.arm.forearm_length_m
        self.x_shoulder = self.x_elbow - self.arm.upper_arm_length_m
        self.radius = {'grip': self.layout.grip_sensor_from_grip_end_m - self.x_shoulder,
                       'wrist': self.x_wrist - self.x_shoulder, 'elbow': self.x_elbow - self.x_shoulder}
        self.swing = SwingTrack([(s.impact_time_s, s.angular_velocity_radps) for s in self.schedule], sw,
                                self.duration_s, plan.seed)
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(plan.seed), 5])))
        self.bias = {s: rng.normal(0.0, self.models[s].bias_sigma_mps2, 3) for s in SENSORS}
        self._strokes: Dict[int, _StrokeSignals] = {}
        self._segments: Dict[tuple, tuple] = {}
        self.frame_ids = {'grip': self.layout.grip_frame_id, 'wrist': self.layout.wrist_frame_id,
                          'elbow': self.layout.elbow_frame_id}
        # sensors the layout mounts with another axis on the shock axis send in their own frame
        self._mounting = {s: rotation_matrix(axis) for s, axis in mounted_shock_axes(self.layout).items()}
        # sensors the layout gives a stamp delay stamp their samples that much late
        self._stamp_delays_ns = in_ns(stamp_delays_s(self.layout))
        self.timings = {'strokes_s': 0.0, 'samples_s': 0.0}
        integ = self.params.integration
        self._pre_s = max(0.01, 10.0 / self.fs)
        self._aa = anti_alias_sos(self.fs, integ.contact_rate_hz, integ.anti_alias_fraction, integ.anti_alias_order)

    # -- clock ----------------------------------------------------------
    def times_ns(self, k0: int, k1: int) -> np.ndarray:
        """Nominal session-clock stamps (ns, int64) of samples [k0, k1)."""
        k = np.arange(k0, k1, dtype=np.int64)
        return int(self.plan.start_ns) + (k * 1_000_000_000 + int(self.fs) // 2) // int(round(self.fs)) \
            if float(self.fs).is_integer() else int(self.plan.start_ns) + np.round(k * (1e9 / self.fs)).astype(np.int64)

    # -- strokes --------------------------------------------------------
    def racket_speed(self, spec: StrokeSpec) -> float:
        """Racket speed (m/s) at the impact point: angular velocity times its distance from the shoulder."""
        return spec.angular_velocity_radps * (spec.location_m - self.x_shoulder)

    def stroke(self, i: int) -> _StrokeSignals:
        """Simulated impact of stroke i and its anti-aliased clean and measured signals (m/s^2), cached."""
        if i in self._strokes:
            return self._strokes[i]
        t0 = time.perf_counter()
        spec = self.schedule[i]
        grip_model = self.models['grip']
        res = simulate_stroke(spec.location_m, spec.lateral_m, spec.ball_speed_mps, self.racket_speed(spec),
                              spec.tension_lb, racket=self.racket, ball=self.ball, strings=self.strings,
                              arm=self.arm, layout=self.layout, config=self.plan.support, params=self.params,
                              mount_height_m=grip_model.mount_height_m)
        rate = res.response_rate_hz
        n_pre = int(round(self._pre_s * rate))
        n = len(res.response_t) + n_pre
        clean, meas = {}, {}
        for sensor in SENSORS:
            raw = np.zeros((n, 3))
            for axis, channel in _AXES[sensor].items():
                if channel in res.response:     # a freely suspended racket has no arm sensors
                    raw[n_pre:, axis] = res.response[channel]
            clean[sensor] = zero_phase(raw, self._aa)
            meas[sensor] = zero_phase(sensor_dynamics(raw, self.models[sensor], rate), self._aa)
        sig = _StrokeSignals(spec, res, spec.impact_time_s - n_pre / rate, rate, clean, meas,
                             spec.impact_time_s + res.response_t[-1])
        self._strokes[i] = sig
        self.timings['strokes_s'] += time.perf_counter() - t0
        return sig

    def _overlapping(self, t0: float, t1: float) -> List[int]:
        window = self.params.integration.response_window_s
        return [s.index for s in self.schedule
                if s.impact_time_s - self._pre_s <= t1 and s.impact_time_s + window >= t0]

    def release_before(self, t_s: float) -> None:
        """Drop cached strokes with their truth recorded that ended more than 0.1 s before t_s (s)."""
        for i in [i for i, s in self._strokes.items() if s.end_s < t_s - 0.1 and s.truth is not None]:
            del self._strokes[i]

    # -- samples --------------------------------------------------------
    def _segment(self, sensor: str, seg: int):
        key = (sensor, seg)
        if key not in self._segments:
            if len(self._segments) > 12:
                self._segments.pop(next(iter(self._segments)))
            self._segments[key] = segment_draws(self.plan.seed, SENSORS.index(sensor), seg, self.models[sensor], self.fs)
        return self._segments[key]

    def _draws(self, sensor: str, k0: int, k1: int):
        noise = np.empty((k1 - k0, 3))
        jitter = np.empty(k1 - k0)
        keep = np.empty(k1 - k0, dtype=bool)
        k = k0
        while k < k1:
            seg, off = divmod(k, NOISE_SEGMENT)
            m = min(k1 - k, NOISE_SEGMENT - off)
            nz, jt, kp = self._segment(sensor, seg)
            noise[k - k0:k - k0 + m] = nz[off:off + m]
            jitter[k - k0:k - k0 + m] = jt[off:off + m]
            keep[k - k0:k - k0 + m] = kp[off:off + m]
            k += m
        return noise, jitter, keep

    def samples(self, sensor: str, k0: int,
                k1: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(times_ns, measured (N,3), clean (N,3), saturated (N,), keep (N,)) for samples [k0, k1)."""
        t_start = time.perf_counter()
        k0, k1 = max(0, k0), min(self.n_samples, k1)
        if k1 <= k0:
            z = np.zeros((0, 3))
            return np.zeros(0, np.int64), z, z, np.zeros(0, bool), np.zeros(0, bool)
        t_nom = np.arange(k0, k1) / self.fs
        noise, jitter, keep = self._draws(sensor, k0, k1)
        t_act = t_nom + jitter
        radius = self.radius[sensor]
        phase = SENSORS.index(sensor)
        clean = self.swing.specific_force(t_nom, radius, phase)
        meas = self.swing.specific_force(t_act, radius, phase)
        for i in self._overlapping(t_nom[0], t_nom[-1]):
            sig = self.stroke(i)
            for axis in range(3):
                xs_c = (t_nom - sig.t0_s) * sig.rate
                xs_m = (t_act - sig.t0_s) * sig.rate
                grid = np.arange(len(sig.clean[sensor]))
                clean[:, axis] += np.interp(xs_c, grid, sig.clean[sensor][:, axis], left=0.0, right=0.0)
                meas[:, axis] += np.interp(xs_m, grid, sig.measured[sensor][:, axis], left=0.0, right=0.0)
        meas = meas + self.bias[sensor][None, :] + noise
        meas, sat = adc(meas, self.models[sensor])
        mounting = self._mounting.get(sensor)
        if mounting is not None:   # the sensor's own frame: v_sensor = R^T v_racket
            meas, clean = meas @ mounting, clean @ mounting
        self.timings['samples_s'] += time.perf_counter() - t_start
        return self.times_ns(k0, k1) + self._stamp_delays_ns.get(sensor, 0), meas, clean, sat.any(axis=1), keep

    # -- truth ----------------------------------------------------------
    def truth(self, i: int) -> dict:
        """Truth record of stroke i (impact time ns, speeds m/s, contact time s, peak force N,
        peak accelerations m/s^2, saturation), cached."""
        sig = self.stroke(i)
        if sig.truth is not None:
            return sig.truth
        spec, res = sig.spec, sig.result
        t_imp = spec.impact_time_s
        k_a = int(np.ceil((t_imp - SATURATION_PRE_S) * self.fs))
        k_i = int(np.ceil(t_imp * self.fs))
        k_b = int(np.floor((t_imp + PEAK_WINDOW_S) * self.fs)) + 1
        peaks, saturated = {}, {}
        for sensor in SENSORS:
            _, _, clean, sat, _ = self.samples(sensor, k_a, k_b)
            off = k_i - max(k_a, 0)
            seg = clean[off:, SHOCK_AXIS]
            peaks[sensor] = float(np.max(np.abs(seg))) if len(seg) else 0.0
            saturated[sensor] = bool(sat.any())
        v_r = self.racket_speed(spec)
        e = res.e
        sig.truth = {
            'schema': TRUTH_SCHEMA, 'version': TRUTH_VERSION,
            'stroke_index': int(spec.index),
            'impact_time_ns': int(self.plan.start_ns) + int(round(t_imp * 1e9)),
            'location_from_grip_end_m': float(spec.location_m),
            'lateral_offset_m': float(spec.lateral_m),
            'frame_hit': bool(res.frame_hit),
            'ball_speed_in_mps': float(spec.ball_speed_mps),
            'racket_speed_mps': float(v_r),
            'relative_speed_mps': float(spec.ball_speed_mps + v_r),
            'string_tension_lb': float(spec.tension_lb),
            'contact_time_s': float(res.contact.contact_time),
            'peak_force_n': float(res.contact.peak_force),
            'ball_speed_out_mps': float(res.contact.v_out + v_r),
            'rebound_power_coefficient_e': float(e),
            'peak_accel_mps2': peaks,
            'saturated': saturated,
            'racket': self.racket.name, 'ball': self.ball.name, 'strings': self.strings.name, 'arm': self.arm.name,
        }
        return sig.truth

    # -- chunks ---------------------------------------------------------
    def chunks(self, chunk_s: float = 1.0) -> Iterator[SessionChunk]:
        """Yield the session in successive chunks of ``chunk_s`` (s), each with the truth of its impacts."""
        if chunk_s <= 0:
            raise ValueError('chunk_s must be > 0')
        step = max(1, int(round(chunk_s * self.fs)))
        for idx, k0 in enumerate(range(0, max(self.n_samples, 1), step)):
            k1 = min(k0 + step, self.n_samples)
            t0_s, t1_s = k0 / self.fs, k1 / self.fs
            streams, clean = {}, {}
            for sensor in SENSORS:
                times, meas, cl, _, keep = self.samples(sensor, k0, k1)
                streams[sensor] = SensorStream(sensor, self.frame_ids[sensor], times[keep],
                                               meas[keep].astype(np.float32), self.fs)
                clean[sensor] = cl[keep]
            last = k1 >= self.n_samples
            truths = [self.truth(s.index) for s in self.schedule
                      if t0_s <= s.impact_time_s < t1_s or (last and s.impact_time_s >= t1_s)]
            yield SessionChunk(idx, int(self.times_ns(k0, k0 + 1)[0]), int(self.plan.start_ns + round(t1_s * 1e9)),
                               streams, clean, truths)
            self.release_before(t1_s)

    def metadata(self) -> dict:
        """Session description: plan, presets, sample rate (Hz), duration (s), sensor models and
        biases (m/s^2), timings (s)."""
        plan = dataclasses.asdict(self.plan) if not isinstance(self.plan.sensor_set, SensorSet) else {
            **{k: v for k, v in dataclasses.asdict(self.plan).items() if k != 'sensor_set'}, 'sensor_set': 'custom'}
        return {
            'simulator': 'racket_impact_ros.sim', 'version': 1,
            'sample_rate_hz': self.fs, 'duration_s': self.duration_s, 'n_samples': self.n_samples,
            'start_ns': int(self.plan.start_ns), 'n_strokes': len(self.schedule), 'plan': plan,
            'racket': self.racket.name, 'ball': self.ball.name, 'strings': self.strings.name, 'arm': self.arm.name,
            'layout': self.layout.name,
            'sensor_models': {s: dataclasses.asdict(self.models[s]) for s in SENSORS},
            'sensor_bias_mps2': {s: self.bias[s].tolist() for s in SENSORS},
            'params_source': self.params.source, 'timings': dict(self.timings),
        }


def iter_session_chunks(plan: Optional[SessionPlan] = None, racket: Union[str, Racket, None] = None,
                        ball: Union[str, Ball, None] = None, strings: Union[str, Strings, None] = None,
                        arm: Union[str, Arm, None] = None, layout: Union[str, SensorLayout, None] = None,
                        chunk_s: float = 1.0, params: Optional[SimParameters] = None
                        ) -> Iterator[SessionChunk]:
    """Yield successive ``SessionChunk`` s; each truth record comes with the chunk holding its impact."""
    engine = SessionEngine(plan or SessionPlan.from_preset(), racket, ball, strings, arm, layout, params)
    yield from engine.chunks(chunk_s)


def simulate_session(plan: Optional[SessionPlan] = None, racket: Union[str, Racket, None] = 'seed_graphite',
                     ball: Union[str, Ball, None] = None, strings: Union[str, Strings, None] = None,
                     arm: Union[str, Arm, None] = None, layout: Union[str, SensorLayout, None] = None,
                     params: Optional[SimParameters] = None, chunk_s: float = 5.0) -> SimulatedSession:
    """Whole session in memory: measured streams, clean signals, truth, metadata."""
    t0 = time.perf_counter()
    engine = SessionEngine(plan or SessionPlan.from_preset(), racket, ball, strings, arm, layout, params)
    parts: Dict[str, list] = {s: [] for s in SENSORS}
    truth: List[dict] = []
    for chunk in engine.chunks(chunk_s):
        for s in SENSORS:
            parts[s].append((chunk.streams[s].times_ns, chunk.streams[s].accel, chunk.clean[s]))
        truth.extend(chunk.truth)
    streams, clean = {}, {}
    for s in SENSORS:
        times = np.concatenate([p[0] for p in parts[s]]) if parts[s] else np.zeros(0, np.int64)
        acc = np.concatenate([p[1] for p in parts[s]]) if parts[s] else np.zeros((0, 3), np.float32)
        streams[s] = SensorStream(s, engine.frame_ids[s], times.astype(np.int64), acc.astype(np.float32), engine.fs)
        clean[s] = np.concatenate([p[2] for p in parts[s]]) if parts[s] else np.zeros((0, 3))
    meta = engine.metadata()
    meta['wall_time_s'] = time.perf_counter() - t0
    return SimulatedSession(streams=streams, clean=clean, truth=truth, metadata=meta)
