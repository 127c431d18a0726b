"""The committed bags/ corpus equals a fresh regeneration (sensor messages bit for bit,
the truth records to 1e-6), and each bag reads back with the counts its metadata states."""
import filecmp
import importlib.util
import json
import math
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from racket_impact_ros.bag import open_bag

REPO = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location('make_corpus', REPO / 'bags' / 'make_corpus.py')
make_corpus = importlib.util.module_from_spec(spec)
spec.loader.exec_module(make_corpus)
TRUTH_TOPIC = '/racket_impact/truth'


def _messages(path: Path):
    """topic -> [(stamp ns, raw CDR bytes)] in the bag's order."""
    out = {}
    with Reader(path) as reader:
        for connection, stamp, raw in reader.messages():
            out.setdefault(connection.topic, []).append((stamp, bytes(raw)))
    return out


def _close(a, b) -> bool:
    """Equal JSON values, floats to 1e-6 relative."""
    if isinstance(a, float) or isinstance(b, float):
        return all(isinstance(v, (int, float)) for v in (a, b)) and math.isclose(a, b, rel_tol=1e-6, abs_tol=1e-9)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(_close, a, b))
    return a == b


@pytest.mark.parametrize('name', sorted(make_corpus.CORPUS))
def test_committed_bag_matches_regeneration(name, tmp_path):
    """The files' bytes are not compared: the simulator's truth values (ball speed out,
    peak accelerations) differ between CPUs (OpenBLAS and numpy pick their SIMD kernels by
    CPU; up to 7e-9 relative between the host the bags were made on and an AMD EPYC, through the eigen-solution
    and the integration), which changes the JSON text and so the chunk lengths. The sensor
    messages, quantised to the sensor's resolution, must be identical."""
    fresh = make_corpus.make(name, tmp_path)
    committed = REPO / 'bags' / name
    names = sorted(p.name for p in committed.iterdir())
    assert names == sorted(p.name for p in fresh.iterdir())
    match, mismatch, errors = filecmp.cmpfiles(committed, fresh, ['metadata.yaml'], shallow=False)
    assert match == ['metadata.yaml']
    old, new = _messages(committed), _messages(fresh)
    assert sorted(old) == sorted(new)
    store = get_typestore(Stores.ROS2_JAZZY)
    for topic, records in old.items():
        assert [t for t, _ in records] == [t for t, _ in new[topic]], topic
        if topic != TRUTH_TOPIC:
            assert records == new[topic], topic
            continue
        for (_, a), (_, b) in zip(records, new[topic]):
            truth_a, truth_b = (json.loads(store.deserialize_cdr(raw, 'std_msgs/msg/String').data) for raw in (a, b))
            assert _close(truth_a, truth_b), (truth_a, truth_b)


@pytest.mark.parametrize('name', sorted(make_corpus.CORPUS))
def test_corpus_bag_counts_and_truth(name):
    with open_bag(REPO / 'bags' / name, strict=True) as bag:
        counts = bag.count_messages()
        assert counts == {t: info.count for t, info in bag.topics.items()}
        truth = bag.read_truth()
        assert len(truth) >= 3
        assert len(bag.read_sensor_streams()) == 3
    assert (REPO / 'bags' / 'README.md').read_text().count(name) == 1
