"""ROS_DOMAIN_IDs for the tests of one run, across pytest-xdist workers.

Worker ``k`` of ``n`` hands out the run's domains ``base + k``, ``base + k + m``,
... wrapped into 1..span with m = n + ``SPARE_WORKERS`` and span = 200 rounded
down to a multiple of m: every domain of worker k is congruent to base + k + 1
modulo m, so two tests running at the same time on different workers never
share a domain, however far apart the workers' test counts drift. The spare
slots are for the workers pytest-xdist starts in place of crashed ones (their
ids go on from n: gw2, gw3 with two workers), so that one crashed worker
costs its test, not every test after it.
"""
from __future__ import annotations

import itertools
import os
from typing import Iterator, Tuple

#: highest domain handed out (Fast DDS' default port mapping stays valid well beyond it)
MAX_DOMAIN = 200
#: worker slots beyond the worker count, for replacements of crashed workers
SPARE_WORKERS = 2


def worker_domains(base: int, worker: int, workers: int) -> Iterator[int]:
    """Endless domains (1..MAX_DOMAIN) for one worker's tests, in order."""
    slots = workers + SPARE_WORKERS
    if not 0 <= worker < slots:
        raise ValueError(f'worker {worker} out of 0..{slots - 1} ({workers} workers and {SPARE_WORKERS} '
                         'replacements)')
    span = MAX_DOMAIN - MAX_DOMAIN % slots
    return ((base + i) % span + 1 for i in itertools.count(worker, slots))


def xdist_worker() -> Tuple[int, int]:
    """(this process's worker index, worker count) under pytest-xdist; (0, 1) without it."""
    return (int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:]),
            int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1')))
