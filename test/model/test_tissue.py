"""Hand-tissue transmission (beyond the paper): base-excited SDOF checked against independent physics."""
import dataclasses
import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from racket_impact_ros.config import ConfigError, build, load_presets, resolve
from racket_impact_ros.model.predictor import Predictor
from racket_impact_ros.model.properties import SensorLayout
from racket_impact_ros.model.shock import modal_acceleration, rigid_acceleration, tissue_filtered_acceleration
from racket_impact_ros.model.tissue import (TissueSDOF, evaluate_two_piece, sdof_transmissibility,
                                            sdof_transmissibility_magnitude)

FN, ZETA = 40.0, 0.4


def analytic_t(f, fn=FN, zeta=ZETA):
    r = f / fn
    return np.sqrt((1 + (2 * zeta * r) ** 2) / ((1 - r ** 2) ** 2 + (2 * zeta * r) ** 2))


def sine_amplitude(t, y, f):
    """Least-squares amplitude of a pure sine of frequency f in y(t)."""
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(np.hypot(*coef))


@pytest.fixture(scope='module')
def paper_predictor(presets):
    return Predictor(**{**presets, 'layout': resolve('layout', 'paper_layout_kawazoe_arm')})


@pytest.mark.parametrize('f', [5.0, 20.0, 40.0, 100.0, 138.0, 300.0, 700.0, 1500.0])
def test_closed_form_sine_steady_state_has_the_analytic_transmissibility(f):
    tissue = TissueSDOF(FN, ZETA)
    w = 2 * np.pi * f
    # input sin(w t) u(t) = Re(-i e^{i w t}); the transient of the tissue decays as exp(-zeta wn t)
    d, q = tissue.filter_exponentials(np.array([-1j]), np.array([1j * w]))
    t0 = 12.0 / (ZETA * tissue.omega_rad_s)  # e^-12 of the transient left
    t = t0 + np.linspace(0.0, 5.0 / f, 4001)
    y = evaluate_two_piece(t, d, q, 1.0e9, np.zeros_like(d))
    assert sine_amplitude(t, y, f) == pytest.approx(analytic_t(f), rel=1e-5)
    assert sdof_transmissibility_magnitude(f, FN, ZETA) == pytest.approx(analytic_t(f), rel=1e-12)
    assert abs(sdof_transmissibility(f, FN, ZETA)) == pytest.approx(analytic_t(f), rel=1e-12)


@pytest.mark.parametrize('f', [20.0, 138.0, 700.0])
def test_numerically_integrated_base_excited_oscillator_agrees(f):
    """Mass on spring + damper, base acceleration sin(w t): integrate, fit the steady-state amplitude."""
    wn, w = 2 * np.pi * FN, 2 * np.pi * f

    def rhs(t, s):  # relative coordinate z = x - y: z'' + 2 zeta wn z' + wn^2 z = -y''
        z, zd = s
        return [zd, -2 * ZETA * wn * zd - wn ** 2 * z - np.sin(w * t)]

    t0 = 12.0 / (ZETA * wn)
    t = t0 + np.linspace(0.0, 5.0 / f, 2001)
    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-10, atol=1e-14, max_step=0.05 / f)
    absolute = -2 * ZETA * wn * sol.y[1] - wn ** 2 * sol.y[0]  # x'' = -(c z' + k z)/m
    assert sine_amplitude(t, absolute, f) == pytest.approx(analytic_t(f), rel=1e-4)


def test_filtered_shock_matches_ode_integration_of_the_paper_wrist(presets, paper_predictor):
    """Tissue wrist = ODE of the SDOF driven by the paper's wrist waveform (independent integration);
    both at P1 (``wrist_joint_behind_hand_m`` = 0)."""
    x, v = 0.49, 28.0
    predictor = Predictor(**{**presets, 'layout': dataclasses.replace(presets['layout'], wrist_joint_behind_hand_m=0.0)})
    tissue = predictor.tissue
    wn, z = tissue.omega_rad_s, tissue.damping_ratio

    def base(t):
        return paper_predictor.waveforms(x, v, np.atleast_1d(t))['wrist']

    t_c = predictor.shock_state(x, v).contact.contact_time_s

    def rhs(t, s):
        return [s[1], -2 * z * wn * s[1] - wn ** 2 * s[0] - base(t)[0]]

    t = np.linspace(0.0, 0.03, 601)
    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, rtol=1e-9, atol=1e-12, max_step=t_c / 200)
    absolute = -2 * z * wn * sol.y[1] - wn ** 2 * sol.y[0]
    closed = predictor.waveforms(x, v, t)['wrist']
    np.testing.assert_allclose(closed, absolute, atol=2e-4 * np.max(np.abs(closed)))


def test_paper_mode_reproduces_the_paper_waveforms_exactly(paper_predictor):
    p = paper_predictor
    t = np.arange(-5, 2000) / 20000.0
    for x, v in ((0.45, 20.0), (0.49, 28.0), (0.60, 30.0)):
        for onset in ('duhamel', 'paper'):
            state = p.shock_state(x, v)
            s0, t_c = state.peak_force_n, state.contact.contact_time_s
            pulse = np.where((t >= 0.0) & (t <= t_c), s0 * np.sin(np.pi * np.clip(t, 0.0, t_c) / t_c), 0.0)
            phi = np.stack([p.modes.shape_at(p.grip_sensor_m), p.modes.shape_at(p.hand_grip_m)])
            damping = np.stack([p.grip_damping, p.wrist_damping])
            modal = modal_acceleration(t, s0, t_c, p.modes.omega_rad_s, damping, phi, state.phi_impact, onset=onset)
            wrist_rigid = pulse * p.system.rigid_accel_per_force(x, p.hand_grip_m)
            w = p.waveforms(x, v, t, onset=onset)
            np.testing.assert_array_equal(w['grip'], pulse * p.system.rigid_accel_per_force(x, p.grip_sensor_m)
                                          + modal[0])
            np.testing.assert_array_equal(w['wrist'], wrist_rigid + modal[1])
            np.testing.assert_array_equal(w['elbow'],
                                          wrist_rigid * (p.hand_mass_kg * p.chain.elbow_accel_per_hand_force()))
    d = p.predict(10.0, 20.0, 0.5, waveforms=False).to_dict()
    assert d['wrist_model'] == 'paper' and d['elbow_model'] == 'paper'
    assert 'elbow_rigid_body_only' in d['flags'] and 'wrist_racket_motion_at_hand' in d['flags']
    assert d['wrist_tissue_stiffness_n_per_m'] is None


def test_grip_sensor_is_unchanged_by_the_wrist_model(predictor, paper_predictor):
    t = np.arange(2000) / 20000.0
    np.testing.assert_allclose(predictor.waveforms(0.55, 30.0, t)['grip'],
                               paper_predictor.waveforms(0.55, 30.0, t)['grip'], rtol=0, atol=1e-9)


def test_tissue_conserves_the_rigid_body_content(predictor, paper_predictor):
    # net velocity change: H(0) = 1, so the integral of the wrist acceleration is unchanged
    x, v = 0.60, 30.0
    t = np.arange(0, 12000) / 40000.0  # 0.3 s, long enough for modes and tissue to decay
    a_tissue = predictor.waveforms(x, v, t)['wrist']
    a_paper = paper_predictor.waveforms(x, v, t)['wrist']
    dv_paper = np.trapezoid(a_paper, t) if hasattr(np, 'trapezoid') else np.trapz(a_paper, t)
    dv_tissue = np.trapezoid(a_tissue, t) if hasattr(np, 'trapezoid') else np.trapz(a_tissue, t)
    state = predictor.shock_state(x, v)
    impulse = 2 * state.peak_force_n * state.contact.contact_time_s / np.pi
    assert paper_predictor.shock_state(x, v).peak_force_n == state.peak_force_n   # same contact
    assert dv_paper == pytest.approx(impulse * paper_predictor.rigid_accel_per_force(x)['wrist'], rel=2e-3)
    assert dv_tissue == pytest.approx(impulse * predictor.rigid_accel_per_force(x)['wrist'], rel=2e-3)
    # a slow (2.5 Hz) pulse passes unchanged: T -> 1 as f -> 0
    tissue = TissueSDOF(FN, ZETA)
    t_slow = np.linspace(0.0, 0.4, 2001)
    slow_in = rigid_acceleration(t_slow, 100.0, 0.2, 1.0)
    slow_out = tissue_filtered_acceleration(t_slow, 100.0, 0.2, 1.0, np.array([]), np.array([]), np.array([]),
                                            tissue)
    # same peak and same area; H ~ 1 - s^2/wn^2 at low frequency, so once the
    # small transient from the pulse's slope step at t = 0 has decayed the output
    # is the input within (W/wn)^2 ~ 0.4 %
    assert np.max(slow_out) == pytest.approx(np.max(slow_in), rel=5e-3)
    assert np.sum(slow_out) == pytest.approx(np.sum(slow_in), rel=1e-3)
    mid = (t_slow > 0.05) & (t_slow < 0.15)
    np.testing.assert_allclose(slow_out[mid], slow_in[mid], atol=5e-3 * 100.0)


def test_a_700_hz_mode_is_attenuated_by_the_analytic_factor():
    tissue = TissueSDOF(FN, ZETA)
    f, zeta_mode = 700.0, 1e-3
    w = np.array([2 * np.pi * f])
    args = (800.0, 4.6e-3, 0.0, w, np.array([zeta_mode]), np.array([3.0]))
    t = np.linspace(0.15, 0.15 + 10 / f, 8001)  # tissue transient gone (e^-15), mode still ringing
    raw = tissue_filtered_acceleration(t, *args, None)
    filtered = tissue_filtered_acceleration(t, *args, tissue)
    np.testing.assert_allclose(raw, modal_acceleration(t, 800.0, 4.6e-3, w, np.array([zeta_mode]),
                                                       np.array([3.0]), np.array([1.0])), atol=1e-9 * np.abs(raw).max())
    ratio = np.max(np.abs(filtered)) / np.max(np.abs(raw))
    assert ratio == pytest.approx(analytic_t(f), rel=2e-3)
    assert ratio < 0.05  # 700 Hz: about 1/22


def test_exponent_on_a_tissue_pole_stays_finite():
    tissue = TissueSDOF(FN, ZETA)
    d, q = tissue.filter_exponentials(np.array([1.0 + 0j]), np.array([tissue.pole]))
    assert np.all(np.isfinite(d)) and np.all(np.isfinite(q))


def test_chain_elbow_follows_the_wrist(predictor):
    t = np.arange(1000) / 20000.0
    w = predictor.waveforms(0.49, 28.0, t)
    np.testing.assert_allclose(w['elbow'], predictor.elbow_per_wrist * w['wrist'], rtol=1e-12)
    kappa = predictor.hand_mass_kg * predictor.chain.elbow_accel_per_hand_force()
    assert predictor.elbow_per_wrist == pytest.approx(kappa)
    assert -1.0 < kappa < 0.0  # straight arm, shoulder fixed: the elbow recoils, less than the hand


def test_prediction_records_the_models(predictor):
    p = predictor.predict(10.0, 20.0, 0.5)
    d = json.loads(p.to_json())
    assert d['wrist_model'] == 'tissue' and d['elbow_model'] == 'chain'
    assert 'wrist_tissue_sdof' in d['flags'] and 'elbow_rigid_chain' in d['flags']
    assert d['inputs']['layout']['wrist_tissue_frequency_hz'] == FN
    k, c = d['wrist_tissue_stiffness_n_per_m'], d['wrist_tissue_damping_ns_per_m']
    assert k == pytest.approx(predictor.hand_mass_kg * (2 * np.pi * FN) ** 2)
    assert c == pytest.approx(2 * ZETA * predictor.hand_mass_kg * 2 * np.pi * FN)
    assert d['elbow_per_wrist_accel_ratio'] == pytest.approx(predictor.elbow_per_wrist)
    assert p.wrist_peak_accel_mps2 == pytest.approx(np.max(np.abs(p.waveforms['wrist'])))


def test_tissue_lowers_the_wrist_peak_and_raises_the_elbow_where_the_racket_vibrates(predictor, paper_predictor):
    for x in (0.45, 0.49, 0.60):
        a = paper_predictor.predict(0.0, 28.0, x, waveforms=False)
        b = predictor.predict(0.0, 28.0, x, waveforms=False)
        assert b.grip_peak_accel_mps2 == pytest.approx(a.grip_peak_accel_mps2)
        assert b.wrist_peak_accel_mps2 < 0.5 * a.wrist_peak_accel_mps2
        assert b.elbow_peak_accel_mps2 > a.elbow_peak_accel_mps2


# ----------------------------------------------------------------- config
BASE = {'name': 't', 'description': 'test', 'hand_grip_from_grip_end_m': 0.05, 'grip_sensor_from_grip_end_m': 0.21}


def test_layout_defaults_and_yaml(tmp_path):
    layout = build(SensorLayout, {**BASE}, 'x: layouts.t')
    assert (layout.wrist_model, layout.elbow_model) == ('tissue', 'chain')
    assert (layout.wrist_tissue_frequency_hz, layout.wrist_tissue_damping_ratio) == (FN, ZETA)
    presets = load_presets('layout')
    assert presets['paper_layout'].wrist_model == 'tissue'
    assert presets['paper_layout_kawazoe_arm'].wrist_model == 'paper'
    assert presets['paper_layout_kawazoe_arm'].elbow_model == 'paper'
    f = tmp_path / 'sensors.yaml'
    f.write_text('/**:\n  ros__parameters:\n    layouts:\n      mine:\n        description: "d"\n'
                 '        hand_grip_from_grip_end_m: 0.05\n        grip_sensor_from_grip_end_m: 0.21\n'
                 '        wrist_model: tissue\n        wrist_tissue_frequency_hz: 6.0e+1\n'
                 '        wrist_tissue_damping_ratio: 0.3\n        elbow_model: paper\n')
    mine = load_presets('layout', f)['mine']
    assert (mine.wrist_tissue_frequency_hz, mine.wrist_tissue_damping_ratio, mine.elbow_model) == (60.0, 0.3, 'paper')


@pytest.mark.parametrize('key, value, message', [
    ('wrist_model', 'gel', 'must be one of paper, tissue'),
    ('elbow_model', 'tissue', 'must be one of paper, chain'),
    ('wrist_tissue_frequency_hz', 1.0, r'out of range \[5, 300\] Hz'),
    ('wrist_tissue_frequency_hz', 'fast', 'must be a finite number'),
    ('wrist_tissue_damping_ratio', 1.0, r'out of range \[0.05, 0.95\]'),
    ('wrist_tissue_damping_ratio', float('nan'), 'must be a finite number'),
])
def test_layout_validation_names_the_key(key, value, message):
    with pytest.raises(ConfigError, match=message) as err:
        build(SensorLayout, {**BASE, key: value}, 'sensors.yaml: layouts.t')
    assert f'layouts.t.{key}' in str(err.value)


def test_predictor_rejects_an_unknown_model_built_directly(presets):
    bad = dataclasses.replace(presets['layout'], wrist_model='gel')
    with pytest.raises(ValueError, match='wrist_model'):
        Predictor(**{**presets, 'layout': bad})
