"""A 500 Hz simulated session through accel_stream into impact_predictor on an isolated domain:
every stroke gives one event, with the velocity step's low-fidelity estimate and a prediction."""
import json

from std_msgs.msg import String

from node_helpers import Collector, stream_into_predictor
from racket_impact_ros.bag import encodings
from racket_impact_ros.streams import EVENTS_TOPIC, TRUTH_TOPIC

STROKES = 3


def test_500_hz_session_events_carry_a_flagged_prediction():
    collector = Collector({EVENTS_TOPIC: String, TRUTH_TOPIC: String})
    stream_into_predictor(collector, {'strokes': STROKES, 'seed': 31, 'rate_factor': 2.0, 'sample_rate_hz': 500.0},
                          STROKES)
    events = [json.loads(encodings.decode_string(raw)) for raw in collector.raws(EVENTS_TOPIC)]
    truth = [json.loads(encodings.decode_string(raw)) for raw in collector.raws(TRUTH_TOPIC)]
    assert len(truth) == STROKES and len(events) == STROKES
    for event in events:
        assert event['detection']['sample_rate_hz']['grip'] == 500.0
        assert {'low_sample_rate', 'low_fidelity', 'location_from_prior'} <= set(event['flags'])
        assert event['estimate']['method'] == 'velocity_step'
        assert event['prediction'] is not None and event['prediction_sigma'] is not None
        assert event['truth'] is not None and event['prediction_at_truth'] is not None
    # each stroke's relative speed within 20 % (the step's RMS at 500 Hz is about 8 %)
    for record in truth:
        near = min(events, key=lambda e: abs(e['onset_ns'] + e['estimate']['onset_shift_s'] * 1e9
                                              - record['impact_time_ns']))
        assert abs(near['onset_ns'] + near['estimate']['onset_shift_s'] * 1e9 - record['impact_time_ns']) < 2e6
        speed = record['relative_speed_mps']
        assert abs(near['estimate']['relative_speed_mps'] - speed) < 0.2 * speed
