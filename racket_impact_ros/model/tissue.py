"""Soft-tissue transmission from the racket at the hand to the wrist sensor (beyond the paper).

Kawazoe (paper 8.2) takes the racket's own acceleration at the hand grip point
P1 as the wrist signal. A skin-mounted wrist accelerometer sits on the wrist
bones, which are coupled to the handle through the palm and finger soft tissue
(a damped spring). Hand-arm vibration measurements show this path as a
low-pass: hand-to-wrist transmissibility is close to 1 below about 30 Hz, has
a broad, heavily damped resonance in the tens of Hz and falls off steadily
above (Reynolds & Angevine 1977, J. Sound Vib. 51: vibration from 5 to 30 Hz
passes with little attenuation, from 30 to 150 Hz it is progressively
attenuated, above about 150 Hz it is mostly attenuated within the hand;
Pyykko et al. 1976, Scand. J. Work Environ. Health 2; Adewusi et al. 2010,
J. Sound Vib. 329: 2953-2971; Welcome et al. 2015, Int. J. Ind. Ergon. 45:
21-34, zh-axis wrist transmissibility roughly 0.3 at 125 Hz, 0.1-0.2 at
250 Hz and below 0.1 from 500 Hz).

Model: a base-excited single-degree-of-freedom system. The base is the racket
at P1 (acceleration a_P1(t), the paper's Eq 29 + 30); the mass is the wrist,
the spring and damper are the hand tissue. Its absolute acceleration a_w
follows from

    m x_w'' = c (x_P1' - x_w') + k (x_P1 - x_w)
    H(s) = A_w / A_P1 = (2 zeta wn s + wn^2) / (s^2 + 2 zeta wn s + wn^2)
    |H(i w)| = sqrt((1 + (2 zeta r)^2) / ((1 - r^2)^2 + (2 zeta r)^2)),  r = w / wn.

H(0) = 1: the rigid-body (low-frequency) content, in particular the net
velocity change of the pulse, is conserved; the 300-800 Hz frame modes are
attenuated by |H|. In the Kawazoe chain the mass that the tissue drives is the
arm's equivalent mass at the hand M_H (Eq 20), so the implied tissue stiffness
is k = M_H wn^2 and damping c = 2 zeta M_H wn (reported by the predictor).

Evaluation is exact and closed form: every input the predictor produces is a
sum of causal complex exponentials c e^{q (t - t0)} u(t - t0) (half-sine
pieces, damped modal sinusoids), and H maps each one to
c [H(q) e^{q tau} + sum_p Res_H(p) / (p - q) e^{p tau}] u(tau) with p the two
poles of H. No time stepping, no sampling assumption: any t_s works.

Parameters (layout defaults, config/sensors.yaml): f_n = 40 Hz, zeta = 0.4,
a one-resonance envelope of the measured curves above: |H| = 1.06 at 10 Hz,
1.6 at 40 Hz, 0.40 at 100 Hz, 0.30 at 125 Hz, 0.26 at 138 Hz, 0.13 at 250 Hz,
0.065 at 500 Hz, 0.046 at 700 Hz. The quoted levels are approximate readings
of published curves with a large inter-subject, grip-force and posture spread
(about a factor 2), mostly from shaker tests along zh; the tennis shock axis
(face normal) is closest to the palm-normal xh. They are not fitted to the
project's simulator. ISO 10068:2012 models were not used: they fit the
driving-point impedance and their masses are not anatomical points.

The base acceleration keeps the paper's wrist damping factor (x3 on the
hand-held modal damping, paper 8.2: the decay observed at the wrist); the SDOF
adds the amplitude attenuation that the factor does not give. Setting
wrist_damping_factor = 1 leaves the tissue filter alone to do both.

Elbow: in the chain the arm segments are rigid and the shoulder fixed, so the
elbow moves with the wrist by the chain's kinematic ratio
kappa = M_H a_b theta_b''/S_1 (about -0.17 for adult_male: the elbow recoils).
elbow_model 'chain' uses elbow = kappa x wrist, which makes the frame
vibrations reach the elbow only through the hand tissue. No separate elbow
SDOF: published handle-to-elbow transmissibility already contains the hand
tissue. The implied handle-to-elbow level |kappa H| (0.07 at 100 Hz, 0.02 at
250 Hz) is still to be checked against those measurements.
Not modelled: soft tissue between the forearm bones and a skin-mounted elbow
sensor, forearm flexibility, muscle tone (the chain is freely hinged), and the
tissue's feedback on the racket (the base motion is the paper's racket motion
with M_H rigidly at P1).

Units: Hz, rad/s, s, m/s^2. No ROS imports.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List, Sequence, Tuple, Union

import numpy as np

from racket_impact_ros.model.exponentials import causal_exp_outer


def sdof_transmissibility(frequency_hz: Union[float, np.ndarray], natural_frequency_hz: float,
                          damping_ratio: float) -> np.ndarray:
    """Complex H(i 2 pi f) of the base-excited SDOF (absolute acceleration / base acceleration)."""
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    wn = 2.0 * np.pi * natural_frequency_hz
    return (2.0 * damping_ratio * wn * s + wn ** 2) / (s ** 2 + 2.0 * damping_ratio * wn * s + wn ** 2)


def sdof_transmissibility_magnitude(frequency_hz: Union[float, np.ndarray], natural_frequency_hz: float,
                                    damping_ratio: float) -> np.ndarray:
    """Analytic |T(f)| = sqrt((1 + (2 zeta r)^2) / ((1 - r^2)^2 + (2 zeta r)^2)), r = f / f_n."""
    r = np.asarray(frequency_hz, dtype=float) / natural_frequency_hz
    two_zr = 2.0 * damping_ratio * r
    return np.sqrt((1.0 + two_zr ** 2) / ((1.0 - r ** 2) ** 2 + two_zr ** 2))


@dataclass(frozen=True)
class TissueSDOF:
    """Base-excited SDOF, underdamped (0 < zeta < 1): natural frequency (Hz) and damping ratio."""

    natural_frequency_hz: float
    damping_ratio: float

    def __post_init__(self) -> None:
        if not (self.natural_frequency_hz > 0 and np.isfinite(self.natural_frequency_hz)):
            raise ValueError(f'tissue natural frequency must be > 0 Hz, got {self.natural_frequency_hz!r}')
        if not 0.0 < self.damping_ratio < 1.0:
            raise ValueError(f'tissue damping ratio must lie in (0, 1), got {self.damping_ratio!r}')

    @property
    def omega_rad_s(self) -> float:
        """Natural angular frequency wn = 2 pi f_n (rad/s)."""
        return 2.0 * np.pi * self.natural_frequency_hz

    @property
    def pole(self) -> complex:
        """Upper-half-plane pole -zeta wn + i wn sqrt(1 - zeta^2) (1/s)."""
        wn, z = self.omega_rad_s, self.damping_ratio
        return complex(-z * wn, wn * np.sqrt(1.0 - z * z))

    def transfer(self, s: np.ndarray) -> np.ndarray:
        """H(s) at complex s (array)."""
        wn, z = self.omega_rad_s, self.damping_ratio
        s = np.asarray(s, dtype=complex)
        return (2.0 * z * wn * s + wn ** 2) / (s * s + 2.0 * z * wn * s + wn ** 2)

    def transmissibility(self, frequency_hz: Union[float, np.ndarray]) -> np.ndarray:
        """Complex H(i 2 pi f)."""
        return sdof_transmissibility(frequency_hz, self.natural_frequency_hz, self.damping_ratio)

    def stiffness_damping(self, mass_kg: float) -> Tuple[float, float]:
        """(k in N/m, c in N s/m) for a driven mass ``mass_kg``: k = m wn^2, c = 2 zeta m wn."""
        wn = self.omega_rad_s
        return mass_kg * wn ** 2, 2.0 * self.damping_ratio * mass_kg * wn

    def filter_exponentials(self, coeffs: np.ndarray, exponents: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Map input terms c_j e^{q_j tau} u(tau) to output terms (coefficients, exponents).

        The input is x(tau) = Re sum_j c_j e^{q_j tau} for tau >= 0 (zero before).
        The output H[x] is Re sum_i d_i e^{Q_i tau}, Q = [q_1..q_J, p, conj(p)]:
        d_j = c_j H(q_j), d_p = sum_j c_j N(p) / ((p - conj p)(p - q_j)), and
        likewise for conj(p). An exponent equal to a pole of H is moved by a
        relative 1e-7 (resonant forcing of the tissue by an identical pole is
        not a case the predictor produces; the perturbation keeps it finite).
        """
        c = np.asarray(coeffs, dtype=complex)
        q = np.asarray(exponents, dtype=complex).copy()
        p = self.pole
        pc = np.conj(p)
        for pole in (p, pc):
            close = np.abs(q - pole) < 1e-9 * abs(pole)
            q[close] += 1e-7 * abs(pole)
        wn, z = self.omega_rad_s, self.damping_ratio
        num_p = 2.0 * z * wn * p + wn ** 2
        num_pc = 2.0 * z * wn * pc + wn ** 2
        d_q = c * self.transfer(q)
        d_p = np.sum(c * num_p / ((p - pc) * (p - q)))
        d_pc = np.sum(c * num_pc / ((pc - p) * (pc - q)))
        return np.concatenate([d_q, [d_p, d_pc]]), np.concatenate([q, [p, pc]])


def fold_conjugates(coeff_sets: Sequence[np.ndarray],
                    exponents: np.ndarray) -> Tuple[List[np.ndarray], np.ndarray]:
    """Rewrite Re sum d_i e^{Q_i t} using only exponents with Im Q >= 0.

    Re(d e^{conj(q) t}) = Re(conj(d) e^{q t}), so a term with Im Q < 0 becomes
    conj(d) on exponent conj(Q); exactly equal exponents are then summed.
    ``coeff_sets`` is a sequence of coefficient arrays sharing ``exponents``;
    returns (list of folded coefficient arrays, folded exponents). Halves the
    number of complex exponentials to evaluate.
    """
    q = np.asarray(exponents, dtype=complex)
    lower = q.imag < 0
    q_up = np.where(lower, np.conj(q), q)
    unique, index = np.unique(q_up, return_inverse=True)
    folded = []
    for coeffs in coeff_sets:
        d = np.asarray(coeffs, dtype=complex)
        d = np.where(lower, np.conj(d), d)
        out = np.zeros(unique.size, dtype=complex)
        np.add.at(out, index, d)
        folded.append(out)
    return folded, unique


def evaluate_two_piece(t_s: np.ndarray, coeffs: np.ndarray, exponents: np.ndarray,
                       shift_s: float, coeffs_shifted: np.ndarray) -> np.ndarray:
    """Re[sum d_i e^{Q_i t}] u(t) + Re[sum d'_i e^{Q_i (t - T)}] u(t - T) at times t_s (s).

    Same exponents for both pieces (the second is the first input delayed by
    T, e.g. the second half of a half-sine); ``coeffs_shifted`` may be zero.
    One complex exponential per exponent over the time array.
    """
    t = np.asarray(t_s, dtype=float)
    q = np.asarray(exponents, dtype=complex)
    after = t >= 0.0
    e = causal_exp_outer(q, t)
    d0 = np.asarray(coeffs, dtype=complex)
    d1 = np.asarray(coeffs_shifted, dtype=complex)
    late = t >= shift_s
    out = np.real(d0 @ e)
    if late.any() and np.any(d1 != 0):
        out[late] += np.real((d1 * np.exp(-q * shift_s)) @ e[:, late])
    return np.where(after, out, 0.0)
