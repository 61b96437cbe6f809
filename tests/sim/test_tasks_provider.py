"""The procedural task provider: splits, sizes, index layout, determinism, task validity."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
import time
from dataclasses import asdict

import pytest

from amslam_common.vocabulary import TASK_TYPES
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.benchmark.goals import goal_conditions
from amslam_sim.benchmark.registry import TaskIndexError, UnknownBenchmarkSplitError
from amslam_sim.scenes.splits import ROOM_TYPES, SPLITS
from amslam_sim.tasks.provider import TASKS_PER_SCENE, ProceduralTasks, scene_of, size

SPLIT_NAMES = ('train', 'valid_seen', 'valid_unseen', 'test_unseen')

pytestmark = pytest.mark.slow


def digest(task) -> str:  # type: ignore[no-untyped-def]
    return hashlib.sha256(json.dumps(asdict(task), sort_keys=True).encode()).hexdigest()


def test_the_four_splits_are_registered_with_their_sizes() -> None:
    assert set(SPLIT_NAMES) <= set(benchmark.all_splits())
    for split in SPLIT_NAMES:
        provider = benchmark.provider_for(split)
        assert provider.size(split) == SPLITS[split] * TASKS_PER_SCENE[split] == size(split)
    assert size('train') == 864 and size('valid_seen') == 108
    assert size('valid_unseen') == 100 and size('test_unseen') == 200


def test_unknown_split_and_index_out_of_range_fail_loudly() -> None:
    with pytest.raises(UnknownBenchmarkSplitError, match='known'):
        benchmark.episode('nope', 0)
    with pytest.raises(TaskIndexError, match='out of range'):
        benchmark.episode('valid_unseen', 100)
    with pytest.raises(TaskIndexError):
        benchmark.episode('valid_unseen', -1)


@pytest.mark.parametrize('split', SPLIT_NAMES)
def test_index_layout_is_a_bijection_cycling_room_types(split: str) -> None:
    n = SPLITS[split]
    seen = {scene_of(split, i) for i in range(size(split))}
    assert seen == {(s, k) for s in range(n) for k in range(TASKS_PER_SCENE[split])}
    per_type = n // len(ROOM_TYPES)
    rooms = [scene_of(split, i)[0] // per_type for i in range(8)]
    assert rooms == [0, 1, 2, 3, 0, 1, 2, 3]


@pytest.fixture(scope='module')
def unseen_tasks() -> list:
    return [benchmark.episode(s, i, 0) for s in ('valid_unseen', 'test_unseen')
            for i in range(28)]


def test_tasks_are_valid(unseen_tasks) -> None:
    for ep in unseen_tasks:
        t = ep.task
        assert t.task_type in TASK_TYPES
        assert len(t.instructions) == len(t.subgoals) > 0 and t.goal_text
        assert t.expert_steps == len(t.expert_actions) > 0
        assert [sg.index for sg in t.subgoals] == list(range(len(t.subgoals)))
        assert all(sg.instruction == text for sg, text in zip(t.subgoals, t.instructions,
                                                              strict=True))
        met, total = goal_conditions(t.task_type, t.pddl, ep.scene, None, visible=set())
        assert met == 0 < total, 'no goal condition may hold at the start'
        assert ep.scene.name.startswith(t.split.replace('valid_seen', 'train'))


def test_all_task_types_occur(unseen_tasks) -> None:
    assert {ep.task.task_type for ep in unseen_tasks} == set(TASK_TYPES)
    assert any(ep.task.pddl.object_sliced for ep in unseen_tasks)


def test_episodes_hand_out_fresh_scenes() -> None:
    a = benchmark.episode('valid_unseen', 3, 0)
    oid = next(iter(a.scene.objects))
    a.scene.objects.pop(oid)
    b = benchmark.episode('valid_unseen', 3, 0)
    assert oid in b.scene.objects and a.task == b.task


def test_sampling_is_deterministic_and_seeded() -> None:
    fresh = ProceduralTasks()
    for split, index in (('train', 5), ('valid_seen', 2), ('test_unseen', 9)):
        a = benchmark.episode(split, index, 0).task
        b = fresh.episode(split, index, 0).task
        assert digest(a) == digest(b)
    other = fresh.episode('train', 5, 1).task
    assert other.scene_id != benchmark.episode('train', 5, 0).task.scene_id


def test_sampling_is_deterministic_across_processes() -> None:
    code = ('import hashlib, json; from dataclasses import asdict; '
            'from amslam_sim.benchmark import registry as benchmark; '
            't = benchmark.episode("valid_seen", 7, 3).task; '
            'print(hashlib.sha256(json.dumps(asdict(t), sort_keys=True).encode()).hexdigest())')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         check=True, timeout=120)
    assert out.stdout.strip() == digest(benchmark.episode('valid_seen', 7, 3).task)


def test_episodes_are_quick_and_cached() -> None:
    t0 = time.monotonic()
    benchmark.episode('test_unseen', 150, 0)
    first = time.monotonic() - t0
    t0 = time.monotonic()
    benchmark.episode('test_unseen', 150, 0)
    cached = time.monotonic() - t0
    assert first < 5.0 and cached < 0.1, (first, cached)


def test_expert_solved_the_sampled_candidates() -> None:
    provider = benchmark.provider_for('valid_unseen')
    for i in range(10):
        benchmark.episode('valid_unseen', i, 0)
    stats = provider.sampling_stats('valid_unseen')
    assert stats['candidates'] >= stats['tasks_generated'] >= 10
    assert stats['expert_solve_rate'] >= 0.9
