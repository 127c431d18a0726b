"""Onset of the detector on the independent simulator's strokes (a flexible frame, a
real bending wave between the impact and the handle sensor)."""
import dataclasses

import numpy as np
import pytest

from racket_impact_ros.pipeline import ImpactPipeline
from racket_impact_ros.signal.detect import detect_offline
from racket_impact_ros.sim.session import SessionPlan, simulate_session


@pytest.fixture(scope='module')
def session():
    return simulate_session(SessionPlan.from_preset('default_lab', n_strokes=10, seed=31))


def _onset_errors_ms(session, cfg):
    truth = np.array([r['impact_time_ns'] for r in session.truth if not r['frame_hit']], np.int64)
    onsets = np.array([w.onset_ns for w in detect_offline(session.streams, cfg)], np.int64)
    nearest = onsets[np.argmin(np.abs(onsets[None, :] - truth[:, None]), axis=1)]
    assert np.all(np.abs(nearest - truth) < 5e6)
    return (nearest - truth) * 1e-6


def test_grip_onset_is_the_contact_start_once_the_front_travel_is_removed(session):
    """The handle sees the impact only when the bending-wave front arrives: without the
    travel correction the onset is late by about that time; with the pipeline's settings
    it is the contact start within the 0.2 ms target at 20 kHz."""
    cfg = ImpactPipeline().detector_config
    wave = cfg.primary_wave
    assert wave is not None
    late = _onset_errors_ms(session, dataclasses.replace(cfg, primary_wave=None))
    corrected = _onset_errors_ms(session, cfg)
    assert np.mean(late) > 0.5 * wave.delay_s(20000.0) * 1e3
    assert abs(np.mean(corrected)) < 0.06
    assert np.sqrt(np.mean(corrected ** 2)) < 0.15
    assert np.sqrt(np.mean(corrected ** 2)) < 0.7 * np.sqrt(np.mean(late ** 2))


def test_onset_of_hits_whose_front_precedes_a_late_main_rise():
    """Hits 0.51-0.52 m from the grip end: the front reaches the handle as a small
    wiggle and the main rise follows ~0.2 ms later. The onset must come from the
    front (the first persistent departure), not from the main rise: each hit within
    the 0.2 ms target (locked on the main rise they came 0.17-0.26 ms late)."""
    plan = SessionPlan.from_preset('default_lab', n_strokes=8, seed=3, location_offset_m=-0.011,
                                   location_sd_m=0.003, frame_hit_fraction=0.0)
    near = simulate_session(plan)
    assert all(0.505 < r['location_from_grip_end_m'] < 0.52 for r in near.truth)
    errors = _onset_errors_ms(near, ImpactPipeline().detector_config)
    assert np.max(np.abs(errors)) < 0.2, errors
    assert np.sqrt(np.mean(errors ** 2)) < 0.12, errors
