"""Expert replay in the replica: success on a fixed sample, the CLI's JSON and progress bar."""

from __future__ import annotations

import json

import pytest

from amslam_sim.alfred import data as alfred_data

pytestmark = [
    pytest.mark.data,
    pytest.mark.skipif(not alfred_data.has_data(),
                       reason='no ALFRED data directory (set AMSLAM_ALFRED_DATA)'),
]


def test_replay_success_on_a_fixed_sample():
    from amslam_sim.alfred.replay import run

    seen = run('alfred_valid_seen', sample=40, quiet=True)
    unseen = run('alfred_dev_unseen', sample=20, quiet=True)
    for summary, floor in ((seen, 0.85), (unseen, 0.8)):
        out = summary.as_dict()
        assert out['replayed'] == len(summary.results) > 0
        assert out['success'] >= floor, out
        assert sum(out['by_reason'].values()) == sum(not r.success for r in summary.results)
        for r in summary.results:
            assert r.success == (r.met == r.total)
            assert r.success or r.reason


def test_replay_cli_prints_json_and_a_progress_bar(capsys):
    from amslam_sim.alfred.replay import main

    assert main(['--split', 'alfred_valid_seen', '--limit', '3']) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert out['replayed'] == 3
    assert {'success', 'by_reason', 'goal_conditions', 'by_task_type'} <= set(out)
    assert 'replay alfred_valid_seen [' in captured.err and '3/3' in captured.err


def test_sample_and_limit_select_deterministically():
    from amslam_sim.alfred.replay import select

    assert select(10, 3, None) == [0, 1, 2]
    assert select(100, None, 4) == [0, 25, 50, 75]
    assert select(5, None, 50) == [0, 1, 2, 3, 4]
    assert select(7, None, None) == list(range(7))
