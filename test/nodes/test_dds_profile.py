"""accel_stream's Fast DDS writer profile: set only when the user has none, and effective.

The stream's flow control at rate_factor 0 waits until every sample is
acknowledged; with Fast DDS's default 3 s heartbeat a lone sample (the truth
record of a stroke, the tail of a burst) waited that long for its
acknowledgement. Checked here with two real processes: a subscriber, and a
publisher that sends single samples and waits for each one's acknowledgement.
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from racket_impact_ros.nodes.dds_profile import PROFILE_VARIABLES, use_stream_writer_profile

#: Longest wait (s) for one sample's acknowledgement: well under Fast DDS's default 3 s heartbeat period.
ACK_BOUND_S = 1.0

#: The profile and the heartbeat are Fast DDS's (the RMW of the pinned rclpy wheels).
pytestmark = pytest.mark.skipif(os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') != 'rmw_fastrtps_cpp',
                                reason='Fast DDS profile: another RMW implementation is selected')

SUBSCRIBER = '''
import rclpy, sys
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('ack_probe_subscriber')
node.create_subscription(String, 'ack_probe', lambda m: None, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
print('ready', flush=True)
while rclpy.ok():
    rclpy.spin_once(node, timeout_sec=0.1)
'''

PUBLISHER = '''
import rclpy, time
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('ack_probe_publisher')
pub = node.create_publisher(String, 'ack_probe', QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
deadline = time.monotonic() + 30.0
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(0.5)
acked = []
for i in range({count}):
    pub.publish(String(data=str(i)))
    acked.append(pub.wait_for_all_acked(Duration(seconds={bound})))
print(' '.join(str(a) for a in acked), flush=True)
'''


def _clean_environ() -> dict:
    env = dict(os.environ)
    for name in PROFILE_VARIABLES:
        env.pop(name, None)
    return env


def test_profile_set_only_when_the_user_has_none():
    env = {}
    path = use_stream_writer_profile(env)
    assert path is not None and path.is_file() and env[PROFILE_VARIABLES[0]] == str(path)
    for name in PROFILE_VARIABLES:
        own = {name: '/somewhere/own_profiles.xml'}
        assert use_stream_writer_profile(own) is None and own == {name: '/somewhere/own_profiles.xml'}


def test_profile_is_a_default_publisher_profile_with_a_short_heartbeat():
    root = ET.parse(use_stream_writer_profile({})).getroot()
    ns = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
    (writer,) = root.findall('f:publisher', ns)
    assert writer.get('is_default_profile') == 'true'
    period = writer.find('f:times/f:heartbeatPeriod', ns)
    seconds = int(period.find('f:sec', ns).text) + int(period.find('f:nanosec', ns).text) * 1e-9
    assert 0.0 < seconds <= ACK_BOUND_S / 5


def _acks(publisher_env: dict, count: int) -> list:
    subscriber = subprocess.Popen([sys.executable, '-c', SUBSCRIBER], env=_clean_environ(), stdout=subprocess.PIPE,
                                  stdin=subprocess.DEVNULL, text=True)
    try:
        assert subscriber.stdout.readline().strip() == 'ready'
        out = subprocess.run([sys.executable, '-c', PUBLISHER.format(count=count, bound=ACK_BOUND_S)],
                             env=publisher_env, capture_output=True, text=True, timeout=90)
        assert out.returncode == 0, out.stderr
        return out.stdout.split()
    finally:
        subscriber.terminate()
        subscriber.wait(10)


@pytest.mark.parametrize('profile', [True, False], ids=['stream_profile', 'fast_dds_default'])
def test_single_samples_are_acknowledged_promptly_with_the_profile(profile):
    """With the profile every lone sample is acknowledged within ACK_BOUND_S; without it (the
    control: the same probe, Fast DDS defaults) at least one of them is not."""
    env = _clean_environ()
    if profile:
        use_stream_writer_profile(env)
    acked = _acks(env, count=3)
    assert len(acked) == 3
    if profile:
        assert acked == ['True'] * 3
    else:
        assert 'False' in acked


def test_the_test_process_feeds_use_the_profile():
    """test/conftest.py gives this process's publishers (the tests' sensor feeds) the profile;
    a profile file of the user's own, set before the run, is kept instead."""
    files = [os.environ.get(name) for name in PROFILE_VARIABLES if os.environ.get(name)]
    assert files, 'no Fast DDS profile file set for the test process'
