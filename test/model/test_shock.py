"""Shock waveforms: centres of percussion, rigid-body limits, Duhamel modal response vs integration."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from racket_impact_ros.model.contact import half_sine, half_sine_spectrum
from racket_impact_ros.model.shock import modal_acceleration


def system_from_presets(presets, hand_mass):
    r, l_h = presets['racket'], presets['layout'].hand_grip_from_grip_end_m
    total = r.mass_kg + hand_mass
    x_g = (r.mass_kg * r.com_from_grip_end_m + hand_mass * l_h) / total
    i_g = r.inertia_com_kgm2 + r.mass_kg * (r.com_from_grip_end_m - x_g) ** 2 + hand_mass * (l_h - x_g) ** 2
    return total, x_g, i_g


@pytest.mark.parametrize('sensor', ['grip', 'wrist'])
def test_rigid_shock_vanishes_at_the_centre_of_percussion(presets, sensor):
    """The paper's wrist (at P1, ``wrist_joint_behind_hand_m`` = 0); the wrist on its joint
    behind the hand is checked against the hinged bodies' impulse equations in test_arm."""
    import dataclasses
    from racket_impact_ros.model.predictor import Predictor
    presets = {**presets, 'layout': dataclasses.replace(presets['layout'], wrist_joint_behind_hand_m=0.0)}
    predictor = Predictor(**presets)
    total, x_g, i_g = system_from_presets(presets, predictor.hand_mass_kg)
    pivot = presets['layout'].grip_sensor_from_grip_end_m if sensor == 'grip' else \
        presets['layout'].hand_grip_from_grip_end_m
    d = x_g - pivot
    i_pivot = i_g + total * d ** 2  # parallel-axis theorem
    cop = pivot + i_pivot / (total * d)  # physical pendulum: pivot to centre of percussion I_p/(M d)
    coef = predictor.rigid_accel_per_force(cop)[sensor]
    assert abs(coef) < 1e-9 * (1.0 / total)
    # the rigid shock changes sign across it
    assert predictor.rigid_accel_per_force(cop - 0.05)[sensor] * predictor.rigid_accel_per_force(cop + 0.05)[sensor] < 0
    if sensor == 'wrist':  # the hand's centre of percussion lies on the string face
        r = presets['racket']
        assert abs(cop - r.face_centre_from_grip_end_m) < r.face_half_length_m


def test_grip_sensor_centre_of_percussion_for_a_sensor_below_the_system_com(presets):
    import dataclasses
    from racket_impact_ros.model.predictor import Predictor
    layout = dataclasses.replace(presets['layout'], grip_sensor_from_grip_end_m=0.08)
    pred = Predictor(**{**presets, 'layout': layout})
    total, x_g, i_g = system_from_presets(presets, pred.hand_mass_kg)
    d = x_g - 0.08
    cop = 0.08 + (i_g + total * d ** 2) / (total * d)
    assert 0 < cop < presets['racket'].length_m
    assert abs(pred.rigid_accel_per_force(cop)['grip']) < 1e-9 / total
    # in the sampled waveform only the modes remain at that point
    t = np.linspace(0, 0.004, 50)
    state = pred.shock_state(cop, 30.0)
    modes = pred.modes
    modal = modal_acceleration(t, state.peak_force_n, state.contact.contact_time_s, modes.omega_rad_s,
                               pred.grip_damping, modes.shape_at(0.08), modes.shape_at(cop))
    rigid_at_centre = state.peak_force_n / total  # scale of a rigid term, for the tolerance
    np.testing.assert_allclose(pred.waveforms(cop, 30.0, t)['grip'], modal, atol=1e-9 * rigid_at_centre)


def test_hit_at_system_centre_of_mass_is_pure_translation(presets):
    import dataclasses
    from racket_impact_ros.model.predictor import Predictor
    predictor = Predictor(**{**presets, 'layout': dataclasses.replace(presets['layout'], wrist_joint_behind_hand_m=0.0)})
    total, x_g, _ = system_from_presets(presets, predictor.hand_mass_kg)
    coef = predictor.rigid_accel_per_force(x_g)
    assert coef['grip'] == pytest.approx(1 / total) and coef['wrist'] == pytest.approx(1 / total)


def test_duhamel_modal_response_matches_integrated_oscillator():
    f_max, t_c = 800.0, 4.6e-3
    omega = 2 * np.pi * np.array([138.0, 395.0, 760.0])
    zeta = np.array([0.015, 0.02, 0.025])
    phi_i, phi_j = np.array([-1.0, -2.3, -1.2]), np.array([2.6, -2.0, 1.5])
    t = np.linspace(0.0, 0.03, 601)
    model = modal_acceleration(t, f_max, t_c, omega, zeta, phi_i, phi_j)
    expected = np.zeros_like(t)
    for w, z, pi_, pj in zip(omega, zeta, phi_i, phi_j):
        def rhs(tt, y):
            return [y[1], pj * float(half_sine(tt, f_max, t_c)) - 2 * z * w * y[1] - w ** 2 * y[0]]
        sol = solve_ivp(rhs, (0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-12, max_step=t_c / 200)
        q, qd = sol.y
        expected += pi_ * (pj * half_sine(t, f_max, t_c) - 2 * z * w * qd - w ** 2 * q)
    np.testing.assert_allclose(model, expected, atol=1e-4 * np.max(np.abs(expected)))


def test_after_the_pulse_amplitude_is_eq30():
    # undamped: the free vibration after the pulse has amplitude (2 pi f)^2 r S(f), r = phi_i phi_j / (2 pi f)
    f_max, t_c, f = 800.0, 4.6e-3, 138.0
    w = 2 * np.pi * f
    t = np.linspace(t_c, t_c + 2 / f, 4001)
    a = modal_acceleration(t, f_max, t_c, np.array([w]), np.array([0.0]), np.array([1.2]), np.array([2.0]))
    expected = w ** 2 * (1.2 * 2.0 / w) * float(half_sine_spectrum(f, f_max, t_c))
    assert np.max(np.abs(a)) == pytest.approx(expected, rel=1e-4)
    paper = modal_acceleration(t, f_max, t_c, np.array([w]), np.array([0.0]), np.array([1.2]), np.array([2.0]),
                               onset='paper')
    assert np.max(np.abs(paper)) == pytest.approx(expected, rel=1e-4)


def test_waveforms_signs_and_sampling(predictor):
    t = np.arange(2000) / 20000.0
    w = predictor.waveforms(0.525, 30.0, t)
    assert set(w) == {'grip', 'wrist', 'elbow'} and all(v.shape == t.shape for v in w.values())
    assert np.all(np.isfinite(np.concatenate(list(w.values()))))
    # nothing before contact
    w_neg = predictor.waveforms(0.525, 30.0, np.array([-1e-3, -1e-5]))
    assert all(np.all(v == 0) for v in w_neg.values())
    # default elbow: the rigid chain driven by the predicted wrist motion
    np.testing.assert_allclose(w['elbow'], predictor.elbow_per_wrist * w['wrist'], rtol=1e-12, atol=0)


def test_paper_elbow_is_rigid_body_only(presets):
    from racket_impact_ros.config import resolve
    from racket_impact_ros.model.predictor import Predictor
    paper = Predictor(**{**presets, 'layout': resolve('layout', 'paper_layout_kawazoe_arm')})
    t = np.arange(2000) / 20000.0
    w = paper.waveforms(0.525, 30.0, t)
    # the elbow is the rigid chain response to the racket's rigid motion: zero once the pulse is over
    state = paper.shock_state(0.525, 30.0)
    assert np.all(w['elbow'][t > state.contact.contact_time_s] == 0)
    assert 'elbow_rigid_body_only' in paper.predict(10.0, 20.0, 0.525, waveforms=False).flags
