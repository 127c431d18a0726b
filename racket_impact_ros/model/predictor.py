"""Kawazoe predictor: rebound power and shock for one racket configuration.

``Predictor(racket, ball, strings, arm, layout)`` precomputes everything that
depends only on the configuration (fitted force laws, the monotone series
force table, the modal model, the arm's equivalent mass M_H, the racket-arm
centre of mass and inertia, the swing inertia) so that one ``predict()`` is a
handful of interpolations plus the vectorised waveforms.

Conventions: positions in m from the grip end; speeds as magnitudes in m/s
(ball towards the racket, racket towards the ball); accelerations positive
along the impact force (docs/CONTRACTS.md). Pure Python, no ROS imports.
"""
from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from racket_impact_ros.model.arm import ArmChain, hand_shock_force_eq22
from racket_impact_ros.model.contact import (ContactApproximation, NumericalContact, approximate_contact,
                                             half_sine_spectrum, numerical_contact)
from racket_impact_ros.model.energy import (ball_speed_out_mps, ball_string_loss_j, cor_from_losses,
                                            rebound_power_coefficient, swing_inertia_kgm2, vibration_energy_j)
from racket_impact_ros.model.modal import ModalModel, modal_model
from racket_impact_ros.model.properties import Arm, Ball, Racket, SensorLayout, Strings
from racket_impact_ros.model.reduced_mass import (SystemMass, free_racket, racket_arm_system,
                                                  racket_hand_joint_system)
from racket_impact_ros.model.restoring import (RestoringLaw, SeriesTable, build_series_table, law_from_config,
                                               stringbed_law)
from racket_impact_ros.model.shock import modal_acceleration, shock_peak_force_eq28, tissue_filtered_acceleration
from racket_impact_ros.model.tissue import TissueSDOF

SENSORS = ('grip', 'wrist', 'elbow')
SUPPORTS = ('free', 'hand')
#: Length (s) of the predicted waveforms, and of the peak search, unless asked otherwise.
DEFAULT_DURATION_S = 0.1


@dataclass
class ShockState:
    """Per-impact quantities of the racket-arm system that the waveforms need (SI)."""

    contact: ContactApproximation
    vibration_energy_j: float
    cor_e_r: float
    e_r_clipped: bool
    peak_force_n: float  # S_0max, Eq 28
    phi_impact: np.ndarray


#: Record keys (``Prediction.to_dict``) spelled differently from their field: capital N, J.
RECORD_KEY_FIELDS = {'impulse_Ns': 'impulse_ns', 'impulse_numerical_Ns': 'impulse_numerical_ns',
                     'mean_force_N': 'mean_force_n', 'peak_force_N': 'peak_force_n',
                     'peak_force_numerical_N': 'peak_force_numerical_n',
                     'ball_string_energy_J': 'ball_string_energy_j', 'vibration_energy_J': 'vibration_energy_j'}


@dataclass
class Prediction:
    """One impact's prediction. Every number SI; see ``to_dict`` for the keys.

    waveforms maps sensor name -> acceleration (m/s^2) sampled at t_s (s from
    contact start) when requested.
    """

    parameters: Dict[str, object] = field(repr=False)
    ball_speed_in_mps: float
    racket_speed_mps: float
    location_m: float
    support: str
    relative_speed_mps: float
    reduced_mass_kg: float
    reduced_mass_racket_arm_kg: float
    hand_equivalent_mass_kg: float
    system_com_from_grip_end_m: float
    system_inertia_kgm2: float
    stiffness_n_per_m: float
    contact_time_s: float
    contact_time_numerical_s: Optional[float]
    impulse_ns: float
    impulse_numerical_ns: Optional[float]
    mean_force_n: float
    peak_force_n: float
    peak_force_numerical_n: Optional[float]
    vibration_energy_j: float
    ball_string_energy_j: float
    cor_e_r: float
    rebound_power_coefficient_e: float
    ball_speed_out_mps: float
    shock_contact_time_s: float
    shock_peak_force_n: float
    hand_shock_force_peak_n: float
    elbow_shock_force_peak_n: float
    shoulder_shock_force_peak_n: float
    grip_peak_accel_mps2: float
    wrist_peak_accel_mps2: float
    elbow_peak_accel_mps2: float
    modes: List[Dict[str, float]]
    flags: List[str]
    sample_rate_hz: float
    duration_s: float
    wrist_model: str = 'paper'
    elbow_model: str = 'paper'
    wrist_tissue_stiffness_n_per_m: Optional[float] = None
    wrist_tissue_damping_ns_per_m: Optional[float] = None
    elbow_per_wrist_accel_ratio: float = 0.0
    roll_compliance_per_kg: float = 0.0
    t_s: Optional[np.ndarray] = field(default=None, repr=False)
    waveforms: Optional[Dict[str, np.ndarray]] = field(default=None, repr=False)

    def to_dict(self, include_waveforms: bool = False, include_inputs: bool = True) -> Dict[str, object]:
        """JSON-ready dict with SI keys (waveforms as lists only on request; without the
        ``inputs`` object when ``include_inputs`` is False: the copies of the five parameter
        objects are a third of a prediction's cost, and the event record does not carry them)."""
        out: Dict[str, object] = {'schema': 'racket_impact/prediction', 'version': 1}
        if include_inputs:
            inputs = {name: dataclasses.asdict(obj) for name, obj in self.parameters.items()}
            inputs.update(ball_speed_in_mps=self.ball_speed_in_mps, racket_speed_mps=self.racket_speed_mps,
                          location_m=self.location_m, support=self.support, sample_rate_hz=self.sample_rate_hz,
                          duration_s=self.duration_s)
            out['inputs'] = inputs
        skip = {'parameters', 't_s', 'waveforms', 'ball_speed_in_mps', 'racket_speed_mps', 'location_m',
                'support', 'sample_rate_hz', 'duration_s'}
        for f in dataclasses.fields(self):
            if f.name not in skip:
                out[f.name] = getattr(self, f.name)
        # the task's spelling of some keys (capital N for newton, J for joule)
        for key, name in RECORD_KEY_FIELDS.items():
            out[key] = out.pop(name)
        out['location_from_grip_end_m'] = self.location_m
        out['support'] = self.support
        if include_waveforms and self.waveforms is not None:
            out['t_s'] = self.t_s.tolist()
            out['waveforms_mps2'] = {k: v.tolist() for k, v in self.waveforms.items()}
        return out

    def value(self, key: str) -> Any:
        """One scalar by its ``to_dict`` key (e.g. 'peak_force_N'), without building the dict."""
        return getattr(self, RECORD_KEY_FIELDS.get(key, key))

    def to_json(self, include_waveforms: bool = False) -> str:
        """``to_dict`` serialised as one JSON object."""
        return json.dumps(self.to_dict(include_waveforms), allow_nan=False)


class Predictor:
    """Closed-form Kawazoe model for one racket/ball/strings/arm/layout.

    Attributes (precomputed): ball_law, string_law, table (SeriesTable),
    modes (ModalModel), chain (ArmChain), hand_mass_kg (M_H), free
    (SystemMass of the racket), system (SystemMass of racket + M_H),
    grip_damping / wrist_damping (per-mode ratios in use), tissue (TissueSDOF
    of the hand, or None for the paper's wrist), elbow_per_wrist (kappa, the
    chain's elbow/hand acceleration ratio, M_H a_b theta_b'' per newton).

    Wrist and elbow per ``layout.wrist_model`` / ``layout.elbow_model``
    (``SensorLayout``): 'paper' reproduces Kawazoe's Eq 29 + 30 at P1 and the
    rigid-body chain; 'tissue' filters the racket motion at P1 through the
    hand-tissue SDOF (``racket_impact_ros.model.tissue``), 'chain' drives the
    rigid arm chain with the predicted wrist motion.
    """

    def __init__(self, racket: Racket, ball: Ball, strings: Strings, arm: Arm, layout: SensorLayout,
                 table_max_force_n: float = 5.0e4) -> None:
        self.racket, self.ball, self.strings, self.arm, self.layout = racket, ball, strings, arm, layout
        if layout.hand_grip_from_grip_end_m >= racket.com_from_grip_end_m:
            raise ValueError(f'layout {layout.name}: hand_grip_from_grip_end_m must lie below the racket centre '
                             f'of mass ({racket.com_from_grip_end_m} m)')
        if layout.grip_sensor_from_grip_end_m > racket.length_m:
            raise ValueError(f'layout {layout.name}: grip_sensor_from_grip_end_m beyond the racket length')
        self.ball_law: RestoringLaw = law_from_config(ball.force_law)
        self.string_law: RestoringLaw = stringbed_law(strings)
        self.table: SeriesTable = build_series_table(self.ball_law, self.string_law, max_force_n=table_max_force_n)
        self.modes: ModalModel = modal_model(racket)
        self.chain = ArmChain.from_arm(arm)
        self.hand_mass_kg = self.chain.effective_mass_at_hand()
        self.hand_grip_m = layout.hand_grip_from_grip_end_m
        self.grip_sensor_m = layout.grip_sensor_from_grip_end_m
        self.free: SystemMass = free_racket(racket)
        self.system: SystemMass = racket_arm_system(racket, self.hand_mass_kg, self.hand_grip_m)
        self.grip_damping = self.modes.damping_ratio * layout.hand_held_damping_factor
        self.wrist_damping = self.grip_damping * layout.wrist_damping_factor
        self._sensor_phi = np.stack([self.modes.shape_at(self.grip_sensor_m), self.modes.shape_at(self.hand_grip_m)])
        self._sensor_damping = np.stack([self.grip_damping, self.wrist_damping])
        self.wrist_point_m, self.wrist_system, self.elbow_per_wrist = self._wrist_body(racket, arm, layout)
        self.tissue: Optional[TissueSDOF] = None
        if layout.wrist_model == 'tissue':
            self.tissue = TissueSDOF(layout.wrist_tissue_frequency_hz, layout.wrist_tissue_damping_ratio)
        elif layout.wrist_model != 'paper':
            raise ValueError(f"layout {layout.name}: wrist_model must be 'paper' or 'tissue', got {layout.wrist_model!r}")
        if layout.elbow_model not in ('paper', 'chain'):
            raise ValueError(f"layout {layout.name}: elbow_model must be 'paper' or 'chain', got {layout.elbow_model!r}")
        self.swing_inertia_kgm2 = swing_inertia_kgm2(arm, racket, self.hand_grip_m)
        self._base_flags = ['wrist_tissue_sdof' if self.tissue is not None else 'wrist_racket_motion_at_hand',
                            'elbow_rigid_body_only' if layout.elbow_model == 'paper' else 'elbow_rigid_chain']
        if layout.wrist_joint_behind_hand_m > 0.0:
            self._base_flags.append('wrist_at_joint_behind_hand')
        if self.modes.source == 'beam_model':
            self._base_flags.append('modes_from_beam_model')
        self._numerical = lru_cache(maxsize=256)(self._numerical_uncached)

    def _wrist_body(self, racket: Racket, arm: Arm, layout: SensorLayout) -> Tuple[float, SystemMass, float]:
        """(wrist sensor position m from the grip end, the rigid body whose motion
        there it reads, kappa = elbow / wrist acceleration of the chain it drives).

        Paper: P1 on the racket + M_H system. Wrist joint behind the hand
        (``layout.wrist_joint_behind_hand_m`` > 0): the joint on the racket +
        gripping hand + hinged forearm-and-upper-arm body, whose chain (the arm
        without the hand) the joint drives."""
        behind = float(layout.wrist_joint_behind_hand_m)
        if behind <= 0.0:
            return self.hand_grip_m, self.system, self.chain.elbow_per_hand_acceleration()
        chain = ArmChain.from_arm(arm, include_hand=False)
        joint = self.hand_grip_m - behind
        body = racket_hand_joint_system(racket, arm.hand_mass_kg, arm.hand_mass_kg * arm.hand_radius_of_gyration_m ** 2,
                                        self.hand_grip_m, chain.effective_mass_at_hand(), joint)
        return joint, body, chain.elbow_per_hand_acceleration()

    # ----------------------------------------------------------------- checks
    def location_flags(self, location_m: float) -> List[str]:
        """Flags for an impact location; ValueError off the frame."""
        r = self.racket
        if not np.isfinite(location_m) or location_m < 0.0 or location_m > r.length_m:
            raise ValueError(f'location {location_m:g} m is off the frame of {r.name} (0 to {r.length_m:g} m '
                             'from the grip end)')
        if abs(location_m - r.face_centre_from_grip_end_m) > r.face_half_length_m:
            return ['location_off_face']
        return []

    @staticmethod
    def _check_speed(name: str, value: float) -> float:
        value = float(value)
        if not np.isfinite(value) or value < 0.0:
            raise ValueError(f'{name} must be a finite speed >= 0 m/s (a magnitude), got {value:g}')
        return value

    # ------------------------------------------------------------- physics
    def swing_speed_mps(self, location_m: np.ndarray, torque_nm: Optional[float] = None) -> np.ndarray:
        """Racket speed (m/s) at ``location_m`` from the swing model L_X sqrt(pi N_s / I_s)."""
        torque = self.arm.shoulder_torque_nm if torque_nm is None else float(torque_nm)
        lever = self.arm.upper_arm_length_m + self.arm.forearm_length_m + np.asarray(location_m) - self.hand_grip_m
        return lever * np.sqrt(np.pi * torque / self.swing_inertia_kgm2)

    def _energy(self, contact: ContactApproximation, phi_j: np.ndarray):
        spectrum = half_sine_spectrum(self.modes.frequency_hz, contact.peak_force_n, contact.contact_time_s)
        e1 = vibration_energy_j(phi_j, spectrum)
        e2 = ball_string_loss_j(self.ball.mass_kg, contact.reduced_mass_kg, contact.relative_speed_mps,
                                self.strings.cor_ball_strings)
        e_r, clipped = cor_from_losses(e1, e2, self.ball.mass_kg, contact.reduced_mass_kg,
                                       contact.relative_speed_mps)
        return e1, e2, e_r, clipped

    def _contact(self, reduced_mass_kg: float, relative_speed_mps: float) -> ContactApproximation:
        return approximate_contact(self.table, self.ball.mass_kg, reduced_mass_kg, relative_speed_mps,
                                   self.strings.cor_ball_strings)

    def shock_state(self, location_m: float, relative_speed_mps: float,
                    phi_impact: Optional[np.ndarray] = None, roll_compliance_per_kg: float = 0.0) -> ShockState:
        """Contact, vibration energy, e_r and S_0max (Eq 28) of the racket-arm system;
        roll_compliance_per_kg: an off-axis hit's roll compliance (1/kg, ``SystemMass.reduced_mass``)."""
        phi_j = self.modes.shape_at(location_m) if phi_impact is None else phi_impact
        m_r = float(self.system.reduced_mass(location_m, roll_compliance_per_kg))
        contact = self._contact(m_r, relative_speed_mps)
        e1, _e2, e_r, clipped = self._energy(contact, phi_j)
        s0max = shock_peak_force_eq28(relative_speed_mps, e_r, self.ball.mass_kg, m_r, contact.contact_time_s)
        return ShockState(contact=contact, vibration_energy_j=e1, cor_e_r=e_r, e_r_clipped=clipped,
                          peak_force_n=s0max, phi_impact=phi_j)

    def _waveforms_from_state(self, state: ShockState, location_m: float, t_s: np.ndarray,
                              onset: str = 'duhamel') -> Dict[str, np.ndarray]:
        t_c, s0 = state.contact.contact_time_s, state.peak_force_n
        pulse = np.where((t_s >= 0.0) & (t_s <= t_c), s0 * np.sin(np.pi * np.clip(t_s, 0.0, t_c) / t_c), 0.0)
        per_force = self.rigid_accel_per_force(location_m)
        rigid_grip, rigid_wrist = per_force['grip'], per_force['wrist']
        wrist_rigid = pulse * rigid_wrist
        if self.tissue is None:  # the paper's wrist: the racket's own motion at P1
            modal = modal_acceleration(t_s, s0, t_c, self.modes.omega_rad_s, self._sensor_damping,
                                       self._sensor_phi, state.phi_impact, onset=onset)
            grip, wrist = pulse * rigid_grip + modal[0], wrist_rigid + modal[1]
        else:  # that motion through the hand tissue, closed form
            grip = pulse * rigid_grip + modal_acceleration(t_s, s0, t_c, self.modes.omega_rad_s, self.grip_damping,
                                                           self._sensor_phi[0], state.phi_impact, onset=onset)
            wrist = tissue_filtered_acceleration(t_s, s0, t_c, rigid_wrist, self.modes.omega_rad_s,
                                                 self.wrist_damping, self._sensor_phi[1] * state.phi_impact,
                                                 self.tissue, onset)
        if self.layout.elbow_model == 'paper':  # chain driven by the racket's rigid-body motion at P1 only
            elbow = wrist_rigid * self.elbow_per_wrist
        else:  # chain driven by the predicted wrist motion
            elbow = wrist * self.elbow_per_wrist
        return {'grip': grip, 'wrist': wrist, 'elbow': elbow}

    def waveforms(self, location_m: float, relative_speed_mps: float, t_s: np.ndarray,
                  onset: str = 'duhamel', roll_compliance_per_kg: float = 0.0) -> Dict[str, np.ndarray]:
        """Shock-axis accelerations (m/s^2) at grip sensor, wrist and elbow at times ``t_s`` (s).

        Racket-arm system; t = 0 is the start of contact. Cheap enough to be
        called many times by an inverse fit (no flags, no rebound numbers).
        """
        t = np.asarray(t_s, dtype=float)
        state = self.shock_state(location_m, relative_speed_mps, roll_compliance_per_kg=roll_compliance_per_kg)
        return self._waveforms_from_state(state, location_m, t, onset)

    def rigid_accel_per_force(self, location_m: float) -> Dict[str, float]:
        """Rigid-body acceleration per newton of impact force (1/kg): racket at the grip sensor and at the wrist.

        'wrist' is the rigid-body motion at the wrist sensor, P1 of the racket +
        M_H, or the wrist joint of the gripping-hand body (``_wrist_body``; before any tissue
        filter; the tissue model has H(0) = 1, so it is also the wrist's
        low-frequency gain), 'elbow' the chain's response to it.
        """
        wrist = float(self.wrist_system.rigid_accel_per_force(location_m, self.wrist_point_m))
        return {'grip': float(self.system.rigid_accel_per_force(location_m, self.grip_sensor_m)),
                'wrist': wrist, 'elbow': wrist * self.elbow_per_wrist}

    def _numerical_uncached(self, reduced_mass_kg: float, ball_speed: float, racket_speed: float) -> NumericalContact:
        return numerical_contact(self.table, self.ball.mass_kg, reduced_mass_kg, ball_speed, racket_speed,
                                 cor=self.strings.cor_ball_strings)

    def numerical_contact(self, location_m: float, ball_speed_in_mps: float, racket_speed_mps: float,
                          support: str = 'free', roll_compliance_per_kg: float = 0.0) -> NumericalContact:
        """Time-integrated contact reference (cached per reduced mass and speeds)."""
        system = self.free if support == 'free' else self.system
        m_r = float(system.reduced_mass(location_m, roll_compliance_per_kg))
        return self._numerical(round(m_r, 12), round(float(ball_speed_in_mps), 9), round(float(racket_speed_mps), 9))

    def _rebound_contact(self, support: str, shock, location_m: float, v_rel: float, phi_j: np.ndarray,
                         roll_compliance_per_kg: float = 0.0):
        """The contact the rebound numbers use and its energy balance: the racket-arm
        system's (the shock state's) for support 'hand', the free racket's otherwise (with an
        off-axis hit's roll compliance, 1/kg).
        Returns (contact, vibration energy E_1 J, ball/string loss E_2 J, e_r, e_r clipped)."""
        if support == 'hand':
            contact = shock.contact
            e2 = ball_string_loss_j(self.ball.mass_kg, contact.reduced_mass_kg, v_rel, self.strings.cor_ball_strings)
            return contact, shock.vibration_energy_j, e2, shock.cor_e_r, shock.e_r_clipped
        contact = self._contact(float(self.free.reduced_mass(location_m, roll_compliance_per_kg)), v_rel)
        e1, e2, e_r, clipped = self._energy(contact, phi_j)
        return contact, e1, e2, e_r, clipped

    def _joint_shock_forces(self, peak_force_n: float, location_m: float) -> Tuple[float, float, float]:
        """Hand, elbow and shoulder shock forces (N) at the contact force's peak (paper Eq 22,
        16, 15; the paper's signs), for an impact location_m (m) from the grip end."""
        r = self.racket
        p1_to_com = r.com_from_grip_end_m - self.hand_grip_m
        s1 = float(hand_shock_force_eq22(peak_force_n, r.mass_kg, r.inertia_com_kgm2 + r.mass_kg * p1_to_com ** 2,
                                         location_m - self.hand_grip_m, p1_to_com, self.hand_mass_kg))
        s2 = float(self.chain.elbow_force_eq16(s1))
        return s1, s2, float(self.chain.shoulder_force_eq15(s2))

    def predict(self, ball_speed_in_mps: float, racket_speed_mps: float, location_m: float,
                support: str = 'free', sample_rate_hz: float = 20000.0, duration_s: float = DEFAULT_DURATION_S,
                waveforms: bool = True, numerical: bool = False, onset: str = 'duhamel',
                roll_compliance_per_kg: float = 0.0) -> Prediction:
        """Predict one impact.

        ball_speed_in_mps / racket_speed_mps: magnitudes (m/s) before impact;
        location_m: impact point, m from the grip end; support: 'free' (racket
        alone, the paper's assumption for power) or 'hand' (racket-arm) for
        the rebound numbers -- the shock always uses the racket-arm system.
        numerical=True adds the time-integrated contact reference.
        roll_compliance_per_kg (beyond the paper, whose impacts lie on the long axis): an
        off-axis hit's roll compliance delta = y^2 / I_roll (1/kg, ``SystemMass.reduced_mass``)
        added to 1 / M_r of both systems (flag ``off_axis_roll``); 0 on the axis.
        """
        if support not in SUPPORTS:
            raise ValueError(f"support must be 'free' or 'hand', got {support!r}")
        v_in = self._check_speed('ball speed', ball_speed_in_mps)
        v_r = self._check_speed('racket speed', racket_speed_mps)
        v_rel = v_in + v_r
        if v_rel <= 0.0:
            raise ValueError('ball speed + racket speed must be > 0 m/s')
        if not (sample_rate_hz > 0 and np.isfinite(sample_rate_hz)):
            raise ValueError(f'sample rate must be > 0 Hz, got {sample_rate_hz:g}')
        if not (duration_s > 0 and np.isfinite(duration_s)):
            raise ValueError(f'duration must be > 0 s, got {duration_s:g}')
        location_m = float(location_m)
        flags = list(self._base_flags) + self.location_flags(location_m)
        phi_j = self.modes.shape_at(location_m)
        roll = float(roll_compliance_per_kg)
        if not (np.isfinite(roll) and roll >= 0.0):
            raise ValueError(f'roll compliance must be finite and >= 0 1/kg, got {roll:g}')
        if roll > 0.0:
            flags.append('off_axis_roll')
        shock = self.shock_state(location_m, v_rel, phi_j, roll)
        contact, e1, e2, e_r, clipped = self._rebound_contact(support, shock, location_m, v_rel, phi_j, roll)
        if clipped or shock.e_r_clipped:
            flags.append('e_r_clipped')
        if not (contact.within_table and shock.contact.within_table):
            flags.append('force_beyond_table')
        m_r = contact.reduced_mass_kg
        e = float(rebound_power_coefficient(e_r, self.ball.mass_kg, m_r))
        v_out = float(ball_speed_out_mps(e, v_in, v_r))

        n = max(int(round(duration_s * sample_rate_hz)), 1)
        t = np.arange(n) / sample_rate_hz
        waves = self._waveforms_from_state(shock, location_m, t, onset)
        peaks = {k: float(np.max(np.abs(v))) for k, v in waves.items()}

        s1, s2, s3 = self._joint_shock_forces(shock.peak_force_n, location_m)

        num_t = num_j = num_f = None
        if numerical:
            ref = self.numerical_contact(location_m, v_in, v_r, support, roll)
            num_t, num_j, num_f = ref.contact_time_s, ref.impulse_ns, ref.peak_force_n
        k_t = c_t = None
        if self.tissue is not None:  # implied hand-tissue spring/damper driving M_H
            k_t, c_t = (float(v) for v in self.tissue.stiffness_damping(self.hand_mass_kg))
        modes = [{'frequency_hz': float(f), 'damping_ratio': float(z), 'grip_damping_ratio': float(zg),
                  'wrist_damping_ratio': float(zw), 'shape_at_impact_per_sqrt_kg': float(p)}
                 for f, z, zg, zw, p in zip(self.modes.frequency_hz, self.modes.damping_ratio, self.grip_damping,
                                            self.wrist_damping, phi_j)]
        return Prediction(
            parameters={'racket': self.racket, 'ball': self.ball, 'strings': self.strings, 'arm': self.arm,
                        'layout': self.layout},
            ball_speed_in_mps=v_in, racket_speed_mps=v_r, location_m=location_m, support=support,
            relative_speed_mps=v_rel, reduced_mass_kg=m_r, reduced_mass_racket_arm_kg=shock.contact.reduced_mass_kg,
            hand_equivalent_mass_kg=self.hand_mass_kg, system_com_from_grip_end_m=self.system.com_m,
            system_inertia_kgm2=self.system.inertia_kgm2, stiffness_n_per_m=contact.stiffness_n_per_m,
            contact_time_s=contact.contact_time_s, contact_time_numerical_s=num_t,
            impulse_ns=contact.impulse_ns, impulse_numerical_ns=num_j,
            mean_force_n=contact.mean_force_n, peak_force_n=contact.peak_force_n, peak_force_numerical_n=num_f,
            vibration_energy_j=e1, ball_string_energy_j=e2, cor_e_r=e_r, rebound_power_coefficient_e=e,
            ball_speed_out_mps=v_out, shock_contact_time_s=shock.contact.contact_time_s,
            shock_peak_force_n=shock.peak_force_n, hand_shock_force_peak_n=s1, elbow_shock_force_peak_n=s2,
            shoulder_shock_force_peak_n=s3, grip_peak_accel_mps2=peaks['grip'],
            wrist_peak_accel_mps2=peaks['wrist'], elbow_peak_accel_mps2=peaks['elbow'], modes=modes, flags=flags,
            sample_rate_hz=float(sample_rate_hz), duration_s=float(duration_s),
            wrist_model=self.layout.wrist_model, elbow_model=self.layout.elbow_model,
            wrist_tissue_stiffness_n_per_m=k_t, wrist_tissue_damping_ns_per_m=c_t, roll_compliance_per_kg=roll,
            elbow_per_wrist_accel_ratio=self.elbow_per_wrist,
            t_s=t if waveforms else None, waveforms=waves if waveforms else None)
