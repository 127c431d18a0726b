"""Sensor mounting: a layout's <sensor>_shock_axis turns each sensor's frame into the racket
convention (shock axis +z) before detection."""
import numpy as np
import pytest

from racket_impact_ros import config
from racket_impact_ros.pipeline import ImpactPipeline, PresetNames, analyze_streams
from racket_impact_ros.signal.orientation import SHOCK_AXIS_CHOICES, racket_from_sensor, rotation_matrix
from racket_impact_ros.sim.session import SessionPlan, simulate_session
from racket_impact_ros.streams import SensorStream

from layout_files import layout_file

MOUNTING = {'grip': '-x', 'wrist': '+y'}


@pytest.mark.parametrize('axis', SHOCK_AXIS_CHOICES)
def test_each_mounting_is_a_proper_rotation_onto_the_shock_axis(axis):
    r = rotation_matrix(axis)
    np.testing.assert_array_equal(r @ r.T, np.eye(3))
    assert np.linalg.det(r) == pytest.approx(1.0)
    along = np.zeros(3)
    along['xyz'.index(axis[1])] = 1.0 if axis[0] == '+' else -1.0
    np.testing.assert_array_equal(r @ along, [0.0, 0.0, 1.0])   # the named axis becomes racket +z
    v = np.random.default_rng(3).standard_normal((50, 3)).astype(np.float32)
    index, sign = racket_from_sensor(axis)
    np.testing.assert_array_equal(v[:, index] * sign, (v @ r.T).astype(np.float32))


def test_unknown_axis_rejected():
    with pytest.raises(ValueError, match='shock axis'):
        racket_from_sensor('z')


@pytest.fixture(scope='module')
def session():
    return simulate_session(SessionPlan.from_preset('default_lab', n_strokes=4, seed=3))


def _remounted(session):
    """The session's streams as sensors mounted per MOUNTING would have sent them."""
    streams = dict(session.streams)
    for sensor, axis in MOUNTING.items():
        s = streams[sensor]
        accel = (s.accel.astype(np.float64) @ rotation_matrix(axis)).astype(np.float32)   # v_sensor = R^T v_racket
        streams[sensor] = SensorStream(s.sensor, s.frame_id, s.times_ns, accel, s.sample_rate_hz)
    return streams


def _layout_file(tmp_path):
    return layout_file(tmp_path, 'mounted', **{f'{sensor}_shock_axis': axis for sensor, axis in MOUNTING.items()})


def _summary(results):
    return [(r.event['onset_ns'], r.event['flags'], r.event['estimate']['location_m'],
             r.event['estimate']['relative_speed_mps']) for r in results]


def test_a_remounted_session_with_its_layout_gives_the_same_events(session, tmp_path):
    reference = _summary(analyze_streams(ImpactPipeline(), session.streams, session.truth))
    assert len(reference) == 4
    mounted = ImpactPipeline(PresetNames(layout=_layout_file(tmp_path)))
    assert mounted.detector_config.shock_axes == MOUNTING
    assert _summary(analyze_streams(mounted, _remounted(session), session.truth)) == reference


def test_a_remounted_session_read_as_conventional_is_not(session):
    """The control: the same remounted streams with the conventional layout."""
    reference = _summary(analyze_streams(ImpactPipeline(), session.streams, session.truth))
    wrong = _summary(analyze_streams(ImpactPipeline(), _remounted(session), session.truth))
    assert wrong != reference


def test_the_simulator_sends_mounted_sensors_in_their_own_frame(session, tmp_path):
    """The lab simulator with the mounted layout: the same session, each mounted sensor's samples
    in its own frame (so a live simulated session with that layout is read back correctly)."""
    layout = config.resolve('layout', _layout_file(tmp_path))
    mounted = simulate_session(SessionPlan.from_preset('default_lab', n_strokes=4, seed=3), layout=layout)
    remounted = _remounted(session)
    for sensor in session.streams:
        np.testing.assert_array_equal(mounted.streams[sensor].times_ns, session.streams[sensor].times_ns)
        np.testing.assert_array_equal(mounted.streams[sensor].accel, remounted[sensor].accel)
