"""Sensor stamp delays: a layout's <sensor>_stamp_delay_s moves a late-stamped sensor's blocks
back onto the racket clock before the sensors are aligned."""
import dataclasses
import types

import numpy as np
import pytest

from racket_impact_ros import config
from racket_impact_ros.pipeline import ImpactPipeline, PresetNames, analyze_streams
from racket_impact_ros.signal.detect import DetectorConfig
from racket_impact_ros.signal.stamp_delay import stamp_delays_s
from racket_impact_ros.signal.surrogate_cache import predictor_cache_key
from racket_impact_ros.sim.session import SessionPlan, simulate_session
from racket_impact_ros.streams import SensorStream

from layout_files import layout_file

#: a wrist IMU behind a causal low-pass (a few ms at 1 kHz), a grip stamped late on a DAQ's
#: buffer, an elbow stamped early: delays in s
DELAYS = {'grip': 0.0013, 'wrist': 0.0065, 'elbow': -0.003}


@pytest.fixture(scope='module')
def session():
    return simulate_session(SessionPlan.from_preset('default_lab', n_strokes=4, seed=5))


def _delayed(session):
    """The session's streams as sensors stamping DELAYS late would have sent them."""
    return {sensor: SensorStream(s.sensor, s.frame_id, s.times_ns + int(round(DELAYS[sensor] * 1e9)), s.accel,
                                 s.sample_rate_hz)
            for sensor, s in session.streams.items()}


def _layout_file(tmp_path):
    return layout_file(tmp_path, 'delayed', **{f'{sensor}_stamp_delay_s': delay for sensor, delay in DELAYS.items()})


def _summary(results):
    return [(r.event['onset_ns'], r.event['flags'], r.event['estimate']['location_m'],
             r.event['estimate']['relative_speed_mps'], r.event['window_start_ns']) for r in results]


def test_the_layout_gives_the_detector_its_delays(tmp_path):
    layout = config.resolve('layout', _layout_file(tmp_path))
    assert stamp_delays_s(layout) == DELAYS
    assert stamp_delays_s(config.resolve('layout')) == {}
    pipeline = ImpactPipeline(PresetNames(layout=_layout_file(tmp_path)))
    assert pipeline.detector_config.stamp_delays_s == DELAYS


def test_a_delayed_session_with_its_layout_gives_the_same_events(session, tmp_path):
    reference = _summary(analyze_streams(ImpactPipeline(), session.streams, session.truth))
    assert len(reference) == 4
    delayed = ImpactPipeline(PresetNames(layout=_layout_file(tmp_path)))
    got = _summary(analyze_streams(delayed, _delayed(session), session.truth))
    # the same samples on the same stamps; the blocks reach the detector in another order
    # (each sensor's as late as its stamps), so its processing passes fall elsewhere: equal
    # to float rounding
    assert [(g[0], g[1], g[4]) for g in got] == [(r[0], r[1], r[4]) for r in reference]
    np.testing.assert_allclose([g[2:4] for g in got], [r[2:4] for r in reference], rtol=1e-9)


def test_a_delayed_session_read_without_its_delays_is_not(session):
    """The control: the wrist 5.2 ms behind the grip moves the fit's wrist data against its model."""
    reference = _summary(analyze_streams(ImpactPipeline(), session.streams, session.truth))
    wrong = analyze_streams(ImpactPipeline(), _delayed(session), session.truth)
    assert len(wrong) == len(reference)
    assert [w[0] for w in _summary(wrong)] == [r[0] + int(round(DELAYS['grip'] * 1e9)) for r in reference]
    assert [w[2:4] for w in _summary(wrong)] != [r[2:4] for r in reference]


def test_the_simulator_stamps_delayed_sensors_late(session, tmp_path):
    layout = config.resolve('layout', _layout_file(tmp_path))
    delayed = simulate_session(SessionPlan.from_preset('default_lab', n_strokes=4, seed=5), layout=layout)
    expected = _delayed(session)
    for sensor in session.streams:
        np.testing.assert_array_equal(delayed.streams[sensor].times_ns, expected[sensor].times_ns)
        np.testing.assert_array_equal(delayed.streams[sensor].accel, session.streams[sensor].accel)
    assert [t['impact_time_ns'] for t in delayed.truth] == [t['impact_time_ns'] for t in session.truth]


@pytest.mark.parametrize('delays', [{'knee': 0.001}, {'wrist': 0.6}, {'wrist': float('nan')}, {'wrist': True}])
def test_bad_delays_are_rejected(delays):
    with pytest.raises(ValueError, match='stamp_delays_s'):
        DetectorConfig(stamp_delays_s=delays)


def test_delays_mounting_and_names_do_not_change_the_surrogate_tables():
    parts = {k: config.resolve(k) for k in ('racket', 'ball', 'strings', 'arm', 'layout')}
    key = predictor_cache_key(types.SimpleNamespace(**parts))
    aligned = dataclasses.replace(parts['layout'], name='lab_b', description='the same rig, other sensors',
                                  wrist_stamp_delay_s=0.004, grip_shock_axis='-x', grip_frame_id='handle_imu')
    assert predictor_cache_key(types.SimpleNamespace(**{**parts, 'layout': aligned})) == key
    moved = dataclasses.replace(parts['layout'], grip_sensor_from_grip_end_m=parts['layout'].grip_sensor_from_grip_end_m
                                + 0.01)
    assert predictor_cache_key(types.SimpleNamespace(**{**parts, 'layout': moved})) != key
