"""500 Hz sensors through the offline pipeline (the live nodes run the same stages): every
string hit gets a low-fidelity estimate from the grip's velocity step and a prediction at
it, flagged; a 20 kHz session of the same strokes keeps the inverse fit; a grip that clips
gets none. At 3.2 kHz (a high-g MEMS accelerometer's top output rate) the onset is the kink
fit's and the inverse fit stays off its onset-shift bound."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from racket_impact_ros.pipeline import ImpactPipeline, analyze_streams
from racket_impact_ros.sim.session import SessionPlan, simulate_session

SEED = 21
STROKES = 6


@pytest.fixture(scope='module')
def pipeline():
    return ImpactPipeline()


def _session(rate_hz: float):
    return simulate_session(SessionPlan.from_preset('default_lab', seed=SEED, n_strokes=STROKES, sample_rate_hz=rate_hz,
                                                    frame_hit_fraction=0.0))


def _results(pipeline, rate_hz):
    """(result, nearest stroke's truth) per event of the session at ``rate_hz``."""
    session = _session(rate_hz)
    impacts = np.array([t['impact_time_ns'] for t in session.truth])
    out = []
    for result in analyze_streams(pipeline, session.streams, session.truth):
        # the nearest stroke, whatever the truth index matched
        nearest = session.truth[int(np.argmin(np.abs(impacts - result.event['onset_ns'])))]
        out.append((result, nearest))
    return out


def _events(pipeline, rate_hz):
    return [(result.event, truth) for result, truth in _results(pipeline, rate_hz)]


@pytest.fixture(scope='module')
def results_500(pipeline):
    return _results(pipeline, 500.0)


@pytest.fixture(scope='module')
def events_500(results_500):
    return [(result.event, truth) for result, truth in results_500]


def test_500_hz_strokes_get_a_flagged_velocity_step_estimate_and_a_prediction(pipeline, events_500):
    events = events_500
    assert sorted(t['stroke_index'] for _, t in events) == list(range(STROKES))
    for event, truth in events:
        est = event['estimate']
        assert est['method'] == 'velocity_step'
        assert {'low_sample_rate', 'low_fidelity', 'location_from_prior'} <= set(event['flags'])
        assert 'no_prediction' not in event['flags'] and event['prediction'] is not None
        # the truth index matched the stroke although the 500 Hz onset may be > 5 ms off
        assert event['truth'] is not None and event['truth']['stroke_index'] == truth['stroke_index']
        assert event['prediction_at_truth'] is not None
        assert event['prediction_sigma'] is not None
        racket_centre = pipeline.objects['racket'].face_centre_from_grip_end_m
        assert est['location_m'] == pytest.approx(racket_centre)
        v = truth['relative_speed_mps']
        assert abs(est['relative_speed_mps'] - v) < 3.0 * est['relative_speed_sigma_mps']
        assert abs(est['relative_speed_mps'] - v) < 0.2 * v
        # the contact start (onset + shift) against the simulated impact time, within 2 ms
        start_ns = event['onset_ns'] + est['onset_shift_s'] * 1e9
        assert abs(start_ns - truth['impact_time_ns']) < 2.0e6


def test_the_contact_start_is_closer_than_the_500_hz_detector_onset(events_500):
    events = events_500
    assert max(abs(e['onset_ns'] - t['impact_time_ns']) for e, t in events) > 5e6   # beyond a 20 kHz match
    onset = np.array([e['onset_ns'] - t['impact_time_ns'] for e, t in events]) * 1e-9
    start = onset + np.array([e['estimate']['onset_shift_s'] for e, _ in events])
    assert np.sqrt(np.mean(start ** 2)) < 0.5 * np.sqrt(np.mean(onset ** 2))


def test_500_hz_predicted_waveforms_are_the_model_band_limited_as_sampled(pipeline, results_500):
    """The published prediction keeps the model's velocity step (its area) but not its content
    above the sensor's band, and so follows the measured grip better than the model sampled
    directly, which folds the frame's modes into the samples."""
    direct_corr, published_corr = [], []
    for result, _ in results_500:
        est = result.event['estimate']
        wave = result.waveforms['grip']
        t = np.asarray(wave['t_s'])
        fine = np.arange(t[0], t[-1], 1.0 / 50_000.0)
        model = lambda tt: pipeline.predictor.waveforms(est['location_m'], est['relative_speed_mps'],  # noqa: E731
                                                        tt - est['onset_shift_s'])['grip']
        area = float(np.trapezoid(model(fine), fine))
        assert np.trapezoid(wave['predicted'], t) == pytest.approx(area, rel=0.03)
        direct = model(t)
        direct_corr.append(np.corrcoef(direct, wave['measured'])[0, 1])
        published_corr.append(np.corrcoef(wave['predicted'], wave['measured'])[0, 1])
        assert np.max(np.abs(wave['predicted'])) < np.max(np.abs(model(fine)))
    assert np.median(published_corr) > np.median(direct_corr)


def test_20_khz_strokes_keep_the_inverse_fit(pipeline):
    events = _events(pipeline, 20000.0)
    assert len(events) == STROKES
    assert all(e['estimate']['method'] != 'velocity_step' and 'low_fidelity' not in e['flags'] for e, _ in events)


def test_3200_hz_onsets_come_from_the_rise_and_the_fit_stays_off_its_shift_bound(pipeline):
    """The first lobe's rise holds 3-6 samples at 3.2 kHz, enough for the kink fit. A half-sine
    template on the held frame's first lobe, which is broader and later than the force's
    half-sine, put these onsets 0.86-2.0 ms late, the inverse fit's onset shift (+-1 ms) then
    ended at its bound on 5 of the 6 strokes, and two locations came 37 and 168 mm off."""
    events = _events(pipeline, 3200.0)
    assert sorted(t['stroke_index'] for _, t in events) == list(range(STROKES))
    onset_ms = np.array([e['onset_ns'] - t['impact_time_ns'] for e, t in events]) * 1e-6
    assert np.all(onset_ms < 0.5), onset_ms
    assert abs(onset_ms.mean()) < 0.8, onset_ms
    assert sum('shift_at_bound' in e['flags'] for e, _ in events) <= 1
    located = [(e, t) for e, t in events if e['prediction'] is not None]
    assert len(located) >= STROKES - 1
    dl = np.array([e['estimate']['location_m'] - t['location_from_grip_end_m'] for e, t in located])
    assert np.sqrt(np.mean(dl ** 2)) < 0.02, dl


def test_a_clipping_500_hz_grip_gets_no_prediction(pipeline):
    session = _session(500.0)
    grip = session.streams['grip']
    # a range every stroke's grip pulse exceeds (the sampled peaks, from the samples themselves)
    peaks = [float(np.max(np.abs(grip.accel[np.abs(grip.times_ns - t['impact_time_ns']) < 20_000_000, 2])))
             for t in session.truth]
    rail = 0.3 * min(peaks)
    grip.accel[:, 2] = np.clip(grip.accel[:, 2], -rail, rail)
    # at 500 Hz the rail holds a sample or two per pulse: the sensor's range tells (as configured in a lab)
    ranged = ImpactPipeline(detector_config=dataclasses.replace(pipeline.detector_config,
                                                                saturation_mps2={'grip': rail}))
    results = analyze_streams(ranged, session.streams, session.truth)
    assert len(results) == STROKES
    for r in results:
        assert r.event['prediction'] is None and 'no_prediction' in r.event['flags']
        assert 'saturated:grip' in r.event['estimate']['flags']


def test_truth_tolerance_follows_the_slowest_sensor_within_bounds():
    from types import SimpleNamespace as NS

    from racket_impact_ros.pipeline import TRUTH_MATCH_MAX_S, TRUTH_MATCH_S, truth_tolerance_s

    def window(*rates):
        return NS(windows={f's{i}': NS(sample_rate_hz=r) for i, r in enumerate(rates)})
    assert truth_tolerance_s(window(20000.0, 20000.0)) == TRUTH_MATCH_S
    assert truth_tolerance_s(window(20000.0, 500.0)) == pytest.approx(0.016)     # 8 periods
    assert truth_tolerance_s(window(20000.0, 20.0)) == TRUTH_MATCH_MAX_S       # a wildly wrong rate: capped
    assert truth_tolerance_s(window(None)) == TRUTH_MATCH_S
