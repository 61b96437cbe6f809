"""Which task indices ``orchestrate.py eval`` runs: start, stride, resume."""

from __future__ import annotations

import pytest

from amslam_bringup.episodes import eval_indices


def test_consecutive_by_default_and_strided_on_request() -> None:
    assert eval_indices(0, 4, 1, set()) == [0, 1, 2, 3]
    assert eval_indices(3, 4, 8, set()) == [3, 11, 19, 27]


def test_resume_skips_what_is_done() -> None:
    assert eval_indices(0, 5, 2, {2, 6, 7}) == [0, 4, 8]


@pytest.mark.parametrize('start, episodes, stride', [(0, 0, 1), (0, 3, 0), (-1, 3, 1)])
def test_bad_ranges_are_refused(start: int, episodes: int, stride: int) -> None:
    with pytest.raises(ValueError, match='at least'):
        eval_indices(start, episodes, stride, set())
