"""orchestrate.py eval --workers 2 through real graphs: one node killed, one hung on purpose.

gt-nav (short episodes, so that a loaded host stays far inside the limit) on valid_unseen 0..5,
two workers, a 90 s episode limit. As soon as worker 0 has a result the test kills its
exploration_node (SIGKILL); as soon as worker 1 has one it freezes its exploration_node
(SIGSTOP), so that worker 1's next exploration (policy none: an immediate answer from a live
node) never answers. The
run must still end with all six results: the episode that lost the node recorded with the
node's name and log lines, the hung one as a timeout, both nodes started again (two records
each in summary.json's resources), and no process left. Then --resume over a results file with
a line cut short moves that line aside and runs nothing else.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import pytest

from tests.bringup.eval_support import domain, finish, orchestrate, rows
from tests.support.processes import alive, stop, wait_until

pytestmark = pytest.mark.graph

EPISODES = 6
SELECTION = ('--split', 'valid_unseen', '--episodes', str(EPISODES),
             '--variant', 'gt-nav')


def _node_pid(out: Path, worker: int, node: str) -> int:
    status = json.loads((out / 'status.json').read_text())
    return int(status['workers'][str(worker)]['node_pids'][node])


@pytest.fixture(scope='module')
def damaged_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[int]]:
    tmp = tmp_path_factory.mktemp('eval_workers')
    out, log = tmp / 'out', tmp / 'eval.log'
    process = orchestrate('eval', *SELECTION, '--workers', '2', '--episode-limit', '90',
                          '--out', out, '--run-root', tmp / 'runs', '--domain-id', domain(0),
                          log=log)
    hurt: dict[int, int] = {}
    frozen: list[int] = []
    try:
        def act() -> bool:
            done = {row['worker'] for row in rows(out)}
            if 0 in done and 0 not in hurt:
                hurt[0] = _node_pid(out, 0, 'exploration_node')
                os.kill(hurt[0], signal.SIGKILL)
            if 1 in done and 1 not in hurt:
                hurt[1] = _node_pid(out, 1, 'exploration_node')
                os.kill(hurt[1], signal.SIGSTOP)
                frozen.append(hurt[1])
            return len(hurt) == 2 or process.poll() is not None

        assert wait_until(act, 600, interval_s=0.05), log.read_text()[-3000:]
        finish(process, log)
    finally:
        for pid in frozen:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        stop(process)
    return out, [hurt[0], hurt[1]]


def test_every_episode_has_a_result(damaged_run) -> None:
    out, _ = damaged_run
    assert sorted(row['index'] for row in rows(out)) == list(range(EPISODES))
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['episodes'] == EPISODES and summary['runs'][-1]['workers'] == 2


def test_the_killed_node_is_named_with_its_log_and_started_again(damaged_run) -> None:
    out, (killed, _) = damaged_run
    died = [row for row in rows(out) if row.get('error', {}).get('kind') == 'node_died']
    assert len(died) == 1 and died[0]['worker'] == 0
    error = died[0]['error']
    assert error['node'] == 'exploration_node' and 'signal 9' in error['reason']
    assert error['log'] and error['log'][0].startswith('$ ')
    assert died[0]['success'] is False
    _assert_started_again(out, died[0], killed)


def test_the_hung_node_times_out_and_is_started_again(damaged_run) -> None:
    out, (_, frozen) = damaged_run
    hung = [row for row in rows(out) if row.get('error', {}).get('kind') == 'timeout']
    assert len(hung) == 1 and hung[0]['worker'] == 1
    assert hung[0]['error']['node'] == 'exploration_node'
    assert 'limit of 90 s' in hung[0]['error']['reason']
    assert 'exploration' in hung[0]['error']['reason']
    _assert_started_again(out, hung[0], frozen)


def _assert_started_again(out: Path, failed: dict, pid: int) -> None:
    """The node's first process is ``pid``; it was started again if its worker ran another
    episode after the failed one (a node is restarted for the next episode)."""
    worker = failed['worker']
    records = json.loads((out / 'summary.json').read_text())['resources'][f'w{worker}']
    runs = records['exploration_node']
    assert runs[0]['pid'] == pid
    order = [(row['worker'], row['index']) for row in rows(out)]
    later = order[order.index((worker, failed['index'])) + 1:]
    assert len(runs) == (2 if any(w == worker for w, _ in later) else 1), runs


def test_figures_of_every_node_and_nothing_left_behind(damaged_run) -> None:
    out, _ = damaged_run
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['processes_left'] == []
    for worker in ('w0', 'w1'):
        nodes = summary['resources'][worker]
        assert set(nodes) == {'sim_node', 'mapping_node', 'planner_node', 'exploration_node',
                              'execution_node'}
        for runs in nodes.values():
            assert runs[-1]['end']['rss_kb'] > 0 and runs[-1]['end']['fds'] > 0
    assert summary['errors'] == {'node_died': 1, 'timeout': 1}


def test_resume_sets_a_cut_line_aside_and_runs_nothing_done(damaged_run, tmp_path) -> None:
    out, _ = damaged_run
    before = (out / 'results.jsonl').read_text()
    with (out / 'results.jsonl').open('a') as stream:
        stream.write('{"split": "valid_unseen", "index": 3, "se')  # a crash mid-line
    log = tmp_path / 'resume.log'
    process = orchestrate('eval', *SELECTION, '--workers', '2', '--resume', '--out', out,
                          '--run-root', tmp_path / 'runs', log=log)
    finish(process, log, timeout_s=120)
    assert (out / 'results.jsonl').read_text() == before
    assert (out / 'results.broken.jsonl').read_text().startswith('{"split": "valid_unseen"')
    assert '0 episodes to run' in log.read_text()
    assert not (tmp_path / 'runs').exists()          # no graph was started
