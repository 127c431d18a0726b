"""Shock waveforms at the grip sensor, the wrist and the elbow (paper Eq 27-30).

Sign convention (docs/CONTRACTS.md): positive along the impact force, i.e.
along the incoming ball's travel. Time t in s from the start of contact,
acceleration in m/s^2.

Rigid part (Eq 27-29): A(t) = S_0(t) [1/(M_R + M_H) + (x_j - x_G)(x_s - x_G)/I_G],
S_0 the half-sine impact force, x_G and I_G of the racket-arm system.

Modal part, one term per mode. The paper's Eq 30 is the free vibration
-(2 pi f_k)^2 r_ijk S(2 pi f_k) exp(-zeta_k 2 pi f_k t) sin(2 pi f_k t)
started at t = 0. That amplitude r S is what each mode keeps *after* the
pulse; during the pulse the mode is still being driven. The default here
(``onset='duhamel'``) is therefore the exact (Duhamel) response of each damped
mass-normalised modal oscillator q'' + 2 zeta w q' + w^2 q = phi_j S_0(t) to
the half-sine, evaluated in closed form: causal during contact, and after the
pulse equal to Eq 30 with the phase referred to the pulse centre T_c/2 and the
sign of the (signed) spectrum, i.e. -w^2 r R(f) e^{...} sin(w (t - T_c/2)) for
light damping. ``onset='paper'`` reproduces Eq 30 literally (from t = 0).

The elbow in the paper's reading (layout elbow_model 'paper') gets the
rigid-body chain estimate only (the paper leaves the elbow's vibrations
unsolved): a_P2 = a_b theta_b'' with theta'' = M^-1 j S_1(t) and
S_1 = M_H a_P1,rigid the force pushing the hand. Beyond the paper
(``tissue_filtered_acceleration``, ``racket_impact_ros.model.tissue``): the
wrist sensor reads a_P1 through the hand-tissue SDOF, in closed form, and
elbow_model 'chain' drives the same chain with that wrist motion.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Tuple

import numpy as np

from racket_impact_ros.model.contact import half_sine, half_sine_spectrum
from racket_impact_ros.model.exponentials import causal_exp_outer

if TYPE_CHECKING:
    from racket_impact_ros.model.tissue import TissueSDOF


def modal_acceleration(t_s: np.ndarray, peak_force_n: float, contact_time_s: float,
                       omega_rad_s: np.ndarray, damping_ratio: np.ndarray,
                       phi_sensor: np.ndarray, phi_impact: np.ndarray, onset: str = 'duhamel') -> np.ndarray:
    """Sum over modes of the vibration acceleration at one or more sensors (m/s^2).

    omega_rad_s and phi_impact: (n_modes,) (rad/s, kg^-1/2). damping_ratio and
    phi_sensor: (n_modes,) for one sensor, giving an (N,) result, or
    (n_sensors, n_modes) giving (n_sensors, N) -- one exponential evaluation
    for all sensors. Pulse F_max sin(pi t/T_c) on [0, T_c]; zero before t = 0.
    """
    t = np.asarray(t_s, dtype=float)
    phi_s = np.asarray(phi_sensor, dtype=float)
    single = phi_s.ndim == 1
    phi_s = np.atleast_2d(phi_s)
    n_sensors, n_modes = phi_s.shape
    if n_modes == 0:
        out = np.zeros((n_sensors, t.size))
        return out[0] if single else out
    w = np.broadcast_to(np.asarray(omega_rad_s, dtype=float), (n_sensors, n_modes)).reshape(-1, 1)
    zeta = np.broadcast_to(np.maximum(np.asarray(damping_ratio, dtype=float), 1e-9),
                           (n_sensors, n_modes)).reshape(-1, 1)
    gain = (phi_s * np.asarray(phi_impact, dtype=float)[None, :]).reshape(-1, 1)
    after = t >= 0.0
    if onset == 'paper':
        spectrum = half_sine_spectrum(w / (2.0 * np.pi), peak_force_n, contact_time_s)
        terms = -w * gain * spectrum * np.exp(-zeta * w * t[None, :]) * np.sin(w * t[None, :])  # w^2 r S
    elif onset == 'duhamel':
        big_omega = np.pi / contact_time_s
        w_d = w * np.sqrt(1.0 - zeta ** 2)
        s = -zeta * w + 1j * w_d
        est = causal_exp_outer(s, t)  # (rows, N)
        # after the pulse: Z = (e^{st} + e^{s(t-T)}) Omega / (Omega^2 + s^2)
        z = est * ((1.0 + np.exp(-s * contact_time_s)) * big_omega / (big_omega ** 2 + s ** 2))
        during = after & (t <= contact_time_s)
        if during.any():
            e_pos = np.exp(1j * big_omega * t[during])[None, :]
            ed = est[:, during]
            z[:, during] = ((e_pos - ed) / (1j * big_omega - s) + (np.conj(e_pos) - ed) / (1j * big_omega + s)) / 2j
        force = half_sine(t, peak_force_n, contact_time_s)
        # Z = int_0^min(t,T) sin(Omega tau) e^{s (t - tau)} dtau; q = phi_j F_max Im(Z)/w_d
        # q''/phi_j = F(t) + F_max Im(s^2 Z)/w_d; acceleration at the sensor = phi_i q''
        terms = gain * (force[None, :] + peak_force_n * np.imag(s ** 2 * z) / w_d)
    else:
        raise ValueError(f"onset must be 'duhamel' or 'paper', got {onset!r}")
    out = np.where(after[None, :], terms.reshape(n_sensors, n_modes, -1).sum(axis=1), 0.0)
    return out[0] if single else out


def rigid_acceleration(t_s: np.ndarray, peak_force_n: float, contact_time_s: float,
                       accel_per_force: float) -> np.ndarray:
    """Rigid-body part S_0(t) x [1/M + (x_j-x_G)(x_s-x_G)/I_G] (m/s^2); coefficient in 1/kg."""
    return half_sine(t_s, peak_force_n, contact_time_s) * accel_per_force


def shock_peak_force_eq28(relative_speed_mps: float, cor_e_r: float, ball_mass_kg: float,
                          reduced_mass_kg: float, contact_time_s: float) -> float:
    """S_0max = (pi / (2 T_c)) v (1 + e_r) m_B / (1 + m_B/M_r) (Eq 28, N)."""
    return float(np.pi / (2.0 * contact_time_s) * relative_speed_mps * (1.0 + cor_e_r) * ball_mass_kg
                 / (1.0 + ball_mass_kg / reduced_mass_kg))


def shock_exponentials(peak_force_n: float, contact_time_s: float, rigid_accel_per_force: float,
                       omega_rad_s: np.ndarray, damping_ratio: np.ndarray, gain: np.ndarray,
                       onset: str = 'duhamel') -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One sensor's Eq 29 + 30 acceleration as sums of causal complex exponentials.

    Returns (c_first, c_second, q): the acceleration (m/s^2) is
    Re sum_j c_first_j e^{q_j t} u(t) + Re sum_j c_second_j e^{q_j (t - T_c)} u(t - T_c),
    identical to ``rigid_acceleration + modal_acceleration`` for the same
    arguments (gain = phi_k(x_sensor) phi_k(x_impact), 1/kg). The half-sine is
    sin(W t) u(t) + sin(W (t - T_c)) u(t - T_c), W = pi / T_c; each Duhamel mode
    adds the partial fractions of s^2 / ((s - p)(s - conj p)) W / (s^2 + W^2).
    This form lets ``racket_impact_ros.model.tissue`` filter it exactly.
    """
    s0, t_c = float(peak_force_n), float(contact_time_s)
    big_omega = np.pi / t_c
    i_w = 1j * big_omega
    w = np.asarray(omega_rad_s, dtype=float)
    zeta = np.maximum(np.asarray(damping_ratio, dtype=float), 1e-9)
    g = np.asarray(gain, dtype=float)
    if onset == 'duhamel':
        p = -zeta * w + 1j * w * np.sqrt(1.0 - zeta ** 2)
        pc = np.conj(p)
        modal_at_iw = i_w ** 2 / ((i_w - p) * (i_w - pc))  # s^2 / D(s) at s = i W
        c_iw = -1j * s0 * (rigid_accel_per_force + np.sum(g * modal_at_iw))
        c_p = -1j * s0 * g * p ** 2 / ((p - pc) * (p - i_w))
        c_pc = -1j * s0 * g * pc ** 2 / ((pc - p) * (pc - i_w))
        c = np.concatenate([[c_iw], c_p, c_pc])
        q = np.concatenate([[i_w], p, pc])
        return c, c.copy(), q
    if onset == 'paper':
        spectrum = half_sine_spectrum(w / (2.0 * np.pi), s0, t_c)
        q = np.concatenate([[i_w], -zeta * w + 1j * w])
        first = np.concatenate([[-1j * s0 * rigid_accel_per_force], 1j * w * g * spectrum])
        second = np.concatenate([[-1j * s0 * rigid_accel_per_force], np.zeros(w.size)])
        return first, second, q
    raise ValueError(f"onset must be 'duhamel' or 'paper', got {onset!r}")


def tissue_filtered_acceleration(t_s: np.ndarray, peak_force_n: float, contact_time_s: float,
                                 rigid_accel_per_force: float, omega_rad_s: np.ndarray,
                                 damping_ratio: np.ndarray, gain: np.ndarray, tissue: Optional[TissueSDOF],
                                 onset: str = 'duhamel') -> np.ndarray:
    """Eq 29 + 30 at one point passed through a base-excited SDOF ``tissue`` (m/s^2), closed form.

    ``tissue`` is a ``racket_impact_ros.model.tissue.TissueSDOF``, or None for
    the unfiltered acceleration (same numbers as the rigid + modal functions).
    """
    from racket_impact_ros.model.tissue import evaluate_two_piece, fold_conjugates

    first, second, q = shock_exponentials(peak_force_n, contact_time_s, rigid_accel_per_force, omega_rad_s,
                                          damping_ratio, gain, onset)
    if tissue is not None:
        first, q_out = tissue.filter_exponentials(first, q)
        second, _ = tissue.filter_exponentials(second, q)
        q = q_out
    (first, second), q = fold_conjugates((first, second), q)
    return evaluate_two_piece(t_s, first, q, float(contact_time_s), second)
