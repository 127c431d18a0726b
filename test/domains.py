"""ROS_DOMAIN_IDs for the tests of one run, across pytest-xdist workers.

Worker ``k`` of ``n`` hands out the run's domains ``base + k``, ``base + k + n``,
... wrapped into 1..span with span = 200 rounded down to a multiple of ``n``:
every domain of worker k is congruent to base + k + 1 modulo n, so two tests
running at the same time on different workers never share a domain, however
far apart the workers' test counts drift.
"""
from __future__ import annotations

import itertools
import os
from typing import Iterator, Tuple

#: highest domain handed out (Fast DDS' default port mapping stays valid well beyond it)
MAX_DOMAIN = 200


def worker_domains(base: int, worker: int, workers: int) -> Iterator[int]:
    """Endless domains (1..MAX_DOMAIN) for one worker's tests, in order."""
    if not 0 <= worker < workers:
        raise ValueError(f'worker {worker} out of 0..{workers - 1}')
    span = MAX_DOMAIN - MAX_DOMAIN % workers
    return ((base + i) % span + 1 for i in itertools.count(worker, workers))


def xdist_worker() -> Tuple[int, int]:
    """(this process's worker index, worker count) under pytest-xdist; (0, 1) without it."""
    return (int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:]),
            int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1')))
