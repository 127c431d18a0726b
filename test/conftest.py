"""Test-wide settings: DDS traffic isolated per test, localhost only.

Every test gets a ROS_DOMAIN_ID of its own (a random base per run, then one
more per test), so parallel runs do not hear each other and a node left
behind by a failed test cannot talk to the nodes of the next one.  Under
pytest-xdist (``make test`` runs two workers) the workers share the run's base
(the controller puts it in the environment they inherit) and take interleaved
domains (``domains.worker_domains``), so two tests running at once never share one.
"""
import os
import random

import pytest

from domains import worker_domains, xdist_worker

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


@pytest.fixture(autouse=True)
def ros_domain(monkeypatch):
    """This test's own ROS_DOMAIN_ID (int, 1..200), inherited by the nodes it starts."""
    domain = next(_DOMAINS)
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    return domain
