"""The subgoal-level evaluation of the paper's Table 5: every interaction subgoal of a split,
from the expert's state at its start.

    python -m amslam_interaction.interaction_transformer eval --split alfred_dev_unseen
        [--policies transformer-learned,transformer-oracle,oracle] [--trajectories N]
        [--out runs/interaction_transformer/eval]

For every trajectory of the split the expert's actions are replayed in the replica (in process,
at the graph's camera size and look). At the start of each interaction subgoal the world and the
agent are in the expert's state; for each annotation (its instruction of the subgoal) and each
policy the state is restored and the policy runs the subgoal through the execution phase itself
(:class:`~amslam_interaction.execution.ExecutionPhase`, as execution_node runs it after the
expert's navigation: ``navigation='expert'`` with the agent already at the expert's pose, no
expert re-navigation, no horizon search or backtracking). Then the expert's own actions take the
world on to the next subgoal (a subgoal whose expert actions fail in the replica is left out
and ends the trajectory: ``skipped_subgoals``). Policies:

- ``transformer-learned``: the transformer, masks from the learned segmenter (the most
  confident instance of the type near the image centre; ``mask_source: learned``);
- ``transformer-oracle``: the transformer, ORACLE ground-truth masks of the predicted type;
- ``oracle``: ORACLE: the rule decomposition with the expert's subgoal fields and instances,
  ground-truth masks (``interaction_policy: oracle``, ``mask_source: oracle``).

Success compares the world after the policy with the world after the expert's actions (type
level, as ALFRED's goal conditions): Pickup, the agent holds an object of the type the expert
ends up holding; Put, the object held at the start lies in (directly) a receptacle of the type
the expert put it in, and the hand is empty; Heat / Cool / Clean, the object held at the start
is heated / cooled / clean and held again; Slice, an object of the type the expert sliced is
sliced; Toggle, an object of the type the expert switched on is on. The policy's own end
(``End``), its step cap, or a failed action ends its run.
"""

from __future__ import annotations

import argparse
import json
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.map_frame import MapPose, WorldPose, world_to_map
from amslam_common.progress import Progress
from amslam_interaction.execution import (
    ExecutionConfig,
    ExecutionPhase,
    ExpertOutcome,
    PlanOutcome,
    Robot,
    RobotState,
    StepOutcome,
)
from amslam_interaction.interaction_policy import (
    InteractionPolicy,
    MaskFetch,
    MaskReply,
    MaskSource,
    OracleInteractionPolicy,
    OracleMaskSource,
)
from amslam_interaction.learned_masks import MIN_CONFIDENCE, QUERY_THRESHOLD, LearnedMaskSource
from amslam_interaction.subgoal_source import Subgoal
from amslam_mapping.segmenter.data import floor_plan_filter
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.benchmark.registry import SubgoalSpec, TaskSpec
from amslam_sim.session import EpisodeSession, SessionError
from amslam_sim.simulator import SimConfig, Snapshot
from amslam_sim.world.scene import Scene

from .alfred_dataset import NAVIGATION, SPLITS

SUBGOAL_COLUMNS: dict[str, str] = {
    'ToggleObject': 'Toggle', 'PickupObject': 'Pickup', 'CoolObject': 'Cool',
    'PutObject': 'Put', 'HeatObject': 'Heat', 'CleanObject': 'Clean', 'SliceObject': 'Slice',
}
"""Table 5's columns, in its order."""
PAPER_ROWS: dict[str, dict[str, float]] = {
    'E.T.+ (paper, ALFRED valid unseen)': {
        'Toggle': 83.2, 'Pickup': 69.0, 'Cool': 99.1, 'Put': 69.6, 'Heat': 99.3, 'Clean': 91.2,
        'Slice': 65.8},
    'Obj. Int. Transformer (paper, ALFRED valid unseen)': {
        'Toggle': 86.1, 'Pickup': 72.0, 'Cool': 100.0, 'Put': 75.3, 'Heat': 98.5, 'Clean': 91.7,
        'Slice': 72.1},
}
POLICIES: tuple[str, ...] = ('transformer-learned', 'transformer-oracle', 'oracle')
POLICY_NAMES: dict[str, str] = {
    'transformer-learned': 'transformer, learned masks (segmenter)',
    'transformer-oracle': 'transformer, ORACLE ground-truth masks',
    'oracle': 'ORACLE rule decomposition, ORACLE ground-truth masks',
}
STEP_BUDGET = 40
"""Steps a policy may take in one subgoal (the phase's ``max_policy_steps`` caps its asks)."""
FAILURE_BUDGET = 10


class SimRobot(Robot):
    """The execution phase's robot on an in-process simulator, the agent already at the
    expert's interaction pose (expert navigation answers that it is there)."""

    def __init__(self, session: EpisodeSession) -> None:
        self.session = session
        self.sim = session.sim
        s = self.sim.state
        self.start = WorldPose(s.x, s.y, s.rotation_deg)

    def state(self) -> RobotState:
        s = self.sim.state
        return RobotState(s.x, s.y, s.rotation_deg, s.horizon_deg, s.step_count, s.failure_count,
                          s.done, s.held_type or '', s.held_object or '')

    def step(self, action: str, mask: np.ndarray | None = None) -> StepOutcome:
        out = self.sim.step(action, mask)
        return StepOutcome(out.success, out.message, self.state())

    def plan(self, target: str, container: str, start: MapPose,
             blocked: Any = ()) -> PlanOutcome:
        return PlanOutcome(False, 'no planner in the subgoal-level evaluation')

    def expert_navigation(self, subgoal_index: int, displacement_cells: int,
                          random_horizon: bool, seed: int) -> ExpertOutcome:
        s = self.sim.state
        return ExpertOutcome(True, "ORACLE: already at the expert's pose", (), s.x, s.y,
                             s.rotation_deg, s.horizon_deg)

    def world_to_map(self, x: float, y: float, rotation: int) -> MapPose:
        return world_to_map(WorldPose(x, y, rotation), self.start)


def oracle_mask_fetch(session: EpisodeSession) -> MaskFetch:
    """ORACLE ``/sim/gt/object_mask`` in process."""
    def fetch(object_type: str, prefer_object_id: str,
              exclude_object_ids: Sequence[str] = ()) -> MaskReply:
        try:
            found = session.gt_object_mask(object_type, prefer_object_id, exclude_object_ids)
        except SessionError as err:
            return MaskReply(False, str(err))
        return MaskReply(True, '', found.object_id, found.mask)
    return fetch


@dataclass
class Effect:
    """What a subgoal's actions left (see the module docstring)."""

    held_type: str = ''
    held_id: str = ''
    start_parent: str = ''
    start_flags: tuple[bool, bool, bool] = (False, False, False)
    toggled_on: frozenset[str] = frozenset()
    sliced: frozenset[str] = frozenset()


def effect(scene: Scene, held_id: str, start_held: str, before: Scene) -> Effect:
    """The :class:`Effect` of the actions that led from ``before`` to ``scene``."""
    held_type = scene.get(held_id).object_type if held_id in scene.objects else ''
    parent = flags = None
    if start_held and start_held in scene.objects:
        obj = scene.get(start_held)
        parent = scene.get(obj.parent).object_type if obj.parent in scene.objects else ''
        flags = (obj.is_heated, obj.is_cooled, obj.is_clean)
    was_on = {o.object_id for o in before.objects.values() if o.is_toggled}
    toggled = frozenset(o.object_type for o in scene.objects.values()
                        if o.is_toggled and o.object_id not in was_on)
    was_sliced = {o.object_id for o in before.objects.values() if o.is_sliced}
    sliced = frozenset(o.object_type for o in scene.objects.values()
                       if o.is_sliced and o.object_id not in was_sliced)
    sliced |= frozenset(before.get(i).object_type for i in before.objects
                        if i not in scene.objects and before.get(i).kind.sliceable)
    return Effect(held_type, held_id, parent or '', flags or (False, False, False), toggled,
                  sliced)


def succeeded(subgoal_type: str, expert: Effect, policy: Effect, start_held: str) -> bool:
    """Whether ``policy`` did what ``expert`` did (the module docstring's rules)."""
    if subgoal_type == 'PickupObject':
        return bool(expert.held_type) and policy.held_type == expert.held_type
    if subgoal_type == 'PutObject':
        return (not policy.held_id and bool(expert.start_parent)
                and policy.start_parent == expert.start_parent)
    flag = {'HeatObject': 0, 'CoolObject': 1, 'CleanObject': 2}.get(subgoal_type)
    if flag is not None:
        return policy.start_flags[flag] and policy.held_id == start_held != ''
    if subgoal_type == 'SliceObject':
        return bool(expert.sliced) and expert.sliced <= policy.sliced
    if subgoal_type == 'ToggleObject':
        return bool(expert.toggled_on) and expert.toggled_on <= policy.toggled_on
    raise ValueError(f'{subgoal_type!r} is not an interaction subgoal')


def to_subgoal(spec: SubgoalSpec, instruction: str) -> Subgoal:
    """The ORACLE subgoal with one annotation's instruction (the transformer reads only the
    instruction; the rule decomposition reads the expert's fields and instances)."""
    return Subgoal(spec.index, spec.type, spec.target, spec.container, spec.receptacle,
                   instruction, 'oracle', spec.object_ids)


@dataclass
class Parts:
    """The policy and mask source of one evaluated configuration."""

    policy: InteractionPolicy
    masks: MaskSource


@dataclass
class Row:
    trajectory: int
    task_id: str
    floor_plan: str
    subgoal: int
    type: str
    annotation: int
    policy: str
    success: bool
    steps: int
    failures: int
    log: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class MaskSettings:
    """The learned mask source's settings (execution_node's ``mask_min_confidence`` and
    ``mask_query``)."""

    min_confidence: float = MIN_CONFIDENCE
    query: float = QUERY_THRESHOLD


class Evaluator:
    """Runs the configurations of ``names`` over the subgoals of a split (module docstring)."""

    def __init__(self, names: list[str], checkpoint: str = '', mask_checkpoint: str = '',
                 annotations: int = 0, masks: MaskSettings | None = None) -> None:
        self.session = EpisodeSession(SimConfig(max_steps=10**6, max_failures=10**6))
        self.names = names
        self.masks = masks or MaskSettings()
        self.annotations = annotations
        self._stamp = 0
        self.skipped = 0
        self.parts = {name: self._parts(name, checkpoint, mask_checkpoint) for name in names}

    def _image(self) -> tuple[int, np.ndarray]:
        sim = self.session.sim
        key = (self._stamp, sim.state.step_count, sim.state.horizon_deg)
        return hash(key), sim.observe().rgb

    def _parts(self, name: str, checkpoint: str, mask_checkpoint: str) -> Parts:
        oracle_masks = OracleMaskSource(oracle_mask_fetch(self.session))
        if name == 'oracle':
            return Parts(OracleInteractionPolicy(), oracle_masks)
        from .policy import load_policy

        policy = load_policy(checkpoint, lambda: self._image()[1])
        if name == 'transformer-oracle':
            return Parts(policy, oracle_masks)
        if name == 'transformer-learned':
            from amslam_mapping.segmenter.inference import Segmenter

            segmenter = Segmenter.load(mask_checkpoint or None)
            return Parts(policy, LearnedMaskSource(
                self._image, segmenter.detect, self.masks.min_confidence,
                analyse=segmenter.analyse, query_threshold=self.masks.query))
        raise ValueError(f'unknown policy {name!r} (known: {", ".join(POLICIES)})')

    def trajectory(self, split: str, k: int, traj: dict[str, Any]) -> list[Row]:
        """Every interaction subgoal of trajectory ``k`` for every configuration."""
        provider = alfred_replica.provider()
        spec = provider.trajectory_episode(traj, split, k)
        sim = self.session.sim
        sim.reset_scene(spec.scene, split, k, copy=False)
        self.session.task = spec.task
        task = spec.task
        n_ann = len(traj.get('turk_annotations', {}).get('anns', [])) or 1
        if self.annotations:
            n_ann = min(n_ann, self.annotations)
        by_subgoal: dict[int, list[tuple[str, str]]] = defaultdict(list)
        for a in task.expert_actions:
            by_subgoal[a.subgoal_index].append((a.action, a.object_id))
        rows: list[Row] = []
        for pos, sg in enumerate(task.subgoals):
            actions = by_subgoal.get(sg.index, [])
            if sg.type == NAVIGATION:
                if not self._expert(actions):
                    break
                continue
            start = sim.snapshot()
            mine: list[Row] = []
            ends = self._policies(task, pos, start, n_ann, mine, k, traj)
            sim.restore(start)
            if not self._expert(actions):
                self.skipped += 1  # the replica's replay of the expert fails: nothing to match
                break
            rows += mine
            held0 = start.held or ''
            expert = effect(sim.scene, sim.state.held_object or '', held0, start.scene)
            for row, eff in ends:
                row.success = succeeded(sg.type, expert, eff, held0)
        return rows

    def _policies(self, task: TaskSpec, pos: int, start: Snapshot, n_ann: int, rows: list[Row],
                  k: int, traj: dict[str, Any]) -> list[tuple[Row, Effect]]:
        sim = self.session.sim
        sg = task.subgoals[pos]
        before = task.subgoals[pos - 1] if pos > 0 else None
        ends = []
        for a in range(n_ann):
            instruction = _instruction(traj, a, sg.index)
            subgoals = [to_subgoal(sg, instruction)]
            if before is not None and before.type == NAVIGATION:
                subgoals.insert(0, to_subgoal(before, _instruction(traj, a, before.index)))
            for name in self.names:
                sim.restore(start)
                self._stamp += 1
                parts = self.parts[name]
                config = ExecutionConfig(
                    navigation='expert', expert_renavigation=False, revisit_readings=False,
                    max_steps=start.steps + STEP_BUDGET,
                    max_failures=start.failures + FAILURE_BUDGET)
                phase = ExecutionPhase(SimRobot(self.session), parts.masks, parts.policy, config)
                result = phase.run(subgoals, episode_key=(k, a))
                s = sim.state
                row = Row(k, traj['task_id'], traj['scene']['floor_plan'], sg.index, sg.type, a,
                          name, False, s.step_count - start.steps,
                          s.failure_count - start.failures, result.log[-1:])
                rows.append(row)
                ends.append((row, effect(sim.scene, s.held_object or '', start.held or '',
                                         start.scene)))
        return ends

    def _expert(self, actions: list[tuple[str, str]]) -> bool:
        sim = self.session.sim
        for action, object_id in actions:
            if object_id:
                if object_id not in sim.scene.objects:
                    return False
                mask = sim.object_mask(object_id)
                if not mask.any() or not sim.step(action, mask).success:
                    return False
            elif not sim.step(action).success:
                return False
        return True


def _instruction(traj: dict[str, Any], annotation: int, subgoal: int) -> str:
    anns = traj.get('turk_annotations', {}).get('anns', [])
    if annotation < len(anns) and subgoal < len(anns[annotation].get('high_descs', [])):
        return str(anns[annotation]['high_descs'][subgoal]).strip()
    return ''


def summarise(rows: list[Row], names: list[str]) -> dict[str, Any]:
    """Success rates (%) per Table 5 column and overall, with n, per configuration."""
    out: dict[str, Any] = {}
    for name in names:
        mine = [r for r in rows if r.policy == name]
        table: dict[str, Any] = {}
        for sg_type, column in SUBGOAL_COLUMNS.items():
            hits = [r.success for r in mine if r.type == sg_type]
            table[column] = {'sr': round(100 * float(np.mean(hits)), 1) if hits else None,
                             'n': len(hits)}
        table['Overall'] = {'sr': round(100 * float(np.mean([r.success for r in mine])), 1)
                            if mine else None, 'n': len(mine)}
        out[name] = table
    return out


def table_markdown(summary: dict[str, Any]) -> str:
    """Table 5 as markdown: the paper's rows, then each configuration (SR %, n in the header
    of the first configuration)."""
    cols = [*SUBGOAL_COLUMNS.values(), 'Overall']
    first: dict[str, Any] = next(iter(summary.values()), {})
    head = ' | '.join(f'{c} (n {first.get(c, {}).get("n", "-")})' for c in cols)
    lines = [f'| | {head} |', '|---' * (len(cols) + 1) + '|']
    for label, row in PAPER_ROWS.items():
        lines.append(f'| {label} | ' + ' | '.join(
            f'{row[c]:.1f}' if c in row else '-' for c in cols) + ' |')
    for name, table in summary.items():
        lines.append(f'| {POLICY_NAMES.get(name, name)} | ' + ' | '.join(
            '-' if table[c]['sr'] is None else f"{table[c]['sr']:.1f}" for c in cols) + ' |')
    return '\n'.join(lines) + '\n'


def run(split: str, names: list[str], checkpoint: str = '', mask_checkpoint: str = '',
        trajectories: int = 0, annotations: int = 0, out: Path | None = None,
        directory: str | None = None, masks: MaskSettings = MaskSettings(),
        floor_plans: frozenset[str] = frozenset()) -> dict[str, Any]:
    """Evaluate, write ``results.json``, ``subgoals.jsonl`` and ``table.md`` under ``out``
    (``floor_plans``: only trajectories of these, before ``trajectories`` spreads its pick)."""
    if split not in SPLITS:
        raise ValueError(f'split {split!r} is not allowed (one of {", ".join(SPLITS)})')
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(split)
    pool = list(range(len(refs)))
    if floor_plans:
        pool = [k for k in pool if refs[k].floor_plan in floor_plans]
        if not pool:
            raise ValueError(f'no trajectory of {split} on {sorted(floor_plans)}')
    chosen = [pool[i] for i in select(len(pool), None, trajectories or None)]
    evaluator = Evaluator(names, checkpoint, mask_checkpoint, annotations, masks)
    rows: list[Row] = []
    bar = Progress(len(chosen), f'subgoal eval {split}')
    t0 = time.monotonic()
    for k in chosen:
        rows += evaluator.trajectory(split, k, provider.store.trajectory(refs[k]))
        summary = summarise(rows, names)
        bar.update(1, ' '.join(f"{n} {summary[n]['Overall']['sr']}" for n in names))
    bar.close()
    summary = summarise(rows, names)
    result = {'split': split, 'trajectories': len(chosen),
              'floor_plans': sorted(floor_plans) or 'all', 'masks': masks.__dict__,
              'skipped_subgoals': evaluator.skipped, 'policies': {
        n: POLICY_NAMES[n] for n in names}, 'checkpoint': checkpoint or 'shipped',
        'mask_checkpoint': mask_checkpoint or 'shipped', 'seconds': round(
        time.monotonic() - t0, 1), 'success_rate': summary, 'paper': PAPER_ROWS}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / 'results.json').write_text(json.dumps(result, indent=1) + '\n')
        with open(out / 'subgoals.jsonl', 'w') as f:
            for r in rows:
                f.write(json.dumps(r.__dict__) + '\n')
        (out / 'table.md').write_text(table_markdown(summary))
    return result


def main_eval(args: argparse.Namespace) -> int:
    import torch

    torch.set_num_threads(args.threads)
    names = [n.strip() for n in args.policies.split(',') if n.strip()]
    unknown = [n for n in names if n not in POLICIES]
    if unknown:
        raise SystemExit(f'unknown policies {unknown} (known: {", ".join(POLICIES)})')
    result = run(args.split, names, args.checkpoint, args.mask_checkpoint, args.trajectories,
                 args.annotations, Path(args.out), args.alfred_data,
                 masks=MaskSettings(args.mask_min_confidence, args.mask_query),
                 floor_plans=floor_plan_filter(args.floor_plans))
    print(table_markdown(result['success_rate']))
    print(json.dumps({k: v for k, v in result.items() if k != 'paper'}, indent=1))
    return 0
