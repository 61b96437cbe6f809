"""Two shards run as two ordinary processes (as a SLURM array runs its tasks), merged, equal one
unsharded run of the same tasks: the same per-episode results (timing aside).

oracle-random-explore (random exploration, seeded) on valid_unseen 0..3; the unsharded run goes
at the same time as the two shards, so the three graphs share the machine: results must not
depend on load or on which graph ran an episode.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from amslam_bringup.results import comparable
from tests.bringup.eval_support import domain, finish, orchestrate, rows

pytestmark = pytest.mark.graph

SELECTION = ('--split', 'valid_unseen', '--episodes', '4', '--variant', 'oracle-random-explore')


def test_two_shards_merged_equal_one_unsharded_run(tmp_path: Path) -> None:
    runs: dict[str, tuple] = {}
    for name, extra, offset in (('whole', (), 1), ('shard0', ('--shard', '0/2'), 2),
                                ('shard1', ('--shard', '1/2'), 3)):
        out, log = tmp_path / name, tmp_path / f'{name}.log'
        runs[name] = (orchestrate('eval', *SELECTION, *extra, '--out', out, '--run-root',
                                  tmp_path / 'runs', '--domain-id', domain(offset), log=log),
                      out, log)
    for process, _, log in runs.values():
        finish(process, log)
    assert [r['index'] for r in rows(tmp_path / 'shard0')] == [0, 2]
    assert [r['index'] for r in rows(tmp_path / 'shard1')] == [1, 3]

    log = tmp_path / 'merge.log'
    merged = tmp_path / 'merged'
    table = finish(orchestrate('merge', tmp_path / 'shard0', tmp_path / 'shard1', '--out',
                               merged, log=log), log, timeout_s=60)
    whole = sorted(rows(tmp_path / 'whole'), key=lambda r: r['index'])
    assert [comparable(r) for r in rows(merged)] == [comparable(r) for r in whole]
    summary = json.loads((merged / 'summary.json').read_text())
    expected = json.loads((tmp_path / 'whole' / 'summary.json').read_text())
    for key in ('episodes', 'sr', 'gc', 'plw_sr', 'plw_gc', 'coverage', 'by_task_type'):
        assert summary[key] == expected[key], key
    assert summary['merged_from'] == [str(tmp_path / 'shard0'), str(tmp_path / 'shard1')]
    assert 'all ' in table


def test_merge_refuses_a_broken_line_and_writes_nothing(tmp_path: Path) -> None:
    good = {'split': 'valid_unseen', 'index': 0, 'seed': 0, 'variant': 'gt-nav'}
    (tmp_path / 'a').mkdir()
    (tmp_path / 'a' / 'results.jsonl').write_text(json.dumps(good) + '\n{"split"\n')
    log = tmp_path / 'merge.log'
    process = orchestrate('merge', tmp_path / 'a', '--out', tmp_path / 'm', log=log)
    process.communicate(timeout=60)
    assert process.returncode == 2
    assert 'results.jsonl:2' in log.read_text() and not (tmp_path / 'm').exists()
