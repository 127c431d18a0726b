"""The simulator's own hidden physics, read from ``config/sim.yaml``.

These are properties the lab's *real* objects have but the predictor never
sees: the frame's EI and mass distribution, the ball's hysteresis law, the
stringbed's engaged strings and mass, the hand's tissue, the arm's joints and
the sensors' imperfections. Every field carries a unit and range and is
validated by ``racket_impact_ros.config.build`` (errors name file, key, value
and range).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Dict, Optional, Tuple, Union

from racket_impact_ros.config import ConfigError, build, config_dir, read_parameter_yaml
from racket_impact_ros.model.properties import choice, quantity, vector

SIM_FILE = 'sim.yaml'


@dataclass(frozen=True)
class FrameModel:
    """Beam model of one racket frame along its long axis.

    Mass per length is built from three shape functions (handle, throat, head
    hoop) whose weights are solved so that mass, centre of mass and I_G0 equal
    the racket preset exactly; the strings' mass is spread over the head in
    proportion to the chord width. EI/GJ are tabulated at fractions of the
    length and interpolated linearly.
    """

    n_elements: float = quantity('1', 10, 60, default=30)
    handle_length_m: float = quantity('m', 0.1, 0.3, default=0.19)
    strings_mass_kg: float = quantity('kg', 0.0, 0.04, default=0.016)
    ei_x_fraction: Tuple[float, ...] = vector('1', 0.0, 1.0, min_len=2, default=(0.0, 1.0))
    ei_nm2: Tuple[float, ...] = vector('N m^2', 1.0, 5000.0, min_len=2, default=(250.0, 250.0))
    gj_x_fraction: Tuple[float, ...] = vector('1', 0.0, 1.0, min_len=2, default=(0.0, 1.0))
    gj_nm2: Tuple[float, ...] = vector('N m^2/rad', 1.0, 5000.0, min_len=2, default=(150.0, 150.0))
    handle_radius_of_gyration_m: float = quantity('m', 0.003, 0.05, default=0.013)
    throat_radius_of_gyration_m: float = quantity('m', 0.003, 0.1, default=0.03)
    bending_damping_ratio: float = quantity('1', 1e-4, 0.1, default=0.006)
    torsion_damping_ratio: float = quantity('1', 1e-4, 0.1, default=0.010)
    scale_ei_by_preset: float = quantity('1', 0.0, 1.0, default=0.0)


@dataclass(frozen=True)
class BallModel:
    """Ball: lumped mass, one-sided rate-independent hysteretic spring.

    Loading: F = k x**n. Unloading/reloading below the largest compression
    x_max: F = k x**n (x/x_max)**q with q chosen so that the fraction of the
    compression work lost is L(x_max) = L0 + (L1 - L0) x_max/(x_max + x_L):
    small deformations lose less than large ones (COR on a wall falls with
    speed). A frame (rim) hit adds rim_extra_loss of the remainder.
    """

    stiffness_coefficient: float = quantity('N/m^n', 1e3, 1e9, default=3.0e+5)
    exponent: float = quantity('1', 1.0, 2.5, default=1.5)
    loss_small: float = quantity('1', 0.0, 0.9, default=0.12)
    loss_large: float = quantity('1', 0.0, 0.95, default=0.75)
    loss_scale_m: float = quantity('m', 1e-4, 0.1, default=0.01)
    rim_extra_loss: float = quantity('1', 0.0, 0.9, default=0.35)
    mass_kg: float = quantity('kg', 0.0, 0.2, default=0.0)  # 0: use the Ball preset's mass


@dataclass(frozen=True)
class StringbedModel:
    """Stringbed: engaged mains/crosses obeying the membrane law, plus a small mass."""

    main_strings_engaged: float = quantity('1', 1.0, 20.0, default=7.0)
    cross_strings_engaged: float = quantity('1', 1.0, 20.0, default=7.0)
    effective_mass_kg: float = quantity('kg', 1e-4, 0.02, default=0.004)
    damping_ratio: float = quantity('1', 0.0, 0.2, default=0.02)
    min_segment_m: float = quantity('m', 0.002, 0.05, default=0.012)


@dataclass(frozen=True)
class ArmAttachment:
    """Hand tissue over the grip and the arm's joints (segment data come from the Arm preset)."""

    hand_span_m: float = quantity('m', 0.02, 0.15, default=0.09)
    grip_springs: float = quantity('1', 1, 12, default=5)
    grip_stiffness_n_per_m: float = quantity('N/m', 1e2, 1e7, default=3.0e+5)
    grip_damping_ns_per_m: float = quantity('N s/m', 0.0, 1e4, default=10.0)
    grip_torsional_stiffness_nm_per_rad: float = quantity('N m/rad', 0.0, 1e4, default=30.0)
    grip_torsional_damping_nms_per_rad: float = quantity('N m s/rad', 0.0, 100.0, default=0.05)
    hand_radius_of_gyration_m: float = quantity('m', 0.005, 0.15, default=0.045)
    hand_roll_inertia_kgm2: float = quantity('kg m^2', 1e-5, 0.1, default=1.5e-3)
    pronation_stiffness_nm_per_rad: float = quantity('N m/rad', 0.0, 1e4, default=10.0)
    pronation_damping_nms_per_rad: float = quantity('N m s/rad', 0.0, 100.0, default=0.2)
    wrist_joint_from_grip_point_m: float = quantity('m', 0.0, 0.2, default=0.07)
    wrist_stiffness_nm_per_rad: float = quantity('N m/rad', 0.0, 1e4, default=25.0)
    wrist_damping_nms_per_rad: float = quantity('N m s/rad', 0.0, 100.0, default=0.4)
    elbow_stiffness_nm_per_rad: float = quantity('N m/rad', 0.0, 1e4, default=30.0)
    elbow_damping_nms_per_rad: float = quantity('N m s/rad', 0.0, 100.0, default=0.6)
    shoulder_stiffness_nm_per_rad: float = quantity('N m/rad', 0.0, 1e4, default=60.0)
    shoulder_damping_nms_per_rad: float = quantity('N m s/rad', 0.0, 100.0, default=1.5)
    shoulder_translational_stiffness_n_per_m: float = quantity('N/m', 1.0, 1e7, default=3.0e+4)
    shoulder_translational_damping_ns_per_m: float = quantity('N s/m', 0.0, 1e5, default=150.0)
    free_suspension_hz: float = quantity('Hz', 0.05, 10.0, default=1.0)


@dataclass(frozen=True)
class Integration:
    """Time stepping of the contact and of the free response."""

    contact_rate_hz: float = quantity('Hz', 2e4, 2e6, default=2.0e+5)
    max_contact_s: float = quantity('s', 0.002, 0.05, default=0.02)
    response_window_s: float = quantity('s', 0.05, 5.0, default=0.6)
    taper_s: float = quantity('s', 0.0, 1.0, default=0.05)
    mode_cutoff_hz: float = quantity('Hz', 1e3, 1e6, default=3.0e+4)
    anti_alias_fraction: float = quantity('1', 0.1, 0.49, default=0.4)
    anti_alias_order: float = quantity('1', 2, 16, default=8)


@dataclass(frozen=True)
class SwingModel:
    """Rigid swing of the arm-racket line about the shoulder (sensor-frame kinematics)."""

    forward_swing_s: float = quantity('s', 0.05, 1.0, default=0.25)
    follow_through_s: float = quantity('s', 0.05, 1.5, default=0.35)
    tilt_at_impact_deg: float = quantity('deg', -60.0, 60.0, default=10.0)
    tilt_swing_deg: float = quantity('deg', 0.0, 60.0, default=15.0)
    face_roll_deg: float = quantity('deg', -45.0, 45.0, default=5.0)
    idle_motion_mps2: float = quantity('m/s^2', 0.0, 20.0, default=0.3)
    idle_motion_hz: float = quantity('Hz', 0.05, 20.0, default=1.2)


@dataclass(frozen=True)
class SensorModel:
    """One accelerometer: dynamics, noise, ADC and timing imperfections.

    noise: white, rms = noise_density * sqrt(min(bandwidth_hz, fs/2)) per axis.
    mount_frequency_hz 0 = rigidly mounted; otherwise a 2nd-order skin/strap
    mount resonance (f, zeta) in front of the sensor's own 2nd-order low-pass.
    """

    bandwidth_hz: float = quantity('Hz', 10.0, 1e5, default=10000.0)
    mount_frequency_hz: float = quantity('Hz', 0.0, 1e5, default=0.0)
    mount_damping_ratio: float = quantity('1', 0.01, 2.0, default=0.3)
    noise_density_mps2_per_rthz: float = quantity('m/s^2/sqrt(Hz)', 0.0, 10.0, default=0.002)
    range_g: float = quantity('g', 1.0, 100000.0, default=500.0)
    adc_bits: float = quantity('bit', 4, 32, default=16)
    bias_sigma_mps2: float = quantity('m/s^2', 0.0, 50.0, default=0.05)
    jitter_rms_ns: float = quantity('ns', 0.0, 1e6, default=200.0)
    dropout_rate_per_s: float = quantity('1/s', 0.0, 100.0, default=0.0)
    dropout_mean_samples: float = quantity('1', 1.0, 1e6, default=20.0)
    mount_height_m: float = quantity('m', 0.0, 0.1, default=0.015)


@dataclass(frozen=True)
class SensorSet:
    """Sensors of a session and their common sample rate."""

    description: str = ''
    sample_rate_hz: float = quantity('Hz', 500.0, 50000.0, default=20000.0)
    grip: SensorModel = field(default_factory=SensorModel)
    wrist: SensorModel = field(default_factory=SensorModel)
    elbow: SensorModel = field(default_factory=SensorModel)


@dataclass(frozen=True)
class SessionPreset:
    """Defaults of a session plan (see ``SessionPlan``)."""

    description: str = ''
    sensor_set: str = 'lab'
    n_strokes: float = quantity('1', 0, 10000, default=24)
    duration_s: float = quantity('s', 0.0, 86400.0, default=0.0)
    lead_in_s: float = quantity('s', 0.0, 60.0, default=1.0)
    spacing_min_s: float = quantity('s', 0.5, 60.0, default=2.0)
    spacing_max_s: float = quantity('s', 0.5, 60.0, default=4.0)
    ball_speed_mean_mps: float = quantity('m/s', 0.0, 60.0, default=12.0)
    ball_speed_sd_mps: float = quantity('m/s', 0.0, 20.0, default=3.0)
    racket_angular_velocity_mean_radps: float = quantity('rad/s', 0.0, 60.0, default=17.0)
    racket_angular_velocity_sd_radps: float = quantity('rad/s', 0.0, 20.0, default=2.5)
    location_offset_m: float = quantity('m', -0.1, 0.1, default=0.0)
    location_sd_m: float = quantity('m', 0.0, 0.1, default=0.035)
    lateral_sd_m: float = quantity('m', 0.0, 0.1, default=0.025)
    frame_hit_fraction: float = quantity('1', 0.0, 1.0, default=0.05)
    string_tension_lb: float = quantity('lbf', 30.0, 65.0, default=60.0)
    string_tension_sd_lb: float = quantity('lbf', 0.0, 10.0, default=0.0)
    #: 'hand': held by the simulated hand and arm; 'free': freely suspended (modal test)
    support: str = choice(('hand', 'free'), default='hand')


@dataclass(frozen=True)
class SimParameters:
    """Everything in sim.yaml, validated."""

    frames: Dict[str, FrameModel]
    balls: Dict[str, BallModel]
    stringbed: StringbedModel
    arm: ArmAttachment
    integration: Integration
    swing: SwingModel
    sensor_sets: Dict[str, SensorSet]
    sessions: Dict[str, SessionPreset]
    source: str = ''

    def frame_for(self, racket_name: str) -> FrameModel:
        """The frame model for the named racket preset, or the ``default`` one."""
        return self.frames.get(racket_name, self.frames['default'])

    def ball_for(self, ball_name: str) -> BallModel:
        """The ball model for the named ball preset, or the ``default`` one."""
        return self.balls.get(ball_name, self.balls['default'])

    def sensor_set(self, name: str) -> SensorSet:
        """The named sensor set; ConfigError if unknown."""
        if name not in self.sensor_sets:
            raise ConfigError(f'{self.source}: unknown sensor set {name!r}; known: {", ".join(self.sensor_sets)}')
        return self.sensor_sets[name]

    def session(self, name: str) -> SessionPreset:
        """The named session preset; ConfigError if unknown."""
        if name not in self.sessions:
            raise ConfigError(f'{self.source}: unknown session preset {name!r}; known: {", ".join(self.sessions)}')
        return self.sessions[name]


def _named(section: dict, cls, where: str, required=('default',)) -> dict:
    if not isinstance(section, dict):
        raise ConfigError(f'{where}: expected a mapping of names to {cls.__name__} parameters')
    out = {}
    for name, values in section.items():
        if not isinstance(values, dict):
            raise ConfigError(f'{where}.{name}: expected a mapping')
        out[name] = build(cls, values, f'{where}.{name}')
    for name in required:
        if name not in out:
            raise ConfigError(f'{where}: needs a "{name}" entry')
    return out


def _check_ints(obj, where: str) -> None:
    for f in fields(obj):
        if f.name in ('n_elements', 'grip_springs', 'adc_bits', 'n_strokes', 'anti_alias_order'):
            value = getattr(obj, f.name)
            if float(value) != int(value):
                raise ConfigError(f'{where}.{f.name} = {value!r}: must be a whole number')


_CACHE: Dict[str, SimParameters] = {}


def load_sim_parameters(path: Union[str, Path, None] = None) -> SimParameters:
    """Read and validate sim.yaml (package config by default); cached per path."""
    path = Path(path) if path is not None else config_dir() / SIM_FILE
    key = str(path.resolve())
    if key in _CACHE:
        return _CACHE[key]
    params = read_parameter_yaml(path)
    if 'sim' not in params or not isinstance(params['sim'], dict):
        raise ConfigError(f'{path}: no "sim" section')
    sim = params['sim']
    where = f'{path}: sim'
    allowed = {'frames', 'balls', 'stringbed', 'arm', 'integration', 'swing', 'sensor_sets', 'sessions'}
    unknown = sorted(set(sim) - allowed)
    if unknown:
        raise ConfigError(f'{where}: unknown key(s) {", ".join(unknown)}; allowed: {", ".join(sorted(allowed))}')
    missing = sorted(allowed - set(sim))
    if missing:
        raise ConfigError(f'{where}: missing section(s) {", ".join(missing)}')
    frames = _named(sim['frames'], FrameModel, f'{where}.frames')
    balls = _named(sim['balls'], BallModel, f'{where}.balls')
    sensor_sets = _named(sim['sensor_sets'], SensorSet, f'{where}.sensor_sets', required=('lab',))
    sessions = _named(sim['sessions'], SessionPreset, f'{where}.sessions', required=('default_lab',))
    result = SimParameters(
        frames=frames, balls=balls,
        stringbed=build(StringbedModel, sim['stringbed'] or {}, f'{where}.stringbed'),
        arm=build(ArmAttachment, sim['arm'] or {}, f'{where}.arm'),
        integration=build(Integration, sim['integration'] or {}, f'{where}.integration'),
        swing=build(SwingModel, sim['swing'] or {}, f'{where}.swing'),
        sensor_sets=sensor_sets, sessions=sessions, source=str(path))
    for name, fm in frames.items():
        _check_ints(fm, f'{where}.frames.{name}')
        if len(fm.ei_x_fraction) != len(fm.ei_nm2) or len(fm.gj_x_fraction) != len(fm.gj_nm2):
            raise ConfigError(f'{where}.frames.{name}: x fractions and values differ in length')
        for xs, key in ((fm.ei_x_fraction, 'ei_x_fraction'), (fm.gj_x_fraction, 'gj_x_fraction')):
            if list(xs) != sorted(xs) or xs[0] != 0.0 or xs[-1] != 1.0:
                raise ConfigError(f'{where}.frames.{name}.{key}: must increase from 0.0 to 1.0')
    for name, bm in balls.items():
        if bm.loss_large < bm.loss_small:
            raise ConfigError(f'{where}.balls.{name}: loss_large must be >= loss_small')
    for name, ss in sensor_sets.items():
        for sensor in ('grip', 'wrist', 'elbow'):
            _check_ints(getattr(ss, sensor), f'{where}.sensor_sets.{name}.{sensor}')
    for name, sp in sessions.items():
        _check_ints(sp, f'{where}.sessions.{name}')
        if sp.sensor_set not in sensor_sets:
            raise ConfigError(f'{where}.sessions.{name}.sensor_set = {sp.sensor_set!r}: not one of {", ".join(sensor_sets)}')
        if sp.spacing_max_s < sp.spacing_min_s:
            raise ConfigError(f'{where}.sessions.{name}: spacing_max_s < spacing_min_s')
    _check_ints(result.arm, f'{where}.arm')
    _check_ints(result.integration, f'{where}.integration')
    _CACHE[key] = result
    return result
