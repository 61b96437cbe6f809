"""Each evaluation worker on its own CPUs: the shares, and that a worker's child inherits them."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from amslam_bringup.workers import _child_setup, worker_cpus


def test_two_workers_on_two_cpus_get_one_each() -> None:
    assert worker_cpus(2, {0, 1}) == (frozenset({0}), frozenset({1}))


def test_shares_are_disjoint_and_follow_the_available_cpus() -> None:
    shares = worker_cpus(2, {2, 3, 5, 7, 8})
    assert shares == (frozenset({2, 3}), frozenset({5, 7}))
    assert worker_cpus(3, {0, 1, 2, 3, 4, 5}) == (frozenset({0, 1}), frozenset({2, 3}),
                                                  frozenset({4, 5}))


@pytest.mark.parametrize(('workers', 'cpus', 'pin'), [(1, {0, 1}, 'auto'), (3, {0, 1}, 'auto'),
                                                      (2, {0, 1}, 'off')])
def test_no_pinning_for_one_worker_more_workers_than_cpus_or_off(
        workers: int, cpus: set[int], pin: str) -> None:
    assert worker_cpus(workers, cpus, pin) == (None,) * workers


def test_bad_choice_is_refused() -> None:
    with pytest.raises(ValueError, match='auto'):
        worker_cpus(2, {0, 1}, 'always')


def test_the_child_runs_on_its_share() -> None:
    cpu = min(os.sched_getaffinity(0))
    out = subprocess.run([sys.executable, '-c',
                          'import os; print(sorted(os.sched_getaffinity(0)))'],
                         preexec_fn=_child_setup(frozenset({cpu})), capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == f'[{cpu}]'
