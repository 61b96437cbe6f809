"""One episode in flight per worker, from one queue (no graph)."""

from __future__ import annotations

import pytest

from amslam_bringup.dispatch import Dispatch


def test_free_workers_take_the_next_index_in_order() -> None:
    dispatch = Dispatch([4, 5, 6])
    assert dispatch.next_for(0) == 4 and dispatch.next_for(1) == 5
    dispatch.finished(1, 5)
    assert dispatch.next_for(1) == 6 and dispatch.next_for(2) is None
    dispatch.finished(0, 4)
    assert not dispatch.done
    dispatch.finished(1, 6)
    assert dispatch.done and dispatch.next_for(0) is None


def test_a_busy_worker_gets_nothing_and_a_wrong_report_is_an_error() -> None:
    dispatch = Dispatch([1, 2])
    dispatch.next_for(0)
    with pytest.raises(ValueError, match='still running index 1'):
        dispatch.next_for(0)
    with pytest.raises(ValueError, match='was running 1'):
        dispatch.finished(0, 2)


def test_a_lost_worker_gives_back_its_index_and_cancel_keeps_the_running_ones() -> None:
    dispatch = Dispatch([1, 2, 3])
    dispatch.next_for(0)
    dispatch.next_for(1)
    assert dispatch.lost(0) == 1 and dispatch.lost(0) is None
    assert dispatch.cancel_pending() == [3]
    assert not dispatch.done and dispatch.in_flight == {1: 2}
