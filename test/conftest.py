"""Test-wide settings: DDS traffic isolated per test, localhost only.

Every test gets a ROS_DOMAIN_ID of its own (a random base per run, then one
more per test), so parallel runs do not hear each other and a node left
behind by a failed test cannot talk to the nodes of the next one.  Under
pytest-xdist (``make test`` runs two workers) the workers share the run's base
(the controller puts it in the environment they inherit) and take interleaved
domains (``domains.worker_domains``), so two tests running at once never share one.

The test process's own publishers (the fault and replay feeds that stand in
for sensor drivers) use accel_stream's Fast DDS writer profile
(``racket_impact_ros.nodes.dds_profile``, a 100 ms heartbeat) unless the user
set a profile file: with Fast DDS's default 3 s heartbeat period a sample lost
in transport on a loaded machine is re-sent up to 3 s later, and the node
under test sees that sensor stall past the tests' lag tolerances. The nodes
the tests start inherit it: accel_stream sets the same file itself, and the
other nodes' writers then also recover a lost sample within about 100 ms.
"""
import os
import random

import pytest

from domains import worker_domains, xdist_worker
from racket_impact_ros.nodes.dds_profile import use_stream_writer_profile

os.environ.setdefault('RACKET_IMPACT_TEST_DOMAIN', str(random.SystemRandom().randint(0, 99)))
_BASE = int(os.environ['RACKET_IMPACT_TEST_DOMAIN'])
_DOMAINS = worker_domains(_BASE, *xdist_worker())


def pytest_configure(config):
    """Localhost discovery and a first domain for anything run at collection time."""
    os.environ['ROS_DOMAIN_ID'] = str(_BASE + 1)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.pop('ROS_LOCALHOST_ONLY', None)
    os.environ.pop('ROS_STATIC_PEERS', None)
    os.environ.setdefault('MPLBACKEND', 'Agg')
    use_stream_writer_profile(os.environ)


@pytest.fixture(autouse=True)
def ros_domain(monkeypatch):
    """This test's own ROS_DOMAIN_ID (int, 1..200), inherited by the nodes it starts."""
    domain = next(_DOMAINS)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    return domain


@pytest.fixture(scope='module')
def module_domain():
    """A ROS_DOMAIN_ID of its own (int) for the nodes a module-scoped fixture keeps running
    across the module's tests. Without it such a fixture starts before the per-test domain is
    set, on the run's first domain, which a test on another worker may be using."""
    domain = next(_DOMAINS)
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv('ROS_DOMAIN_ID', str(domain))
        yield domain
