"""One short episode through the real graph: ``orchestrate.py episode`` as a subprocess.

gt-nav (expert navigation, oracle interaction) on valid_unseen 1, a look_at_obj_in_light task
the expert solves in 29 steps: the whole graph starts, the episode runs through every node's
services and topics, and the JSON result and the recording are checked.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.support.processes import REPO

pytestmark = pytest.mark.graph

SPLIT, INDEX, VARIANT = 'valid_unseen', 1, 'gt-nav'
TIME_LIMIT_S = 120


@pytest.fixture(scope='module')
def episode(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, float, str]:
    out = tmp_path_factory.mktemp('episode')
    started = time.monotonic()
    done = subprocess.run(
        [sys.executable, str(REPO / 'orchestrate.py'), 'episode', '--split', SPLIT,
         '--index', str(INDEX), '--variant', VARIANT, '--json', str(out / 'result.json'),
         '--record-dir', str(out / 'record'), '--run-root', str(out / 'runs'),
         '--domain-id', os.environ['ROS_DOMAIN_ID']],
        capture_output=True, text=True, cwd=REPO, timeout=TIME_LIMIT_S)
    wall = time.monotonic() - started
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads((out / 'result.json').read_text()), out, wall, done.stdout


def test_the_expert_navigated_episode_succeeds(episode) -> None:
    result, _, wall, stdout = episode
    assert (result['split'], result['index'], result['variant']) == (SPLIT, INDEX, VARIANT)
    assert result['success'] is True, result['execution']['log']
    assert result['goal_conditions_met'] == result['goal_conditions_total'] >= 1
    assert 0 < result['steps'] <= 2 * result['expert_steps'] and result['failures'] == 0
    assert result['execution']['stop_reason'] == 'done'
    assert result['execution']['subgoals_completed'] == result['execution']['subgoals_total']
    assert len(result['execution']['log']) == result['execution']['subgoals_total']
    assert result['exploration']['steps'] == 0          # gt-nav explores nothing
    assert 'SUCCESS' in stdout and f'[{VARIANT}]' in stdout
    assert wall < 60, f'the episode took {wall:.0f} s'


def test_the_result_names_its_oracle_parts(episode) -> None:
    result = episode[0]
    parts = result['parts']
    assert parts['navigation'].startswith('oracle') and parts['interaction'].startswith('oracle')
    assert parts['subgoals'].startswith('oracle') and parts['perception'].startswith('oracle')
    assert result['parameters']['execution_node']['navigation'] == 'expert'
    assert result['parameters']['sim_node']['publish_ground_truth'] is True
    navigations = result['execution']['subgoals_total'] // 2
    assert len(result['waypoints']) == navigations
    assert all(w['source'] == 'expert' and 'ORACLE' in w['reason'] for w in result['waypoints'])


def test_the_recording_has_every_frame_and_a_map_picture(episode) -> None:
    import cv2

    result, out, _, _ = episode
    record = out / 'record'
    index = [json.loads(line) for line in (record / 'frames' / 'index.jsonl').read_text()
             .splitlines()]
    assert len(index) == result['steps'] + 1                # the reset frame and every step
    assert [f['step'] for f in index] == list(range(result['steps'] + 1))
    assert all((record / 'frames' / f['file']).is_file() for f in index)
    trajectory = json.loads((record / 'trajectory.json').read_text())
    assert trajectory[0] == [18, 18, 0] and len(trajectory) == len(index)
    picture = cv2.imread(str(record / 'map.png'))
    assert picture is not None and picture.shape[0] >= 37 * 16 and picture.shape[1] > 37 * 16
