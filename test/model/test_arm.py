"""Arm chain: M_H, shock forces and the racket-arm centre of mass, checked by independent mechanics."""
import numpy as np
import pytest

from racket_impact_ros.model.arm import ArmChain, hand_shock_force_eq22


def chain_mass_matrix_from_preset(arm):
    """Lagrangian of the straight two-link arm, written out here from the preset fields."""
    m1, m2 = arm.forearm_mass_kg, arm.hand_mass_kg
    a_a, c1, k1 = arm.forearm_length_m, arm.forearm_com_from_elbow_m, arm.forearm_radius_of_gyration_m
    m_b, a_b = arm.upper_arm_mass_kg, arm.upper_arm_length_m
    b_b, k_b = arm.upper_arm_com_from_shoulder_m, arm.upper_arm_radius_of_gyration_m
    # kinetic energy as a sum over bodies: upper arm about the shoulder, forearm (own CoM) and
    # the hand point mass, each with velocity a_b th_b' + s th_a' at distance s from the elbow
    j_b = m_b * (k_b ** 2 + b_b ** 2)
    m = np.zeros((2, 2))
    m[0, 0] += j_b
    for mass, s, own in ((m1, c1, m1 * k1 ** 2), (m2, a_a, 0.0)):
        v = np.array([a_b, s])  # velocity of the body's CoM per (th_b', th_a')
        m += mass * np.outer(v, v)
        m[1, 1] += own
    return m, np.array([a_b, a_a])


def test_hand_mass_eq20_equals_chain_effective_mass(presets):
    m, j = chain_mass_matrix_from_preset(presets['arm'])
    expected = 1.0 / (j @ np.linalg.solve(m, j))
    chain = ArmChain.from_arm(presets['arm'])
    assert chain.hand_equivalent_mass_eq20() == pytest.approx(expected, rel=1e-10)
    assert chain.effective_mass_at_hand() == pytest.approx(expected, rel=1e-10)


def test_hand_mass_eq20_for_a_different_arm(presets):
    import dataclasses
    arm = dataclasses.replace(presets['arm'], forearm_mass_kg=2.0, hand_mass_kg=0.3, upper_arm_mass_kg=3.5,
                              forearm_com_from_elbow_m=0.1, upper_arm_com_from_shoulder_m=0.12)
    m, j = chain_mass_matrix_from_preset(arm)
    assert ArmChain.from_arm(arm).hand_equivalent_mass_eq20() == pytest.approx(1.0 / (j @ np.linalg.solve(m, j)),
                                                                                 rel=1e-10)


def test_elbow_and_shoulder_forces_match_upper_arm_free_body(presets):
    chain = ArmChain.from_arm(presets['arm'])
    m, j = chain_mass_matrix_from_preset(presets['arm'])
    th_ddot = np.linalg.solve(m, j)  # per newton pushing the hand along +y
    a_b, m_b, b_b = presets['arm'].upper_arm_length_m, presets['arm'].upper_arm_mass_kg, \
        presets['arm'].upper_arm_com_from_shoulder_m
    j_b = m[0, 0] - (presets['arm'].forearm_mass_kg + presets['arm'].hand_mass_kg) * a_b ** 2
    elbow_on_upper = j_b * th_ddot[0] / a_b          # moment balance about the shoulder
    shoulder_on_upper = m_b * b_b * th_ddot[0] - elbow_on_upper  # force balance of the upper arm
    s1_paper = -1.0  # paper sign: minus the force pushing the hand
    s2 = chain.elbow_force_eq16(s1_paper)
    assert s2 == pytest.approx(elbow_on_upper, rel=1e-10)
    assert chain.shoulder_force_eq15(s2) == pytest.approx(shoulder_on_upper, rel=1e-10)


def test_eq22_hand_force_matches_rigid_racket_with_hand_mass(presets):
    r = presets['racket']
    m_h, l_h = 0.75, 0.05
    total = r.mass_kg + m_h
    x_g = (r.mass_kg * r.com_from_grip_end_m + m_h * l_h) / total
    i_g = r.inertia_com_kgm2 + r.mass_kg * (r.com_from_grip_end_m - x_g) ** 2 + m_h * (l_h - x_g) ** 2
    for x in (0.40, 0.525, 0.65):
        a_hand = 1.0 / total + (x - x_g) * (l_h - x_g) / i_g  # per newton of impact force
        j_p1 = r.inertia_com_kgm2 + r.mass_kg * (r.com_from_grip_end_m - l_h) ** 2
        s1 = hand_shock_force_eq22(1.0, r.mass_kg, j_p1, x - l_h, r.com_from_grip_end_m - l_h, m_h)
        assert -s1 == pytest.approx(m_h * a_hand, rel=1e-10)


def test_racket_arm_centre_of_mass_near_paper_value(predictor):
    # paper 8.2: "The center of mass of racket-arm system shifts to ... 131 mm from the grip end"
    assert abs(predictor.system.com_m - 0.131) <= 0.010


def test_elbow_acceleration_is_upper_arm_rotation(presets, predictor):
    m, j = chain_mass_matrix_from_preset(presets['arm'])
    expected = presets['arm'].upper_arm_length_m * np.linalg.solve(m, j)[0]
    assert predictor.chain.elbow_accel_per_hand_force() == pytest.approx(expected, rel=1e-10)


def hinged_bodies_impulse_response(racket, arm, hand_grip_m, joint_m, impact_m):
    """Velocities (m/s per N s) of the wrist joint and the elbow just after a unit impulse at
    ``impact_m``, by impulse-momentum with a Lagrange multiplier for the wrist hinge, written
    out here: coordinates (y0, phi) of the racket line (a point x moves y0 + x phi) carrying the
    racket and the gripping hand (mass and own inertia), and (th_b, th_a) of the two-link arm
    (shoulder fixed, no hand); the hinge makes the forearm's distal end move with the racket
    line at ``joint_m``."""
    m = np.zeros((4, 4))
    for mass, x, own in ((racket.mass_kg, racket.com_from_grip_end_m, racket.inertia_com_kgm2),
                         (arm.hand_mass_kg, hand_grip_m, arm.hand_mass_kg * arm.hand_radius_of_gyration_m ** 2)):
        v = np.array([1.0, x, 0.0, 0.0])
        m += mass * np.outer(v, v)
        m[1, 1] += own
    import dataclasses
    m[2:, 2:], (a_b, a_a) = chain_mass_matrix_from_preset(dataclasses.replace(arm, hand_mass_kg=0.0))
    c = np.array([1.0, joint_m, -a_b, -a_a])          # hinge: y0 + joint phi = a_b th_b + a_a th_a
    kkt = np.block([[m, c[:, None]], [c[None, :], np.zeros((1, 1))]])
    rhs = np.array([1.0, impact_m, 0.0, 0.0, 0.0])    # unit impulse on the racket line at impact_m
    qdot = np.linalg.solve(kkt, rhs)[:4]
    return a_b * qdot[2] + a_a * qdot[3], a_b * qdot[2]


@pytest.mark.parametrize('behind', [0.04, 0.06, 0.09])
def test_wrist_on_its_joint_matches_the_hinged_bodies_impulse_equations(presets, behind):
    """Layout wrist_joint_behind_hand_m > 0: the wrist's and elbow's rigid-body response per
    newton (= velocity per N s of impulse) against the hinged four-coordinate system above;
    the grip sensor keeps the paper's racket + M_H, and a hit on the hinged body's centre of
    percussion about the joint leaves the joint at rest."""
    import dataclasses
    from racket_impact_ros.model.predictor import Predictor
    layout = dataclasses.replace(presets['layout'], wrist_joint_behind_hand_m=behind)
    pred = Predictor(**{**presets, 'layout': layout})
    paper = Predictor(**{**presets, 'layout': dataclasses.replace(layout, wrist_joint_behind_hand_m=0.0)})
    p1 = layout.hand_grip_from_grip_end_m
    for x in (0.40, 0.47, 0.525, 0.58, 0.65):
        wrist, elbow = hinged_bodies_impulse_response(presets['racket'], presets['arm'], p1, p1 - behind, x)
        got = pred.rigid_accel_per_force(x)
        assert got['wrist'] == pytest.approx(wrist, rel=1e-9, abs=1e-12)
        assert got['elbow'] == pytest.approx(elbow, rel=1e-9, abs=1e-12)
        assert got['grip'] == paper.rigid_accel_per_force(x)['grip']
        # the wrist's long-run velocity change is that rigid response times the impulse (tissue H(0) = 1)
        t = np.arange(0, 12000) / 40000.0
        a = pred.waveforms(x, 30.0, t)['wrist']
        state = pred.shock_state(x, 30.0)
        impulse = 2 * state.peak_force_n * state.contact.contact_time_s / np.pi
        dv = np.sum(0.5 * (a[1:] + a[:-1]) * np.diff(t))
        assert dv == pytest.approx(impulse * wrist, rel=3e-3, abs=1e-3 * impulse / presets['racket'].mass_kg)
    assert 'wrist_at_joint_behind_hand' in pred.predict(20.0, 10.0, 0.55, support='hand', waveforms=False).to_dict()['flags']
