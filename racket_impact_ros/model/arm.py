"""The player's arm as two hinged segments, shoulder fixed (paper Eq 14-22).

Casolo & Ruggieri's schematisation: forearm P1-P2 (hand/wrist P1 to elbow P2)
with the hand mass m'' concentrated at P1, upper arm P2-P3 (elbow to shoulder
P3). The arm is straight, the impact force is perpendicular to it at P1.

Generalised coordinates theta_b (upper arm about P3) and theta_a (forearm,
absolute angle); hand displacement y1 = a_b theta_b + a_a theta_a, so the
hand Jacobian is j = [a_b, a_a]. Kinetic energy

    T = 1/2 J_b th_b'^2 + 1/2 m_a (a_b th_b' + b_a th_a')^2 + 1/2 (J_a - m_a b_a^2) th_a'^2

gives the mass matrix M = [[J_b + m_a a_b^2, m_a a_b b_a], [m_a a_b b_a, J_a]].
The equivalent mass at the hand is M_H = 1 / (j^T M^-1 j). Eq 18-20 give the
same number only when the denominators of Eq 16/19 use m_a b_a^2 / J_a; the
printed m_b is a typo, and the corrected form is what is implemented here.

Units: m, kg, kg m^2, N, m/s^2. No ROS imports.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racket_impact_ros.model.properties import Arm


@dataclass(frozen=True)
class ArmChain:
    """Segment parameters of the two-link chain (paper symbols).

    a_a: forearm length P1-P2 (m); m_a = m' + m'' forearm plus hand (kg);
    b_a: their centre of mass from the elbow (m, Eq 14 generalised);
    J_a: their moment of inertia about the elbow (kg m^2);
    a_b: upper-arm length P2-P3 (m); m_b its mass (kg); b_b its centre of mass
    from the shoulder (m); J_b its moment of inertia about the shoulder (kg m^2).
    """

    a_a: float
    m_a: float
    b_a: float
    J_a: float
    a_b: float
    m_b: float
    b_b: float
    J_b: float

    @classmethod
    def from_arm(cls, arm: Arm, include_hand: bool = True) -> 'ArmChain':
        """Chain parameters from an Arm preset (radii of gyration about own CoM).

        include_hand=False: the forearm and upper arm alone, driven at the
        forearm's distal end (the wrist joint) by a hand that grips the racket
        and is counted with it (``SensorLayout.wrist_joint_behind_hand_m``).
        """
        m1, a_a = arm.forearm_mass_kg, arm.forearm_length_m
        m2 = arm.hand_mass_kg if include_hand else 0.0
        c1, k1 = arm.forearm_com_from_elbow_m, arm.forearm_radius_of_gyration_m
        m_a = m1 + m2
        b_a = (m1 * c1 + m2 * a_a) / m_a  # Eq 14 with the forearm's own CoM at c1
        j_a = m1 * (k1 ** 2 + c1 ** 2) + m2 * a_a ** 2
        m_b, a_b = arm.upper_arm_mass_kg, arm.upper_arm_length_m
        b_b, k_b = arm.upper_arm_com_from_shoulder_m, arm.upper_arm_radius_of_gyration_m
        j_b = m_b * (k_b ** 2 + b_b ** 2)
        return cls(a_a=a_a, m_a=m_a, b_a=b_a, J_a=j_a, a_b=a_b, m_b=m_b, b_b=b_b, J_b=j_b)

    def mass_matrix(self) -> np.ndarray:
        """2x2 mass matrix (kg m^2) in (theta_b, theta_a)."""
        off = self.m_a * self.a_b * self.b_a
        return np.array([[self.J_b + self.m_a * self.a_b ** 2, off], [off, self.J_a]])

    def hand_jacobian(self) -> np.ndarray:
        """dy1/d(theta_b, theta_a) = [a_b, a_a] (m/rad)."""
        return np.array([self.a_b, self.a_a])

    def angular_accel_per_hand_force(self) -> np.ndarray:
        """(theta_b'', theta_a'') per newton at P1: M^-1 j (rad/s^2/N)."""
        return np.linalg.solve(self.mass_matrix(), self.hand_jacobian())

    def effective_mass_at_hand(self) -> float:
        """Chain effective mass at P1, 1 / (j^T M^-1 j) (kg)."""
        return float(1.0 / (self.hand_jacobian() @ self.angular_accel_per_hand_force()))

    def _denominator(self) -> float:
        # corrected Eq 16/19 denominator: m_a b_a^2 / J_a (printed: m_b)
        return 1.0 + (self.m_a * self.a_b ** 2 / self.J_b) * (1.0 - self.m_a * self.b_a ** 2 / self.J_a)

    def hand_equivalent_mass_eq20(self) -> float:
        """M_H (kg) by Eq 18-20 with the corrected denominator."""
        den = self._denominator()
        mu = (1.0 + (self.m_a * self.a_b ** 2 / self.J_b) * (1.0 - self.b_a / self.a_a)) / den  # Eq 18
        chi = (self.m_a * self.a_a * self.b_a / self.J_a - 1.0) / den  # Eq 19
        return float(1.0 / (mu * self.a_a ** 2 / self.J_a - chi * self.a_b ** 2 / self.J_b))  # Eq 20

    def elbow_accel_per_hand_force(self) -> float:
        """Acceleration of the elbow P2 per newton at the hand (m/s^2/N): a_b theta_b''."""
        return float(self.a_b * self.angular_accel_per_hand_force()[0])

    def elbow_per_hand_acceleration(self) -> float:
        """kappa: elbow acceleration per unit acceleration of the driven end (1), M_H a_b theta_b''
        per newton there (the chain driven at P1, or at the wrist joint without the hand)."""
        return float(self.effective_mass_at_hand() * self.elbow_accel_per_hand_force())

    def elbow_force_eq16(self, s1_n: np.ndarray) -> np.ndarray:
        """Shock force S2 (N) at the elbow from S1 at the hand (Eq 16, m_a corrected).

        With S1 in the paper's sign (Eq 22: minus the force pushing the hand
        along the impact force), S2 is the force the forearm applies to the
        upper arm at the elbow, positive along the impact force.
        """
        return np.asarray(s1_n) * (self.m_a * self.a_a * self.b_a / self.J_a - 1.0) / self._denominator()

    def shoulder_force_eq15(self, s2_n: np.ndarray) -> np.ndarray:
        """Shock force S3 (N) at the shoulder from S2 (Eq 15).

        S3 is the force the shoulder applies to the upper arm, positive along
        the impact force when S2 is as returned by ``elbow_force_eq16``.
        """
        return np.asarray(s2_n) * (self.m_b * self.a_b * self.b_b / self.J_b - 1.0)


def hand_shock_force_eq22(s0_n: np.ndarray, racket_mass_kg: float, inertia_p1_kgm2: float,
                          p1_to_impact_m: float, p1_to_com_m: float, hand_mass_kg: float) -> np.ndarray:
    """Shock force S1 (N) at the hand P1 from the impact force S0 (Eq 22).

    J is the racket's moment of inertia about P1 (kg m^2), a the distance P1 to
    the impact (m), b P1 to the racket's centre of mass (m). Paper sign: S1 is
    positive when the racket pulls the hand against the impact force; the
    force pushing the hand along the impact force is -S1 = M_H * a_P1.
    """
    m, j, a, b = racket_mass_kg, inertia_p1_kgm2, p1_to_impact_m, p1_to_com_m
    return np.asarray(s0_n) * (m * a * b / j - 1.0) / (1.0 + (m / hand_mass_kg) * (1.0 - m * b ** 2 / j))
