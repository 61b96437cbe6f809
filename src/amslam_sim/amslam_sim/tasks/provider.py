"""The procedural benchmark's task provider: splits train, valid_seen, valid_unseen, test_unseen.

| split        | scenes | tasks per scene | tasks |
|--------------|--------|-----------------|-------|
| train        | 108    | 8               | 864   |
| valid_seen   | 108    | 1               | 108   |
| valid_unseen | 4      | 25              | 100   |
| test_unseen  | 8      | 25              | 200   |

Task ``index`` of a split lives in scene ``scene_of(split, index)``: consecutive indices cycle
through the four room types, then through the scenes of each type, then through the task slots
of a scene (the first 4 n tasks of a split cover n scenes of every room type). Each task has its
own arrangement of small objects and start pose (the arrangement seed is derived from
(split, index, seed, attempt)). The task type is tried in an order that cycles through the types
the room can hold; a sampled task (:mod:`amslam_sim.tasks.sampling`) exists only when the expert,
run in a copy of the scene from the start state, meets all its goal conditions: otherwise the
next candidate is tried (other types, then a new arrangement). Everything is deterministic in
(split, index, seed) and cached per process.
"""

from __future__ import annotations

import zlib
from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np

from amslam_common.vocabulary import TASK_TYPES
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.benchmark.registry import EpisodeSpec, TaskIndexError, TaskSpec
from amslam_sim.benchmark.subgoals import PlanStep
from amslam_sim.errors import SimError
from amslam_sim.expert.demonstrations import Demonstration, run_plan, sim_config_for_expert
from amslam_sim.scenes import procedural
from amslam_sim.scenes.splits import ROOM_TYPES, SPLITS
from amslam_sim.simulator import Simulator
from amslam_sim.tasks.sampling import TaskDraft, Visibility, sample
from amslam_sim.world.scene import Scene

TASKS_PER_SCENE: dict[str, int] = {'train': 8, 'valid_seen': 1, 'valid_unseen': 25,
                                   'test_unseen': 25}
_SIMPLE, _TWO, _LOOK = ('pick_and_place_simple', 'pick_two_obj_and_place',
                        'look_at_obj_in_light')
_CLEAN, _HEAT, _COOL = ('pick_clean_then_place_in_recep', 'pick_heat_then_place_in_recep',
                        'pick_cool_then_place_in_recep')
_MOVABLE = 'pick_and_place_with_movable_recep'
# The type a task tries first cycles through these per room (heat and cool exist only in
# kitchens, look_at only where there are lamps: the cycles even the split's type shares out to
# heat / cool 10%, clean 15%, the others 17-19%).
ROOM_TYPE_CYCLE: dict[str, tuple[str, ...]] = {
    'kitchen': (_HEAT, _COOL, _HEAT, _COOL, _CLEAN, _MOVABLE, _HEAT, _COOL, _SIMPLE, _HEAT,
                _COOL, _TWO),
    'living_room': (_LOOK, _MOVABLE, _LOOK, _MOVABLE, _SIMPLE, _TWO),
    'bedroom': (_LOOK, _MOVABLE, _LOOK, _MOVABLE, _SIMPLE, _TWO),
    'bathroom': (_CLEAN, _SIMPLE, _CLEAN, _TWO),
}
ROOM_TASK_TYPES: dict[str, tuple[str, ...]] = {
    room: tuple(dict.fromkeys(cycle)) for room, cycle in ROOM_TYPE_CYCLE.items()}
MAX_ARRANGEMENTS = 6
CACHE_SIZE = 512


def size(split: str) -> int:
    return SPLITS[split] * TASKS_PER_SCENE[split]


def scene_of(split: str, index: int) -> tuple[int, int]:
    """(scene index in the split, task slot in that scene) of task ``index``."""
    n = SPLITS[split]
    per_type = n // len(ROOM_TYPES)
    rest = index % n
    room = rest % len(ROOM_TYPES)
    number = (rest // len(ROOM_TYPES)) % per_type
    return room * per_type + number, index // n


def arrangement_seed(split: str, index: int, seed: int, attempt: int) -> int:
    seq = np.random.SeedSequence([zlib.crc32(f'task/{split}'.encode()), index,
                                  seed & 0xFFFFFFFF, (seed >> 32) & 0xFFFFFFFF, attempt])
    return int(seq.generate_state(1, np.uint32)[0])


def type_order(split: str, index: int, room_type: str, rng: np.random.Generator) -> list[str]:
    """Task types to try: the room's cycle at the index first, the others in random order."""
    cycle = ROOM_TYPE_CYCLE[room_type]
    first = cycle[(index // len(ROOM_TYPES)) % len(cycle)]
    rest = [t for t in ROOM_TASK_TYPES[room_type] if t != first]
    return [first, *(rest[k] for k in rng.permutation(len(rest)))]


@dataclass
class Generated:
    """A task with its start scene and the plan the expert followed."""

    scene: Scene
    task: TaskSpec
    plan: list[PlanStep]
    demo: Demonstration
    candidates: int
    arrangement_seed: int


@dataclass
class SamplingStats:
    candidates: int = 0
    solved: int = 0
    tasks: int = 0
    failures: list[str] = field(default_factory=list)
    drafts: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return {'candidates': self.candidates, 'expert_solved': self.solved,
                'expert_solve_rate': self.solved / max(self.candidates, 1),
                'tasks_generated': self.tasks, 'drafts': dict(sorted(self.drafts.items())),
                'expert_failures': self.failures[:10]}


def apply_changes(scene: Scene, draft: TaskDraft) -> Scene:
    out = scene.copy()
    for oid, states in draft.scene_changes.items():
        for name, value in states.items():
            setattr(out.get(oid), name, value)
    out.touch()
    return out


def try_draft(scene: Scene, draft: TaskDraft, task: TaskSpec) -> Demonstration:
    """Run the expert on a draft in a fresh simulator over a copy of the scene."""
    sim = Simulator(sim_config_for_expert())
    sim.reset_scene(scene, task.split, task.index, task.seed)
    return run_plan(sim, draft.plan, task)


def generate(split: str, index: int, seed: int = 0,
             stats: SamplingStats | None = None) -> Generated:
    """The task of (split, index, seed), sampled and verified by the expert (uncached)."""
    from amslam_sim.language.annotations import annotate

    scene_index = scene_of(split, index)[0]
    tried = 0
    for attempt in range(MAX_ARRANGEMENTS):
        arr = arrangement_seed(split, index, seed, attempt)
        base = procedural.scene_for(split, scene_index, arr)
        rng = np.random.default_rng(arr)
        visibility = Visibility(base)
        for task_type in type_order(split, index, base.room_type, rng):
            draft = sample(base, task_type, rng, visibility,
                           counts=stats.drafts if stats is not None else None)
            if draft is None:
                continue
            tried += 1
            scene = apply_changes(base, draft)
            task = TaskSpec(
                task_id=f'{split}-{index:05d}-s{seed}', task_type=task_type, pddl=draft.pddl,
                goal_text='', instructions=(), subgoals=(), expert_actions=(),
                scene_id=f'{scene.name}@{arr}', split=split, index=index, seed=seed)
            demo = try_draft(scene, draft, task)
            if stats is not None:
                stats.candidates += 1
                stats.solved += int(demo.success)
                if not demo.success and len(stats.failures) < 50:
                    stats.failures.append(f'{task.task_id} {task_type} {draft.pddl}: '
                                          f'{demo.message}')
            if not demo.success:
                continue
            goal_text, instructions = annotate(split, task, demo, scene,
                                               np.random.default_rng([arr, 7]))
            subgoals = tuple(replace(sg, instruction=text)
                             for sg, text in zip(demo.subgoals, instructions, strict=True))
            task = replace(task, goal_text=goal_text, instructions=tuple(instructions),
                           subgoals=subgoals, expert_actions=tuple(demo.actions))
            if stats is not None:
                stats.tasks += 1
            return Generated(scene, task, draft.plan, demo, tried, arr)
    raise SimError(f'no task the expert solves for {split} index {index} seed {seed} after '
                   f'{tried} candidates in {MAX_ARRANGEMENTS} arrangements')


class ProceduralTasks:
    """TaskProvider of the procedural splits (registered with
    :mod:`amslam_sim.benchmark.registry`)."""

    def __init__(self) -> None:
        self._cache: OrderedDict[tuple[str, int, int], Generated] = OrderedDict()
        self._stats: dict[str, SamplingStats] = {}

    def splits(self) -> list[str]:
        return list(TASKS_PER_SCENE)

    def size(self, split: str) -> int:
        if split not in TASKS_PER_SCENE:
            raise benchmark.UnknownBenchmarkSplitError(
                f"unknown split '{split}' (known: {', '.join(TASKS_PER_SCENE)})")
        return size(split)

    def generated(self, split: str, index: int, seed: int = 0) -> Generated:
        n = self.size(split)
        if not 0 <= index < n:
            raise TaskIndexError(f"index {index} is out of range for split '{split}' "
                                 f'(0..{n - 1})')
        key = (split, int(index), int(seed))
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        got = generate(split, int(index), int(seed), self._stats.setdefault(split,
                                                                            SamplingStats()))
        self._cache[key] = got
        while len(self._cache) > CACHE_SIZE:
            self._cache.popitem(last=False)
        return got

    def episode(self, split: str, index: int, seed: int = 0) -> EpisodeSpec:
        got = self.generated(split, index, seed)
        return EpisodeSpec(got.scene.copy(), got.task, {
            'plan': list(got.plan), 'arrangement_seed': got.arrangement_seed,
            'scene_index': scene_of(split, index)[0], 'room_type': got.scene.room_type})

    def sampling_stats(self, split: str) -> dict[str, object]:
        """How many sampled candidates the expert solved (in this process so far)."""
        return self._stats.get(split, SamplingStats()).as_dict()


benchmark.register(ProceduralTasks)

__all__ = ['TASK_TYPES', 'ProceduralTasks', 'generate', 'scene_of', 'size']
