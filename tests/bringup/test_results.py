"""results.jsonl read back, resumed and merged: broken lines are reported and never lost."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from amslam_bringup.results import (
    BROKEN,
    ResultsError,
    append_row,
    check_same_run,
    comparable,
    done_indices,
    merge_results,
    read_results,
    set_aside_broken,
)


def row(index: int, split: str = 'valid_unseen', seed: int = 0, **extra: object) -> dict:
    base = {'split': split, 'index': index, 'seed': seed, 'variant': 'oracle-random-explore',
            'parameters': {'execution_node': {'subgoal_source': 'oracle'}}, 'success': True,
            'wall_time_s': 1.0 + index}
    return {**base, **extra}


def write(path: Path, lines: list[str]) -> Path:
    path.write_text(''.join(line + '\n' for line in lines))
    return path


def test_rows_come_back_and_broken_lines_are_named(tmp_path: Path) -> None:
    path = write(tmp_path / 'results.jsonl', [json.dumps(row(0)), '{"split": "valid_un',
                                              '', '[1, 2]', json.dumps({'index': 3}),
                                              json.dumps(row(4))])
    results = read_results(path)
    assert [r['index'] for r in results.rows] == [0, 4]
    assert [b.number for b in results.broken] == [2, 4, 5]
    assert 'not a JSON object' in results.broken[1].reason
    assert 'no split, seed' in results.broken[2].reason
    assert f'{path}:2:' in results.describe_broken()


def test_an_absent_file_has_no_rows(tmp_path: Path) -> None:
    results = read_results(tmp_path / 'nothing.jsonl')
    assert results.rows == [] and results.broken == []


def test_resume_moves_broken_lines_aside_as_they_were(tmp_path: Path) -> None:
    cut = '{"split": "valid_unseen", "index": 1, "se'
    path = tmp_path / 'results.jsonl'
    path.write_text(json.dumps(row(0)) + '\n' + cut)        # a run killed while writing
    results = read_results(path)
    moved = set_aside_broken(results)
    assert moved == tmp_path / BROKEN and moved.read_text() == cut + '\n'
    assert path.read_text() == json.dumps(row(0)) + '\n'
    append_row(path, row(1))                                  # the episode runs again
    again = read_results(path)
    assert [r['index'] for r in again.rows] == [0, 1] and not again.broken
    assert set_aside_broken(again) is None


def test_done_indices_are_those_of_this_split_and_seed() -> None:
    rows = [row(0), row(1, seed=1), row(2, split='train'), row(3)]
    assert done_indices(rows, 'valid_unseen', 0) == {0, 3}


def test_results_of_another_variant_are_refused() -> None:
    check_same_run([row(0)], 'oracle-random-explore', 'oracle')
    with pytest.raises(ResultsError, match='variant gt-nav'):
        check_same_run([row(0, variant='gt-nav')], 'oracle-random-explore', 'oracle')
    with pytest.raises(ResultsError, match='subgoals oracle, not'):
        check_same_run([row(0)], 'oracle-random-explore', 'parser')


def test_merge_orders_keeps_one_of_equal_duplicates_and_ignores_timing(tmp_path: Path) -> None:
    a = write(tmp_path / 'a.jsonl', [json.dumps(row(4)), json.dumps(row(0))])
    b = write(tmp_path / 'b.jsonl', [json.dumps(row(2)), json.dumps(row(0, wall_time_s=9.0,
                                                                            worker=1))])
    merged = merge_results([read_results(a), read_results(b)])
    assert [r['index'] for r in merged] == [0, 2, 4]
    assert comparable(row(0)) == comparable(row(0, wall_time_s=5.0, worker=3))


def test_merge_refuses_conflicts_broken_lines_and_mixed_variants(tmp_path: Path) -> None:
    a = write(tmp_path / 'a.jsonl', [json.dumps(row(0))])
    b = write(tmp_path / 'b.jsonl', [json.dumps(row(0, success=False))])
    with pytest.raises(ResultsError, match='different results'):
        merge_results([read_results(a), read_results(b)])
    c = write(tmp_path / 'c.jsonl', [json.dumps(row(1)), 'oops'])
    with pytest.raises(ResultsError, match=r'c\.jsonl:2'):
        merge_results([read_results(a), read_results(c)])
    d = write(tmp_path / 'd.jsonl', [json.dumps(row(1, variant='gt-nav'))])
    with pytest.raises(ResultsError, match='different variants'):
        merge_results([read_results(a), read_results(d)])
