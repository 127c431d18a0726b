"""The inverse estimate on the independent simulator's sessions: the issue's targets
(location at most 15 mm RMS over the face, speed at most 5 % RMS) on string hits of fresh
sessions whose seeds no setting was chosen on (21 and 22; bench/inverse_eval.py runs the
larger sets the README quotes)."""
import numpy as np
import pytest

from racket_impact_ros.pipeline import ImpactPipeline, analyze_streams
from racket_impact_ros.sim.session import SessionPlan, simulate_session


@pytest.fixture(scope='module')
def errors():
    """(location error m, relative speed error, true location m) of every matched string hit."""
    pipeline = ImpactPipeline()
    rows = []
    for seed in (21, 22):
        session = simulate_session(SessionPlan.from_preset('default_lab', n_strokes=24, seed=seed))
        for result in analyze_streams(pipeline, session.streams, session.truth):
            truth, estimate = result.event.get('truth'), result.event['estimate']
            if truth is None or truth['frame_hit'] or estimate.get('location_m') is None:
                continue
            x, v = truth['location_from_grip_end_m'], truth['relative_speed_mps']
            rows.append((estimate['location_m'] - x, (estimate['relative_speed_mps'] - v) / v, x))
    return np.array(rows)


def test_location_and_speed_within_the_targets_on_fresh_sessions(errors):
    assert len(errors) >= 40                      # of 48 strokes, a few are rim hits
    dx, dv = errors[:, 0], errors[:, 1]
    assert np.sqrt(np.mean(dx ** 2)) <= 0.015     # m
    assert np.sqrt(np.mean(dv ** 2)) <= 0.05
    # and no large bias: with the wrist read at P1 the estimates sat about 10 mm out
    assert abs(np.mean(dx)) <= 0.006


def test_no_estimate_is_far_off_on_string_hits(errors):
    """No hit on the strings estimated on the far side of the face (the first mode's face
    node splits the face in two: a wrong side costs 50-180 mm)."""
    assert np.max(np.abs(errors[:, 0])) < 0.05
