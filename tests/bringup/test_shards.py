"""Which task indices an evaluation runs: start, stride, shards, resume (no graph)."""

from __future__ import annotations

import pytest

from amslam_bringup.evaluation import select_indices
from amslam_bringup.shards import WHOLE, Shard, eval_indices, parse_shard, shard_of


@pytest.mark.parametrize('text, shard', [('0/1', WHOLE), ('3/8', Shard(3, 8)),
                                         (' 7 / 8 ', Shard(7, 8))])
def test_a_shard_is_i_of_n(text: str, shard: Shard) -> None:
    assert parse_shard(text) == shard
    assert str(shard) == f'{shard.index}/{shard.count}'


@pytest.mark.parametrize('text, message', [
    ('8/8', r'must be in 0\.\.7'), ('1/0', 'at least 1'), ('a/b', 'expected i/n'),
    ('1', 'expected i/n'), ('-1/4', 'expected i/n'), ('', 'expected i/n')])
def test_a_bad_shard_says_what_is_expected(text: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        parse_shard(text)


def test_shards_are_disjoint_cover_everything_and_are_spread() -> None:
    indices = eval_indices(3, 20, 7)
    parts = [shard_of(indices, Shard(i, 8)) for i in range(8)]
    assert sorted(i for part in parts for i in part) == indices
    assert all(set(a).isdisjoint(b) for k, a in enumerate(parts) for b in parts[k + 1:])
    assert parts[0] == [3, 59, 115]                  # every 8th, over the whole range
    assert shard_of(indices, WHOLE) == indices


def test_more_shards_than_indices_leaves_some_empty() -> None:
    assert [shard_of([5, 6], Shard(i, 3)) for i in range(3)] == [[5], [6], []]


def test_resume_leaves_out_what_is_done_but_keeps_the_shard() -> None:
    shard = Shard(1, 2)
    assert select_indices(0, 10, 1, shard, set()) == [1, 3, 5, 7, 9]
    # index 0 belongs to the other shard; done ones of this shard drop out, nothing moves in
    assert select_indices(0, 10, 1, shard, {0, 3, 9}) == [1, 5, 7]


def test_consecutive_by_default_and_strided_on_request() -> None:
    assert eval_indices(0, 4, 1) == [0, 1, 2, 3]
    assert eval_indices(3, 4, 8, {11}) == [3, 19, 27]
