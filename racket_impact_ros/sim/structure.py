"""Linear structure of one impact configuration and its complex modal form.

Configurations:
- ``hand``: flexible frame + stringbed mass at the impact point + hand tissue
  (spring-dampers over the hand span) + hand, forearm, upper arm as rigid
  segments with hinge joints (wrist, elbow, shoulder: stiffness and damping),
  the shoulder on the body through a translational spring-damper.
- ``free``: the frame + stringbed hung on soft suspension (freely suspended).
- ``clamped``: the stringbed mass alone on a rigid head (clamped-head COR test).

Planar (x-z) bending with small rotations plus St Venant torsion of the frame;
the arm lies on the racket's long axis extended behind the grip (Casolo's
schematic), so joints are hinges about the face-plane axis. Damping of the
frame is modal (free-free modes, zeta from sim.yaml); the hand, joints and
strings add discrete dampers, so the assembled damping is non-proportional
and the state-space matrix is diagonalised (complex modes).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np
from scipy.linalg import eig, eigh

from racket_impact_ros.model.properties import Arm, Racket, SensorLayout, Strings
from racket_impact_ros.sim._blas import single_threaded
from racket_impact_ros.sim.beam import hermite_row, linear_row
from racket_impact_ros.sim.frame import Frame, rim_half_width
from racket_impact_ros.sim.parameters import ArmAttachment, StringbedModel

LBF = 4.4482216152605


@dataclass
class StringLaw:
    """Membrane law of the engaged strings in one direction: F = k1 d + k3 d^3."""

    k1: float
    k3: float
    row: np.ndarray  # d = row @ q (string mass minus frame anchor displacement)


@dataclass
class Structure:
    name: str
    m: np.ndarray
    c: np.ndarray
    k: np.ndarray
    surface: np.ndarray                 # displacement (+z) of the point the ball touches
    strings: List[StringLaw] = field(default_factory=list)
    outputs: Dict[str, np.ndarray] = field(default_factory=dict)   # displacement rows per channel
    translation: Optional[np.ndarray] = None                       # rigid +z translation of all bodies
    ground: List[Tuple[np.ndarray, float, float]] = field(default_factory=list)  # (row, k, c) to ground
    info: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        """Number of DOFs."""
        return self.m.shape[0]

    def modal(self) -> 'ModalSystem':
        """The structure's complex modal form."""
        return ModalSystem(self)


class ModalSystem:
    """x = [q, qdot]; xdot = A x + B u, diagonalised: x = Re(V y), ydot = lam y + G u.

    Inputs u: [ball force on the surface (+z), then one cubic string force per StringLaw].
    """

    def __init__(self, s: Structure):
        with single_threaded():
            self._build(s)

    def _build(self, s: Structure) -> None:
        n = s.n
        minv = np.linalg.inv(s.m)
        a = np.zeros((2 * n, 2 * n))
        a[:n, n:] = np.eye(n)
        a[n:, :n] = -minv @ s.k
        a[n:, n:] = -minv @ s.c
        cols = [s.surface] + [-law.row for law in s.strings]
        b = np.zeros((2 * n, len(cols)))
        for j, col in enumerate(cols):
            b[n:, j] = minv @ col
        lam, v = eig(a)
        order = np.argsort(np.abs(lam))
        lam, v = lam[order], v[:, order]
        vinv = np.linalg.inv(v)
        self.structure = s
        self.n = n
        self.a = a
        self.b = b
        self.lam = lam
        self.v = v
        self.vinv = vinv
        self.g = vinv @ b
        self.cond = float(np.linalg.cond(v))

    def disp_rows(self, rows: np.ndarray) -> np.ndarray:
        """Modal weights giving displacements rows @ q = Re(W @ y)."""
        return np.atleast_2d(rows) @ self.v[:self.n]

    def vel_rows(self, rows: np.ndarray) -> np.ndarray:
        """Modal weights giving velocities rows @ qdot = Re(W @ y)."""
        return np.atleast_2d(rows) @ self.v[self.n:]

    def frequencies_hz(self) -> Tuple[np.ndarray, np.ndarray]:
        """Damped natural frequencies (Hz) and damping ratios of the oscillatory modes (Im > 0)."""
        lam = self.lam[self.lam.imag > 1e-9]
        wn = np.abs(lam)
        order = np.argsort(wn)
        return wn[order] / (2 * np.pi), (-lam.real / wn)[order]


def _modal_damping(k: np.ndarray, m: np.ndarray, zeta: float, rigid: int) -> np.ndarray:
    """C = M Phi diag(2 zeta omega) Phi^T M over the flexible free-free modes."""
    w2, phi = eigh(k, m)
    w = np.sqrt(np.clip(w2, 0.0, None))
    w[:rigid] = 0.0
    mp = m @ phi
    return mp @ np.diag(2.0 * zeta * w) @ mp.T


class _Dofs:
    def __init__(self):
        self.size = 0
        self.slices: Dict[str, slice] = {}

    def add(self, name: str, count: int) -> slice:
        """Append ``count`` DOFs named ``name``; returns their slice."""
        sl = slice(self.size, self.size + count)
        self.slices[name] = sl
        self.size += count
        return sl


def _row(n: int, sl: slice, values: np.ndarray) -> np.ndarray:
    r = np.zeros(n)
    r[sl] = values
    return r


def string_laws_geometry(racket: Racket, strings: Strings, model: StringbedModel, x: float, y: float,
                         tension_lb: float) -> List[Tuple[float, float, List[Tuple[float, float, float]]]]:
    """Per direction (mains, crosses): (k1, k3, anchors [(x, y, share)]) for a load at (x, y) on the face.

    A string with pre-tension S0 loaded transversely at distances a, b from its
    anchors: F = S0 g d + A E g^2 d^3 / (2 (a + b)), g = 1/a + 1/b (at the centre
    of a string of half-length Ls this is 2 S0/Ls d + A E d^3/Ls^3).
    """
    s0 = tension_lb * LBF
    ae = np.pi * strings.diameter_m ** 2 / 4.0 * strings.youngs_modulus_pa
    xc, lf, wf = racket.face_centre_from_grip_end_m, racket.face_half_length_m, racket.face_half_width_m
    out = []
    # mains: along x at lateral y, anchored where the rim crosses lateral y
    half_l = lf * np.sqrt(max(1.0 - (y / wf) ** 2, 0.0))
    x_lo, x_hi = xc - half_l, xc + half_l
    a = max(x - x_lo, model.min_segment_m)
    b = max(x_hi - x, model.min_segment_m)
    g = 1.0 / a + 1.0 / b
    n_m = model.main_strings_engaged
    out.append((n_m * s0 * g, n_m * ae * g * g / (2 * (a + b)), [(x_lo, y, b / (a + b)), (x_hi, y, a / (a + b))]))
    # crosses: along y at x, anchored on the rim sides
    half_w = float(rim_half_width(racket, x))
    a = max(half_w - y, model.min_segment_m)
    b = max(y + half_w, model.min_segment_m)
    g = 1.0 / a + 1.0 / b
    n_c = model.cross_strings_engaged
    out.append((n_c * s0 * g, n_c * ae * g * g / (2 * (a + b)), [(x, half_w, b / (a + b)), (x, -half_w, a / (a + b))]))
    return out


@dataclass
class _Assembly:
    """M, C, K being assembled over the frame's DOFs and the configuration's extra ones."""

    frame: Frame
    m: np.ndarray
    c: np.ndarray
    k: np.ndarray
    bend: slice
    tors: slice
    ground: List[Tuple[np.ndarray, float, float]] = field(default_factory=list)

    @property
    def n(self) -> int:
        """Number of DOFs assembled so far."""
        return self.m.shape[0]

    def frame_row(self, px: float, py: float) -> np.ndarray:
        """Displacement of the frame point (px along the axis, py across it; m) per DOF."""
        r = np.zeros(self.n)
        r[self.bend] = hermite_row(self.frame.nodes, px)
        r[self.tors] = py * linear_row(self.frame.nodes, px)
        return r

    def spring(self, r: np.ndarray, kv: float, cv: float) -> None:
        """A spring-damper (N/m or N m/rad, N s/m or N m s/rad) on the relative motion r."""
        self.k += kv * np.outer(r, r)
        self.c += cv * np.outer(r, r)


def _clamped_structure(racket: Racket, strings: Strings, stringbed: StringbedModel, x: float, y: float,
                       tension_lb: float) -> Structure:
    """The stringbed's effective mass alone on a rigid head (clamped-head COR test)."""
    laws = string_laws_geometry(racket, strings, stringbed, x, y, tension_lb)
    k1 = sum(law[0] for law in laws)
    m = np.array([[stringbed.effective_mass_kg]])
    cc = np.array([[2 * stringbed.damping_ratio * np.sqrt(k1 * stringbed.effective_mass_kg)]])
    one = np.array([1.0])
    return Structure('clamped', m, cc, np.array([[k1]]), surface=one,
                     strings=[StringLaw(0.0, law[1], one) for law in laws],
                     translation=one, ground=[(one, k1, float(cc[0, 0]))], info={'string_k1': k1})


def _frame_assembly(frame: Frame, frame_hit: bool, hand: bool) -> Tuple[_Assembly, Optional[slice], Optional[slice],
                                                                       Optional[slice]]:
    """The frame's bending and torsion with modal damping, and the slices of the string,
    arm (4) and hand-roll DOFs (None where the configuration has none)."""
    nn = frame.n_nodes
    dofs = _Dofs()
    sb = dofs.add('bend', 2 * nn)
    st = dofs.add('tors', nn)
    ss = dofs.add('string', 1) if not frame_hit else None
    sa = dofs.add('arm', 4) if hand else None
    sr = dofs.add('roll', 1) if hand else None
    n = dofs.size
    asm = _Assembly(frame, np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)), sb, st)
    asm.m[sb, sb] = frame.mb
    asm.k[sb, sb] = frame.kb
    asm.m[st, st] = frame.mt
    asm.k[st, st] = frame.kt
    asm.c[sb, sb] = _modal_damping(frame.kb, frame.mb, frame.model.bending_damping_ratio, rigid=2)
    asm.c[st, st] = _modal_damping(frame.kt, frame.mt, frame.model.torsion_damping_ratio, rigid=1)
    return asm, ss, sa, sr


def _attach_stringbed(asm: _Assembly, ss: slice, strings: Strings, stringbed: StringbedModel, x: float, y: float,
                      tension_lb: float, translation: np.ndarray) -> Tuple[np.ndarray, List[StringLaw], float]:
    """The stringbed's effective mass (reserved out of the beam's strings mass) on the string
    DOF, held by the engaged strings' membrane laws anchored on the rim, with stiffness-
    proportional damping; returns the impact surface's row, the laws and their total k1 (N/m)."""
    ms = asm.frame.reserved_mass_kg
    e_s = _row(asm.n, ss, [1.0])
    asm.m[ss, ss] += ms
    translation[ss] = 1.0
    laws: List[StringLaw] = []
    k1_total = 0.0
    for k1, k3, anchors in string_laws_geometry(asm.frame.racket, strings, stringbed, x, y, tension_lb):
        d = e_s - sum(share * asm.frame_row(ax, ay) for ax, ay, share in anchors)
        asm.k += k1 * np.outer(d, d)
        laws.append(StringLaw(k1, k3, d))
        k1_total += k1
    for law in laws:
        asm.c += 2 * stringbed.damping_ratio * np.sqrt(law.k1 * ms) * law.k1 / k1_total * np.outer(law.row, law.row)
    return e_s, laws, k1_total


def _suspend(asm: _Assembly, attach: Optional[ArmAttachment]) -> None:
    """Soft suspension near both ends (``free_suspension_hz``) and in roll: freely suspended."""
    racket = asm.frame.racket
    w_s = 2 * np.pi * (attach.free_suspension_hz if attach is not None else 1.0)
    for px in (0.02, racket.length_m - 0.02):
        r = asm.frame_row(px, 0.0)
        asm.k += 0.5 * racket.mass_kg * w_s ** 2 * np.outer(r, r)
        asm.ground.append((r, 0.5 * racket.mass_kg * w_s ** 2, 0.0))
    roll_i = float(np.ones(asm.frame.n_nodes) @ asm.frame.mt @ np.ones(asm.frame.n_nodes))
    r = asm.frame_row(0.02, 1.0) - asm.frame_row(0.02, 0.0)
    asm.k += roll_i * w_s ** 2 * np.outer(r, r)


def _attach_arm(asm: _Assembly, sa: slice, sr: slice, arm: Arm, layout: SensorLayout, attach: ArmAttachment,
                translation: np.ndarray) -> Tuple[Dict[str, np.ndarray], dict]:
    """Upper arm, forearm and hand as rigid segments on hinges (shoulder on the body through
    a translational spring-damper), the hand holding the handle through tissue springs over
    its span and in roll; returns the wrist and elbow sensors' rows and the geometry (m)."""
    racket = asm.frame.racket
    n = asm.n
    p1 = layout.hand_grip_from_grip_end_m
    x_w = p1 - attach.wrist_joint_from_grip_point_m
    x_e = x_w - arm.forearm_length_m
    x_s = x_e - arm.upper_arm_length_m
    i_z, i_ua, i_fa, i_h = sa.start, sa.start + 1, sa.start + 2, sa.start + 3

    def arm_row(body: str, px: float) -> np.ndarray:
        r = np.zeros(n)
        r[i_z] = 1.0
        if body == 'upper':
            r[i_ua] = px - x_s
            return r
        r[i_ua] = x_e - x_s
        if body == 'fore':
            r[i_fa] = px - x_e
            return r
        r[i_fa] = x_w - x_e
        r[i_h] = px - x_w
        return r

    for body, mass, xg, radius, i_rot in (
            ('upper', arm.upper_arm_mass_kg, x_s + arm.upper_arm_com_from_shoulder_m,
             arm.upper_arm_radius_of_gyration_m, i_ua),
            ('fore', arm.forearm_mass_kg, x_e + arm.forearm_com_from_elbow_m, arm.forearm_radius_of_gyration_m, i_fa),
            ('hand', arm.hand_mass_kg, p1, attach.hand_radius_of_gyration_m, i_h)):
        rg = arm_row(body, xg)
        asm.m += mass * np.outer(rg, rg)
        asm.m[i_rot, i_rot] += mass * radius ** 2
    translation[i_z] = 1.0
    e = np.eye(n)
    asm.spring(e[i_z], attach.shoulder_translational_stiffness_n_per_m, attach.shoulder_translational_damping_ns_per_m)
    asm.ground.append((e[i_z], attach.shoulder_translational_stiffness_n_per_m,
                       attach.shoulder_translational_damping_ns_per_m))
    asm.spring(e[i_ua], attach.shoulder_stiffness_nm_per_rad, attach.shoulder_damping_nms_per_rad)
    asm.spring(e[i_fa] - e[i_ua], attach.elbow_stiffness_nm_per_rad, attach.elbow_damping_nms_per_rad)
    asm.spring(e[i_h] - e[i_fa], attach.wrist_stiffness_nm_per_rad, attach.wrist_damping_nms_per_rad)
    n_g = int(attach.grip_springs)
    xs_g = np.clip(p1 + attach.hand_span_m * (np.linspace(-0.5, 0.5, n_g) if n_g > 1 else np.zeros(1)),
                   0.003, racket.length_m)
    i_r = sr.start
    asm.m[i_r, i_r] += attach.hand_roll_inertia_kgm2
    for xg in xs_g:
        asm.spring(asm.frame_row(xg, 0.0) - arm_row('hand', xg), attach.grip_stiffness_n_per_m / n_g,
                   attach.grip_damping_ns_per_m / n_g)
        asm.spring(asm.frame_row(xg, 1.0) - asm.frame_row(xg, 0.0) - e[i_r],
                   attach.grip_torsional_stiffness_nm_per_rad / n_g, attach.grip_torsional_damping_nms_per_rad / n_g)
    asm.spring(e[i_r], attach.pronation_stiffness_nm_per_rad, attach.pronation_damping_nms_per_rad)
    outputs = {'wrist_z': arm_row('fore', x_w), 'elbow_z': arm_row('fore', x_e)}
    return outputs, dict(shoulder_x=x_s, elbow_x=x_e, wrist_x=x_w, hand_x=p1, grip_points=xs_g.tolist())


def build_structure(frame: Frame, config: str, *, x: float, y: float, frame_hit: bool,
                    strings: Strings, stringbed: StringbedModel, tension_lb: float,
                    arm: Optional[Arm] = None, layout: Optional[SensorLayout] = None,
                    attach: Optional[ArmAttachment] = None, rim_point: Optional[Tuple[float, float]] = None,
                    mount_height_m: float = 0.015) -> Structure:
    """Assemble M, C, K for an impact at (x, y) (m from the grip end, across the face);
    ``config`` in 'hand', 'free', 'clamped'."""
    racket = frame.racket
    if config == 'clamped':
        return _clamped_structure(racket, strings, stringbed, x, y, tension_lb)
    if config not in ('hand', 'free'):
        raise ValueError(f'unknown structure configuration {config!r}')
    if config == 'hand' and (arm is None or layout is None or attach is None):
        raise ValueError('hand configuration needs arm, layout and attachment parameters')
    asm, ss, sa, sr = _frame_assembly(frame, frame_hit, config == 'hand')
    translation = np.zeros(asm.n)
    translation[asm.bend.start:asm.bend.stop:2] = 1.0
    laws: List[StringLaw] = []
    info: dict = {}
    if frame_hit:
        px, py = rim_point if rim_point is not None else (x, y)
        surface = asm.frame_row(px, py)
        info['rim_point'] = (px, py)
        rc = asm.frame_row(racket.face_centre_from_grip_end_m, 0.0)
        asm.m += frame.reserved_mass_kg * np.outer(rc, rc)
    else:
        surface, laws, info['string_k1'] = _attach_stringbed(asm, ss, strings, stringbed, x, y, tension_lb,
                                                             translation)
    x_grip = layout.grip_sensor_from_grip_end_m if layout is not None else 0.21
    outputs = {'grip_z': _row(asm.n, asm.bend, hermite_row(frame.nodes, x_grip)),
               'grip_y': _row(asm.n, asm.tors, -mount_height_m * linear_row(frame.nodes, x_grip))}
    if config == 'free':
        _suspend(asm, attach)
    else:
        arm_outputs, geometry = _attach_arm(asm, sa, sr, arm, layout, attach, translation)
        outputs.update(arm_outputs)
        info.update(geometry)
    return Structure(config, asm.m, asm.c, asm.k, surface=surface, strings=laws, outputs=outputs,
                     translation=translation, ground=asm.ground, info=info)
