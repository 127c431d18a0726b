"""Sensor computer and analysis computer apart: two network namespaces, one veth link.

``accel_stream`` (a simulated session) runs in the *sensor* namespace,
``impact_predictor`` and ``shock_report`` (recording) in the *analysis*
namespace. DDS discovery crosses the link by multicast (route 224.0.0.0/4 on
the veth in each namespace) with ROS_STATIC_PEERS as a second way;
FASTDDS_BUILTIN_TRANSPORTS=UDPv4 keeps any data from taking shared memory,
so everything the analysis side gets has crossed the veth.

Checked from the report node's recording, after SIGINT:
- every block accel_stream published arrived exactly once (byte-identical,
  compared with the deterministic SimMessageSource computed in this process);
- every truth stroke has exactly one event (onset within 5 ms), no extra ones;
- the same with 1% random packet loss in both directions (iptables statistic
  match on INPUT in each namespace): reliable QoS repairs every loss; the
  iptables counters prove packets were dropped.

Needs root, ``ip netns`` and ``iptables``; skips elsewhere with the reason.
"""
from __future__ import annotations

import collections
import concurrent.futures
import hashlib
import json
import os
import signal
import subprocess
import time
from functools import lru_cache
from pathlib import Path
from typing import Dict, Optional

import pytest

import netns
from racket_impact_ros.bag import encodings, read_segments
from racket_impact_ros.session_runner import node_command
from racket_impact_ros.streams import EVENTS_TOPIC, SENSOR_TOPICS, SENSORS, TRUTH_TOPIC

pytestmark = pytest.mark.twohost

SESSION = {'strokes': 4, 'seed': 3}
RATE_FACTOR = 2.0
LOSS = 0.01
MATCH_TOLERANCE_S = 0.005
STARTUP_TIMEOUT_S = 240.0  # impact_predictor builds its inverse-fit surrogate at start (tens of s)


@pytest.fixture(scope='module')
def two_host_support():
    reason = netns.missing_requirements()
    if reason:
        pytest.skip(f'two-host test: {reason}')


@lru_cache(maxsize=2)
def digest(raw: bytes) -> str:
    """Digest of a serialized message, zero-padded to 4 bytes (DDS pads payloads; recorded copies carry it)."""
    raw = bytes(raw)
    return hashlib.sha1(raw + b'\0' * (-len(raw) % 4)).hexdigest()


def expected_session(strokes: int, seed: int):
    """What accel_stream publishes for these settings: per key, the digests of the raw messages; truth records."""
    from racket_impact_ros import sources

    source = sources.SimMessageSource(sources.SimSettings(strokes=strokes, seed=seed))
    digests = collections.defaultdict(collections.Counter)
    truth = []
    try:
        while True:
            message = source.next()
            if message is None:
                break
            digests[message.key][digest(message.raw)] += 1
            if message.key == 'truth':
                truth.append(json.loads(encodings.decode_string(message.raw)))
    finally:
        source.close()
    return dict(digests), truth


class NsNode:
    """A node process inside a namespace; output to files; stopped with SIGINT."""

    def __init__(self, host: netns.Host, name: str, params: dict, env: dict, log_dir: Path, info: bool = False):
        self.name = name
        argv = node_command(name, params, None)
        if info:  # node_command sets warn for all; let this node's own logger speak (its 'published' line)
            argv += ['--log-level', f'{name}:=info']
        self.out = open(log_dir / f'{name}.out', 'w+')
        self.err = open(log_dir / f'{name}.err', 'w+')
        self.proc = subprocess.Popen(host.command(argv), stdin=subprocess.DEVNULL, stdout=self.out, stderr=self.err,
                                     env=env, start_new_session=True)

    def stop(self, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return self.proc.wait()

    def stderr(self) -> str:
        self.err.flush()
        self.err.seek(0)
        return self.err.read()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.out.close()
        self.err.close()


def dds_env(peer: netns.Host) -> dict:
    """Environment of the node processes: this run's domain, discovery across the subnet, UDP only."""
    env = dict(os.environ, PYTHONUNBUFFERED='1', ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
               ROS_STATIC_PEERS=peer.address, FASTDDS_BUILTIN_TRANSPORTS='UDPv4')
    env.pop('ROS_LOCALHOST_ONLY', None)
    return env


def _count_lines(path: Path) -> int:
    try:
        return len(path.read_text().splitlines())
    except OSError:
        return 0


def run_two_hosts(work: Path, loss: float, tag: str, octet: int) -> dict:
    """One session across the link; returns what was published, recorded and dropped."""
    record_dir, folder, logs = work / 'rec', work / 'session', work / 'logs'
    logs.mkdir(parents=True)
    n_truth = len(expected_session(SESSION['strokes'], SESSION['seed'])[1])
    nodes: Dict[str, NsNode] = {}
    result: dict = {'codes': {}, 'loss': loss}
    started = time.monotonic()
    with netns.TwoHosts(tag=tag, subnet_octet=octet) as net:
        result['link'] = f'{net.sensor.address} ({net.sensor.netns}) <-> {net.analysis.address} ({net.analysis.netns})'
        if loss:
            for host in (net.sensor, net.analysis):
                host.add_random_drop(loss)
                host.add_accounting()
        analysis_env, sensor_env = dds_env(net.sensor), dds_env(net.analysis)
        try:
            nodes['shock_report'] = NsNode(net.analysis, 'shock_report',
                                           {'record_dir': str(record_dir), 'output_dir': str(folder), 'plots': False},
                                           analysis_env, logs)
            nodes['impact_predictor'] = NsNode(net.analysis, 'impact_predictor', {}, analysis_env, logs)
            nodes['accel_stream'] = NsNode(
                net.sensor, 'accel_stream',
                dict(SESSION, rate_factor=RATE_FACTOR, wait_for_subscribers=2, wait_timeout_s=STARTUP_TIMEOUT_S,
                     linger_s=30.0),
                sensor_env, logs, info=True)
            result['codes']['accel_stream'] = nodes['accel_stream'].proc.wait(timeout=STARTUP_TIMEOUT_S + 60)
            result['stream_s'] = time.monotonic() - started
            # every stroke reported (the report node appends events.jsonl per report), then a grace
            # period in which a duplicate would show up
            deadline = time.monotonic() + 60.0
            while _count_lines(folder / 'events.jsonl') < n_truth and time.monotonic() < deadline:
                time.sleep(0.2)
            time.sleep(2.0)
            result['codes']['impact_predictor'] = nodes['impact_predictor'].stop()
            time.sleep(0.5)
            result['codes']['shock_report'] = nodes['shock_report'].stop()
            result['stderr'] = {name: node.stderr() for name, node in nodes.items()}
            if loss:
                result['counters'] = {'sensor': net.sensor.input_counters(),
                                      'analysis': net.analysis.input_counters()}
            result['udp'] = {name: {k: v for k, v in host.udp_counters().items()
                                    if k in ('InDatagrams', 'RcvbufErrors', 'InErrors')}
                             for name, host in (('sensor', net.sensor), ('analysis', net.analysis))}
        finally:
            for node in nodes.values():
                node.close()
    result['wall_s'] = time.monotonic() - started
    result['folder_events'] = _count_lines(folder / 'events.jsonl')
    digests = collections.defaultdict(collections.Counter)
    topic_key = {SENSOR_TOPICS[s]: s for s in SENSORS}
    topic_key[TRUTH_TOPIC] = 'truth'
    events = []
    with read_segments(record_dir) as rec:
        result['record_warnings'] = list(rec.warnings)
        for topic, _, _, raw in rec.iter_raw(list(topic_key) + [EVENTS_TOPIC]):
            if topic == EVENTS_TOPIC:
                events.append(json.loads(encodings.decode_string(raw)))
            else:
                digests[topic_key[topic]][digest(raw)] += 1
    result['received'] = dict(digests)
    result['events'] = events
    return result


@pytest.fixture(scope='module')
def sessions(two_host_support, tmp_path_factory):
    """Both sessions (clean link, lossy link) at once, each on its own pair of namespaces.

    They run concurrently because most of a session is the impact_predictor's start-up;
    the pairs have no link to each other or to the host, so sharing the domain id is safe.
    """
    expected_session(SESSION['strokes'], SESSION['seed'])  # computed once, before the nodes compete for CPU
    base = tmp_path_factory.mktemp('two_hosts')
    pid = os.getpid()
    plans = {'clean': (0.0, f'{pid}c', pid % 125 * 2), 'lossy': (LOSS, f'{pid}l', pid % 125 * 2 + 1)}
    with concurrent.futures.ThreadPoolExecutor(max_workers=len(plans)) as pool:
        futures = {name: pool.submit(run_two_hosts, base / name, loss, tag, octet)
                   for name, (loss, tag, octet) in plans.items()}
        return {name: future.result() for name, future in futures.items()}


def published_line(stderr: str) -> Optional[str]:
    for line in stderr.splitlines():
        if 'source exhausted' in line:
            return line
    return None


def check_session(result: dict) -> Dict[str, int]:
    """Nothing lost, nothing duplicated, one event per stroke; returns per-key block counts."""
    expected, truth = expected_session(SESSION['strokes'], SESSION['seed'])
    for name, code in result['codes'].items():
        assert code == 0, f'{name} exited {code}: {result["stderr"].get(name, "")[-2000:]}'
    line = published_line(result['stderr']['accel_stream'])
    assert line is not None, f'accel_stream said nothing about its end: {result["stderr"]["accel_stream"][-2000:]}'
    assert 'not acknowledged' not in line, line
    counts = {}
    for key, want in expected.items():
        got = result['received'].get(key, collections.Counter())
        missing = sum((want - got).values())
        extra = sum((got - want).values())
        assert missing == 0 and extra == 0, (
            f'{key}: published {sum(want.values())}, recorded {sum(got.values())} '
            f'({missing} missing, {extra} duplicated or foreign)')
        counts[key] = sum(got.values())
    events = result['events']
    for record in truth:
        hits = [e for e in events if abs(e['onset_ns'] - record['impact_time_ns']) <= MATCH_TOLERANCE_S * 1e9]
        assert len(hits) == 1, f"stroke {record['stroke_index']}: {len(hits)} events"
    assert len(events) == len(truth), f'{len(events)} events for {len(truth)} strokes'
    assert result['folder_events'] == len(events), 'session folder and recording disagree'
    assert not result['record_warnings'], result['record_warnings']
    return counts


def summary(result: dict, counts: Dict[str, int]) -> str:
    flags = sorted({flag for e in result['events'] for flag in e.get('flags', [])})
    text = (f"blocks published=recorded {counts}; events {len(result['events'])}; flags {flags or 'none'}; "
            f"stream {result['stream_s']:.1f} s, wall {result['wall_s']:.1f} s")
    with_truth = sum(1 for e in result['events'] if e.get('truth'))
    text += f"; events with truth attached {with_truth}/{len(result['events'])}"
    if 'counters' in result:
        text += f"; iptables INPUT {result['counters']}"
    text += f"; UDP {result['udp']}"
    return text


def test_session_across_two_hosts(sessions, capsys):
    result = sessions['clean']
    counts = check_session(result)
    with capsys.disabled():
        print(f'\n[two hosts, clean link] {summary(result, counts)}')


def test_session_across_two_hosts_with_packet_loss(sessions, capsys):
    result = sessions['lossy']
    counts = check_session(result)
    dropped = sum(c['dropped'] for c in result['counters'].values())
    seen = sum(c['seen'] for c in result['counters'].values())
    with capsys.disabled():
        print(f'\n[two hosts, {LOSS:.0%} loss] {summary(result, counts)}')
    assert result['counters']['analysis']['dropped'] > 0, result['counters']  # the data direction lost packets
    assert dropped > 0.3 * LOSS * seen, result['counters']  # and about at the configured rate


@pytest.mark.parametrize('name', ['clean', 'lossy'])
def test_events_carry_their_truth(sessions, name):
    """The predictor holds an impact up to truth_wait_s (2 s) for its truth record, a lone
    message on its writer: a lost datagram of it is repaired at the writer's next heartbeat,
    100 ms with accel_stream's Fast DDS profile (Fast DDS's default, 3 s, outlasts the hold;
    docs/two_hosts.md, finding 3)."""
    _, truth = expected_session(SESSION['strokes'], SESSION['seed'])
    attached = sorted((e.get('truth') or {}).get('stroke_index', -1) for e in sessions[name]['events'])
    assert attached == [r['stroke_index'] for r in truth], f'truth attached by the predictor: {attached}'
