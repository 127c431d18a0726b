"""Physical properties of the objects in a racket impact, as plain dataclasses.

Every field carries its unit and allowed range in ``metadata`` so that one
loader (``racket_impact_ros.config``) can validate any preset with a message
naming the file, key, value and range. No ROS imports here.

Coordinates along the racket's long axis are distances from the grip end (m).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Dict, Optional, Tuple


def quantity(unit: str, lo: float, hi: float, default: Optional[float] = None, **extra: Any) -> Any:
    """Dataclass field with unit and inclusive range [lo, hi] in its metadata."""
    meta = {'unit': unit, 'range': (lo, hi), **extra}
    if default is None:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


def vector(unit: str, lo: float, hi: float, default: Optional[Tuple[float, ...]] = None,
           min_len: int = 0) -> Any:
    """Tuple-of-floats field; every element must lie in [lo, hi]."""
    meta = {'unit': unit, 'range': (lo, hi), 'min_len': min_len}
    return field(default=default, metadata=meta)


def choice(options: Tuple[str, ...], default: Optional[str] = None) -> Any:
    """String field restricted to ``options``."""
    meta = {'choices': options}
    if default is None:
        return field(metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ForceLaw:
    """Static restoring force F(x) of a ball or a stringbed.

    form 'power': F = c0 * x**c1 (c0 in N/m^c1, c1 dimensionless).
    form 'odd_polynomial': F = c0*x + c1*x**3 + c2*x**5 ... (N/m, N/m^3, ...).
    When ``table_x_m``/``table_force_n`` are given (a measured force-deformation
    table), the coefficients are refitted by least squares from them.
    """

    form: str = choice(('power', 'odd_polynomial'))
    coefficients: Tuple[float, ...] = vector('SI', -1e12, 1e12, min_len=1)
    table_x_m: Tuple[float, ...] = vector('m', 0.0, 0.2, default=())
    table_force_n: Tuple[float, ...] = vector('N', 0.0, 1e5, default=())


@dataclass(frozen=True)
class Ball:
    """A tennis ball as the predictor sees it (what a lab measures)."""

    name: str
    description: str
    mass_kg: float = quantity('kg', 0.01, 0.2)
    diameter_m: float = quantity('m', 0.03, 0.1)
    force_law: ForceLaw = None  # static one-sided ball deformation law


@dataclass(frozen=True)
class Strings:
    """A stringbed: material, pre-tension and its ball/strings COR.

    The static stringbed law is the membrane form (DESIGN.md, Kawazoe):
    F_G(x) = n_eff * (2 S0 / Ls * x + A E / Ls**3 * x**3) with S0 the string
    pre-tension, Ls the free half-length, A E the axial rigidity.
    """

    name: str
    description: str
    material: str = choice(('nylon', 'gut', 'polyester'))
    tension_lb: float = quantity('lbf', 30.0, 65.0)
    diameter_m: float = quantity('m', 0.0010, 0.0016)
    youngs_modulus_pa: float = quantity('Pa', 1e9, 2e10)
    half_length_m: float = quantity('m', 0.08, 0.2)
    engaged_strings: float = quantity('1', 1.0, 30.0)
    cor_ball_strings: float = quantity('1', 0.3, 0.99)


@dataclass(frozen=True)
class Racket:
    """A strung racket: mass properties, face geometry and modal-test data.

    ``mode_frequency_hz``/``mode_damping_ratio`` are free-free modal-test
    results (small amplitude). When empty, the predictor derives bending modes
    from a uniform free-free beam with ``flexural_rigidity_nm2``.
    """

    name: str
    description: str
    length_m: float = quantity('m', 0.5, 0.8)
    mass_kg: float = quantity('kg', 0.15, 0.6)
    com_from_grip_end_m: float = quantity('m', 0.2, 0.5)
    inertia_com_kgm2: float = quantity('kg m^2', 0.003, 0.05)
    face_area_m2: float = quantity('m^2', 0.03, 0.09)
    face_centre_from_grip_end_m: float = quantity('m', 0.35, 0.7)
    face_half_length_m: float = quantity('m', 0.08, 0.2)
    face_half_width_m: float = quantity('m', 0.06, 0.16)
    flexural_rigidity_nm2: float = quantity('N m^2', 20.0, 2000.0)
    mode_frequency_hz: Tuple[float, ...] = vector('Hz', 20.0, 5000.0, default=())
    mode_damping_ratio: Tuple[float, ...] = vector('1', 1e-4, 0.3, default=())
    #: about the long axis (the "twistweight"; beyond the paper, for off-axis hits,
    #: ``signal.roll``); 0 = not measured
    roll_inertia_kgm2: float = quantity('kg m^2', 0.0, 0.01, default=0.0)


@dataclass(frozen=True)
class Arm:
    """Player's arm as two hinged segments (Casolo & Ruggieri), shoulder fixed.

    Forearm P1-P2 (wrist to elbow) with the hand's mass concentrated at P1;
    upper arm P2-P3 (elbow to shoulder). Radii of gyration are about each
    segment's own centre of mass. hand_radius_of_gyration_m (beyond the paper)
    is used only when the layout puts the wrist sensor on the wrist joint
    behind the hand (``SensorLayout.wrist_joint_behind_hand_m`` > 0): the
    hand then grips the handle and turns with it.
    """

    name: str
    description: str
    forearm_mass_kg: float = quantity('kg', 0.3, 4.0)
    forearm_length_m: float = quantity('m', 0.15, 0.45)
    forearm_com_from_elbow_m: float = quantity('m', 0.05, 0.3)
    forearm_radius_of_gyration_m: float = quantity('m', 0.02, 0.2)
    hand_mass_kg: float = quantity('kg', 0.1, 1.5)
    upper_arm_mass_kg: float = quantity('kg', 0.5, 6.0)
    upper_arm_length_m: float = quantity('m', 0.15, 0.5)
    upper_arm_com_from_shoulder_m: float = quantity('m', 0.05, 0.35)
    upper_arm_radius_of_gyration_m: float = quantity('m', 0.02, 0.25)
    shoulder_torque_nm: float = quantity('N m', 1.0, 300.0)
    hand_radius_of_gyration_m: float = quantity('m', 0.01, 0.1, default=0.054)


#: signed axes of a sensor's own frame that a layout may put on the shock axis (the face
#: normal, positive along the incoming ball's travel); '+z' is the racket convention
SHOCK_AXIS_CHOICES: Tuple[str, ...] = ('+z', '-z', '+x', '-x', '+y', '-y')
#: largest stamp delay (s, either sign) a layout may give a sensor
MAX_STAMP_DELAY_S = 0.5


@dataclass(frozen=True)
class SensorLayout:
    """Where the accelerometers and the hand sit, how damping scales, and how the arm is read.

    The shock axis of every sensor is the face normal, positive along the
    incoming ball's travel (the direction the impact force pushes the racket).

    wrist_model: 'paper' -- the wrist sensor reads the racket's own motion at
    the hand grip point P1 (Kawazoe Eq 29 + 30, modal damping x
    wrist_damping_factor). 'tissue' (beyond the paper) -- that motion passed
    through the hand soft tissue, a base-excited single-degree-of-freedom
    transmissibility with wrist_tissue_frequency_hz / wrist_tissue_damping_ratio
    (``racket_impact_ros.model.tissue``; sources there and in config/sensors.yaml).

    grip_sensor_bandwidth_hz: the handle accelerometer's own -3 dB bandwidth, which
    sets the fastest bending-wave front it sees (``racket_impact_ros.model.bending_wave``).

    grip_sensor_height_m: how far the grip accelerometer's sensing point sits from the
    handle's long axis, on the +z side (m; negative on the -z side, 0 = unknown): its y axis
    then reads the racket's roll (``signal.roll``, beyond the paper).

    grip_shock_axis / wrist_shock_axis / elbow_shock_axis: the signed axis of each
    sensor's own frame (its messages) that lies on the shock axis, '+z' by
    convention; a sensor mounted otherwise ('-x': its -x points along the ball's
    travel) is turned into the convention before detection (``signal.orientation``).

    grip_stamp_delay_s / wrist_stamp_delay_s / elbow_stamp_delay_s: how late each
    sensor's stamps are against the motion they record (s; its datasheet's filter
    group delay, or a link's fixed latency; negative: stamped early); subtracted from
    its stamps before the sensors are aligned (``signal.stamp_delay``).

    wrist_joint_behind_hand_m (beyond the paper; default 0, the paper's wrist
    at P1): the wrist sensor sits on the forearm at the wrist joint, this far
    behind the hand grip point P1 along the racket's long axis. The hand then
    grips the handle and turns with it (its mass and inertia join the racket),
    the forearm and upper arm hang on the joint as their own chain's equivalent
    mass, and the wrist reads that body's rigid-body motion at the joint (the
    modal part and the tissue filter stay at P1). Only the wrist and elbow
    waveforms change: the impulse, e_r and the grip keep Kawazoe's M_H at P1.

    elbow_model: 'paper' -- the arm chain's rigid-body response to the racket's
    rigid-body motion at P1 only (frame vibrations never reach the elbow; the
    paper leaves the elbow unsolved). 'chain' -- the same rigid two-link chain
    (shoulder fixed) driven by the predicted wrist motion, so the elbow reads
    kappa x wrist with kappa the chain's elbow/hand acceleration ratio: frame
    vibrations reach the elbow exactly as far as the wrist model lets them.
    """

    name: str
    description: str
    hand_grip_from_grip_end_m: float = quantity('m', 0.0, 0.25)
    grip_sensor_from_grip_end_m: float = quantity('m', 0.0, 0.4)
    grip_sensor_bandwidth_hz: float = quantity('Hz', 50.0, 1.0e5, default=10000.0)
    grip_sensor_height_m: float = quantity('m', -0.1, 0.1, default=0.0)
    grip_frame_id: str = 'grip_accel_link'
    wrist_frame_id: str = 'wrist_accel_link'
    elbow_frame_id: str = 'elbow_accel_link'
    hand_held_damping_factor: float = quantity('1', 1.0, 20.0, default=2.5)
    wrist_damping_factor: float = quantity('1', 1.0, 20.0, default=3.0)
    wrist_model: str = choice(('paper', 'tissue'), default='tissue')
    wrist_tissue_frequency_hz: float = quantity('Hz', 5.0, 300.0, default=40.0)
    wrist_tissue_damping_ratio: float = quantity('1', 0.05, 0.95, default=0.4)
    wrist_joint_behind_hand_m: float = quantity('m', 0.0, 0.15, default=0.0)
    elbow_model: str = choice(('paper', 'chain'), default='chain')
    grip_shock_axis: str = choice(SHOCK_AXIS_CHOICES, default='+z')
    wrist_shock_axis: str = choice(SHOCK_AXIS_CHOICES, default='+z')
    elbow_shock_axis: str = choice(SHOCK_AXIS_CHOICES, default='+z')
    grip_stamp_delay_s: float = quantity('s', -MAX_STAMP_DELAY_S, MAX_STAMP_DELAY_S, default=0.0)
    wrist_stamp_delay_s: float = quantity('s', -MAX_STAMP_DELAY_S, MAX_STAMP_DELAY_S, default=0.0)
    elbow_stamp_delay_s: float = quantity('s', -MAX_STAMP_DELAY_S, MAX_STAMP_DELAY_S, default=0.0)

    def per_sensor_changes(self, suffix: str) -> Dict[str, Any]:
        """{sensor: its ``<sensor><suffix>`` field} for the sensors where that field differs
        from its default (e.g. '_shock_axis': the sensors not mounted with +z on the shock axis)."""
        return {f.name[:-len(suffix)]: getattr(self, f.name) for f in fields(self)
                if f.name.endswith(suffix) and getattr(self, f.name) != f.default}
