"""The estimate stage's predictions in a helper process (prediction_helper): the same
predictions as made in turn, started from the estimator's solution before its consistency
refits, and a helper that dies costs nothing."""
import os
import signal

import numpy as np
import pytest

from event_helpers import untimed
from racket_impact_ros.pipeline import ImpactPipeline
from racket_impact_ros.prediction_helper import PredictionHelper
from racket_impact_ros.prediction_points import sigma_points, sigma_steps


@pytest.fixture(scope='module')
def pipeline():
    return ImpactPipeline()


@pytest.fixture()
def helper(pipeline):
    failures = []
    stages = PredictionHelper.spawn(pipeline.objects, pipeline.support, on_failure=failures.append)
    stages.failures = failures
    yield stages
    stages.close()


def test_the_helper_makes_the_predictions_made_in_turn(helper, pipeline):
    assert helper.available and helper.pid is not None
    for x, v, steps in ((0.52, 31.0, (0.004, 0.6)), (0.61, 24.0, (0.011, 1.4)), (0.45, 40.0, None)):
        assert helper.submit(x, v, steps)
        assert helper.collect() == sigma_points(pipeline.predictor, pipeline.support, x, v, steps)
    assert helper.collect() is None            # nothing pending
    assert not helper.failures


def test_a_superseded_request_gives_way_to_the_last(helper, pipeline):
    """Two requests in a row (the estimator's best fit, then the runner-up that beat it): the
    collected points are the last request's."""
    assert helper.submit(0.50, 30.0, (0.004, 0.6))
    assert helper.submit(0.57, 26.0, (0.006, 0.8))
    assert helper.collect() == sigma_points(pipeline.predictor, pipeline.support, 0.57, 26.0, (0.006, 0.8))
    assert helper.collect() is None
    assert not helper.failures


def test_the_solution_is_announced_before_a_runner_up_is_refitted(pipeline, monkeypatch):
    """On simulated impacts: when a runner-up minimum is refitted, the best fit is handed over
    before that refit; a second announcement comes only when the runner-up wins; the last one
    is always the returned estimate (location, speed, statistical covariance)."""
    from racket_impact_ros.pipeline import analyze_streams
    from racket_impact_ros.sim.session import SessionPlan, simulate_session
    est = pipeline.estimator
    log, seen = [], []
    refine = est._refine
    monkeypatch.setattr(est, '_refine', lambda preps, *a, **k: (
        log.append('runner-up' if k.get('reweight') == 0 and len(preps) > 1 else 'refine') or refine(preps, *a, **k)))
    estimate = est.estimate

    def announced(*args, **kwargs):
        log.clear()
        calls = []
        result = estimate(*args, **kwargs, on_solution=lambda x, v, cov: (calls.append((x, v, cov)),
                                                                            log.append('solution')))
        seen.append((list(log), calls, result))
        return result

    monkeypatch.setattr(est, 'estimate', lambda *a, **k: announced(*a, **{n: w for n, w in k.items()
                                                                           if n != 'on_solution'}))
    session = simulate_session(SessionPlan.from_preset('default_lab', n_strokes=12, seed=41))
    analyze_streams(pipeline, session.streams, session.truth)
    early = 0
    for order, calls, result in seen:
        if not calls:
            continue
        x, v, cov = calls[-1]
        assert (x, v) == (result.location_m, result.relative_speed_mps)
        np.testing.assert_array_equal(cov, result.statistical_covariance)
        if 'runner-up' in order and order.index('solution') < order.index('runner-up'):
            early += 1
            assert len(calls) == 1 or calls[0][:2] != calls[1][:2]   # announced again: the runner-up won
        else:
            assert len(calls) == 1
    assert early >= 3


def test_the_stage_hands_the_solution_over_before_the_consistency_refits(pipeline, monkeypatch):
    """The pipeline submits once, with the estimate's location and speed and the steps of its
    statistical covariance (which the consistency check then inflates), and uses the points."""
    calls, order = [], []

    class Recorder:
        def submit(self, x, v, steps):
            calls.append((x, v, steps))
            order.append('submit')
            return True

        def collect(self):
            order.append('collect')
            return sigma_points(pipeline.predictor, pipeline.support, *calls[-1])

    consistency = pipeline.estimator._consistency
    monkeypatch.setattr(pipeline.estimator, '_consistency', lambda *a: order.append('consistency') or consistency(*a))
    monkeypatch.setattr(pipeline, 'prediction_helper', Recorder())
    staged = pipeline.warm_up()
    assert order == ['submit', 'consistency', 'collect']
    monkeypatch.setattr(pipeline, 'prediction_helper', None)
    alone = pipeline.warm_up()
    estimate = staged.event['estimate']
    x, v, steps = calls[0]
    assert (x, v) == (estimate['location_m'], estimate['relative_speed_mps'])
    assert steps[0] < 0.5 * estimate['location_sigma_m'] or steps[0] == 1e-3   # before the inflation
    assert untimed(staged.event) == untimed(alone.event)
    assert 'statistical_covariance' not in estimate


def test_a_killed_helper_is_given_up_and_the_pipeline_predicts_itself(helper, pipeline, monkeypatch):
    monkeypatch.setattr(pipeline, 'prediction_helper', helper)
    first = pipeline.warm_up()
    os.kill(helper.pid, signal.SIGKILL)
    second = pipeline.warm_up()
    assert not helper.available and helper.failures and helper.failed == helper.failures[0]
    assert not helper.submit(0.5, 30.0, (0.002, 0.3))
    third = pipeline.warm_up()
    assert len(helper.failures) == 1
    assert untimed(first.event) == untimed(second.event) == untimed(third.event)
    assert first.event['prediction_sigma'] is not None


def test_a_helper_that_does_not_start_in_time_is_given_up(pipeline):
    stages = PredictionHelper.spawn(pipeline.objects, pipeline.support, start_timeout_s=1e-4)
    try:
        assert not stages.available and 'TimeoutError' in stages.failed
        assert not stages.submit(0.5, 30.0, None)
    finally:
        stages.close()


def test_sigma_steps_follow_the_covariance():
    assert sigma_steps(np.diag([0.01 ** 2, 2.0 ** 2, 1e-8])) == pytest.approx((0.005, 1.0))
    assert sigma_steps(np.diag([1e-8, 1e-6, 1e-8])) == (1e-3, 0.05)       # the smallest steps
    assert sigma_steps(np.diag([np.inf, 1.0, 1.0])) is None
