"""The test run's ROS_DOMAIN_IDs: distinct between xdist workers, fresh for every test."""
import itertools
import os

import pytest

from domains import MAX_DOMAIN, SPARE_WORKERS, worker_domains, xdist_worker


@pytest.mark.parametrize('workers', [1, 2, 3, 4, 7, 8])
def test_workers_never_share_a_domain_and_tests_follow_on_fresh_ones(workers):
    """Also the replacements xdist starts for crashed workers (ids from ``workers`` on)."""
    for base in range(0, 100, 7):
        # 700 tests per worker: past several wraps of the domain range
        seqs = [list(itertools.islice(worker_domains(base, k, workers), 700))
                for k in range(workers + SPARE_WORKERS)]
        for k, seq in enumerate(seqs):
            assert all(1 <= d <= MAX_DOMAIN for d in seq)
            assert all(a != b for a, b in zip(seq, seq[1:])), (base, k)
            for other in seqs[k + 1:]:
                assert not set(seq) & set(other), (base, workers, k)


def test_worker_index_checked():
    assert next(worker_domains(0, 2 + SPARE_WORKERS - 1, 2)) >= 1
    with pytest.raises(ValueError):
        worker_domains(0, 2 + SPARE_WORKERS, 2)


def test_this_test_runs_on_its_own_domain(ros_domain):
    assert os.environ['ROS_DOMAIN_ID'] == str(ros_domain)
    worker, workers = xdist_worker()
    base = int(os.environ['RACKET_IMPACT_TEST_DOMAIN'])
    assert (ros_domain - 1 - base - worker) % (workers + SPARE_WORKERS) == 0
