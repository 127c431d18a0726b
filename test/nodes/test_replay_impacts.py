"""Corpus bags replayed through accel_stream into impact_predictor: one event per stroke."""
import json

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import String

from node_helpers import BAGS, Collector, NodeProcess, stream_into_predictor
from racket_impact_ros.bag import encodings, open_bag
from racket_impact_ros.streams import EVENTS_TOPIC, SENSORS, waveform_topic

EVENT_KEYS = {'schema', 'version', 'impact_id', 'onset_ns', 'window_start_ns', 'detection', 'estimate',
              'prediction', 'prediction_at_truth', 'truth', 'measured', 'flags', 'processing_time_s',
              'processing_cpu_s', 'waveform_stamps_ns'}


def replay_events(bag_name: str, timeout: float = 180.0):
    """Replay one corpus bag at twice real time (paced, as ``make run`` streams) and return
    (events, truth, waveform counts)."""
    path = BAGS / bag_name
    with open_bag(path) as bag:
        truth = bag.read_truth()
        encoding = {s: bag.topics[t].encoding for s, t in bag.sensor_topics().items()}
    topics = {EVENTS_TOPIC: String}
    topics.update({waveform_topic(s, 'measured'): PointCloud2 for s in SENSORS})
    collector = Collector(topics)
    stream_into_predictor(collector, {'source': 'bag', 'bag_path': str(path), 'rate_factor': 2.0}, len(truth),
                          timeout, impact_params={f'{s}_encoding': e for s, e in encoding.items()})
    events = [json.loads(encodings.decode_string(raw)) for raw in collector.raws(EVENTS_TOPIC)]
    waves = {s: collector.count(waveform_topic(s, 'measured')) for s in SENSORS}
    return events, truth, waves


def match_once(events, truth, tolerance_s=0.005):
    """Every truth stroke matched by exactly one event onset within tolerance."""
    for record in truth:
        hits = [e for e in events if abs(e['onset_ns'] - record['impact_time_ns']) <= tolerance_s * 1e9]
        assert len(hits) == 1, f"stroke {record['stroke_index']}: {len(hits)} events"
    assert len(events) == len(truth)


def test_clean_centre_bag_one_event_per_stroke_with_schema():
    events, truth, waves = replay_events('clean_centre_mcap')
    match_once(events, truth)
    for event in events:
        assert EVENT_KEYS <= set(event)
        assert event['schema'] == 'racket_impact/event' and event['version'] == 1
        assert event['truth'] is not None  # truth replayed from the bag was attached
        assert set(event['detection']['sensors_present']) == set(SENSORS)
    assert all(count == len(truth) for count in waves.values())


@pytest.mark.parametrize('bag_name', ['across_face_sqlite3', 'noisy_mcap', 'imu_1khz_sqlite3'])
def test_flagged_bags_lose_nothing(bag_name):
    events, truth, _ = replay_events(bag_name)
    match_once(events, truth)
    by_stroke = {r['stroke_index']: next(e for e in events if abs(e['onset_ns'] - r['impact_time_ns']) < 5e6)
                 for r in truth}
    for record in truth:
        flags = by_stroke[record['stroke_index']]['flags']
        if any(record['saturated'].values()):
            assert 'saturated' in flags
    if bag_name == 'imu_1khz_sqlite3':
        assert all('low_sample_rate' in e['flags'] for e in events)


def processing_values(collector) -> dict:
    """The values of impact_predictor's latest 'processing' diagnostics status ({} before any)."""
    raws = collector.raws('/diagnostics')
    if not raws:
        return {}
    array = deserialize_message(raws[-1], DiagnosticArray)
    return {kv.key: kv.value for st in array.status if st.name.endswith('processing') for kv in st.values}


def processing_done(collector, strokes):
    """impact_predictor's latest /diagnostics: every stroke published, nothing pending."""
    values = processing_values(collector)
    return values.get('events') == str(strokes) and values.get('impacts_pending') == '0'


def test_a_subscriber_that_joins_after_the_session_still_gets_every_record():
    """Record topics are transient-local: a subscription created after every event went out (as when
    discovery matches late) still receives them; on a volatile topic it would get none. (Waveforms are
    transient-local too, but a late subscriber was seen to get 2 of 3 of them in 1 of ~10 runs, cause not
    found: not asserted here, named in the README.)"""
    path = BAGS / 'clean_centre_mcap'
    with open_bag(path) as bag:
        strokes = len(bag.read_truth())
    collector = Collector({'/diagnostics': DiagnosticArray})
    impact = NodeProcess('impact_predictor')
    stream = NodeProcess('accel_stream', {'source': 'bag', 'bag_path': str(path), 'rate_factor': 0.0,
                                          'wait_for_subscribers': 1, 'wait_timeout_s': 120.0})
    try:
        assert stream.wait(180.0) == 0
        assert collector.wait_for(lambda: processing_done(collector, strokes), 60.0)
        # the node's default: the pipeline ran in its child process, which did not fail
        diagnostics = processing_values(collector)
        assert diagnostics['pipeline_in_child_process'] == 'True', diagnostics
        assert diagnostics['child_process_failure'] == '' and diagnostics['processing_errors'] == '0'
        collector.subscribe(EVENTS_TOPIC, String)
        collector.wait_for(lambda: collector.count(EVENTS_TOPIC) >= strokes, 15.0)
    finally:
        stream.stop()
        impact.stop()
        collector.close()
    assert collector.count(EVENTS_TOPIC) == strokes
