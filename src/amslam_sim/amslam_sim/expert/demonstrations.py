"""The expert: runs a task's plan in the simulator with shortest paths and interaction poses, and
serves the oracle services (subgoals, navigation to a subgoal, optionally perturbed).

Each interaction action (:mod:`amslam_sim.benchmark.subgoals`) is done from the cheapest state,
counted from the agent's current one, whose probe image shows the object within the visibility
distance
(:mod:`amslam_sim.actions.interaction_pose`): the shortest path there over (x, y, r), then LookUp /
LookDown to the horizon, then the action with the object's instance mask. When the action fails
(occlusion at full resolution, no room on the receptacle, a door that would hit the agent...),
the simulator is restored to before the path and the next candidate is tried: the demonstration
holds no failed action. A MoveAhead that fails is undone and the path replanned around the cell.

Navigation towards the first action of a subgoal belongs to the GotoLocation before it; the
actions of an interaction subgoal are its interactions (and the turns and looks between them).
A GotoLocation that needs no action is dropped; a subgoal whose first action needs MoveAhead
without a GotoLocation before it gets one.

    demo = run_plan(sim, steps)                       # Demonstration (subgoals, actions, ...)
    nav = navigation_to_subgoal(sim, task, 0, displacement_cells=1, seed=3)

CLI: ``python -m amslam_sim.tools.expert --split valid_unseen --tasks 20`` runs the expert from
the start state of each task in a fresh simulator and prints JSON (``solved``, ``total``, ...).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from amslam_common.objects import kind
from amslam_sim.actions.interaction_pose import (
    HORIZONS,
    PoseProbe,
    in_frustum,
    visible_poses,
)
from amslam_sim.actions.pathfinding import DistanceField, distances, horizon_actions
from amslam_sim.benchmark.goals import GoalStatus, evaluate
from amslam_sim.benchmark.registry import ExpertAction, SubgoalSpec, TaskSpec
from amslam_sim.benchmark.subgoals import GOTO, PlanStep, Primitive, primitives
from amslam_sim.errors import SimError
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.geometry import heading
from amslam_sim.world.scene import Pose, Scene, SceneObject

NAV_ACTIONS = ('MoveAhead', 'RotateLeft', 'RotateRight', 'LookUp', 'LookDown')
MAX_POSE_TRIES = 8
MAX_REPLANS = 6


class ExpertError(RuntimeError):
    """The expert could not complete a step."""


@dataclass(frozen=True)
class Recorded:
    """One executed action, the plan step it belongs to, the agent pose before it and, for
    interactions, the types (before the action) of the object, of its parent and of the held
    object."""

    action: str
    object_id: str
    label: tuple[str, int]  # ('goto', plan index) | ('step', plan index) | ('auto', plan index)
    pose: Pose
    object_type: str = ''
    parent_type: str = ''
    held_type: str = ''
    at: tuple[float, float, float] | None = None


@dataclass
class Demonstration:
    """What a run of the expert produced. ``poses[k]`` is the pose before ``actions[k]``;
    ``final_pose`` the pose after the last action."""

    subgoals: list[SubgoalSpec]
    actions: list[ExpertAction]
    poses: list[Pose]
    final_pose: Pose
    goal: GoalStatus | None
    success: bool
    message: str = ''
    stats: dict[str, int] = field(default_factory=dict)
    records: list[Recorded] = field(default_factory=list)


def sim_config_for_expert(base: SimConfig | None = None) -> SimConfig:
    """The simulator settings with episode limits lifted (the expert never fails an action in
    its demonstration; its failed tries are undone)."""
    b = base or SimConfig()
    return SimConfig(b.width, b.height, b.fov_deg, b.eye_height_m, b.visibility_distance_m,
                     10 ** 6, 10 ** 6, b.start_horizon_deg, b.horizon_min_deg,
                     b.horizon_max_deg, b.horizon_step_deg)


def current_pose(sim: Simulator) -> Pose:
    s = sim.state
    i, j = s.cell
    return Pose(i, j, s.rotation_deg, s.horizon_deg)


def distance_field(sim: Simulator, blocked: frozenset[tuple[int, int]] = frozenset(),
                   ) -> DistanceField:
    grid, origin = sim.navigable_grid()
    p = current_pose(sim)
    return distances(grid, origin, (p.i, p.j, p.rotation_deg), blocked)


def path_actions(field: DistanceField, start_horizon: int, goal: Pose) -> list[str]:
    return [*field.actions_to(goal.i, goal.j, goal.rotation_deg),
            *horizon_actions(start_horizon, goal.horizon_deg)]


def _note(sim: Simulator, object_id: str) -> tuple[str, str, str]:
    scene = sim.scene
    obj = scene.get(object_id)
    parent = scene.objects.get(obj.parent) if obj.parent else None
    held = sim.state.held_type or ''
    return obj.object_type, parent.object_type if parent else '', held


class Executor:
    """Executes interaction actions in a simulator, navigating as needed, recording what it did."""

    def __init__(self, sim: Simulator, probe: PoseProbe | None = None) -> None:
        self.sim = sim
        self.probe = probe or PoseProbe(sim.config.camera)
        self.records: list[Recorded] = []
        self.stats = {'pose_tries': 0, 'undone_actions': 0, 'replans': 0}
        self.visible_puts = False

    @property
    def reach(self) -> float:
        return self.sim.config.visibility_distance_m

    # -- low level ----------------------------------------------------------------------------
    def _step(self, action: str, object_id: str, label: tuple[str, int]) -> bool:
        sim = self.sim
        pose = current_pose(sim)
        at: tuple[float, float, float] | None = None
        if action in NAV_ACTIONS:
            result = sim.step(action)
            note: tuple[str, str, str] = ('', '', '')
        else:
            note = _note(sim, object_id)
            held = sim.state.held_object
            at = sim.scene.get(object_id).bbox.centre
            mask = sim.object_mask(object_id)
            if not mask.any():
                return False
            result = sim.step(action, mask)
            if result.success and result.target != object_id:
                return False
            if result.success and action == 'PutObject' and held is not None:
                at = sim.scene.get(held).bbox.centre  # where the put object now stands
                if self.visible_puts and not sim.object_mask(held).any():
                    return False  # it landed out of sight: the caller undoes it
        if result.success:
            self.records.append(Recorded(action, object_id, label, pose, *note, at=at))
        return result.success

    def navigate(self, goal: Pose, nav_label: tuple[str, int],
                 field: DistanceField | None = None) -> bool:
        """Walk to a state (cell, rotation, horizon); replans around a MoveAhead that fails
        (a failed action changes nothing but the simulator's counters and is not recorded)."""
        blocked: set[tuple[int, int]] = set()
        for _ in range(MAX_REPLANS):
            field = field or distance_field(self.sim, frozenset(blocked))
            if field.cost(goal.i, goal.j, goal.rotation_deg) < 0:
                return False
            plan = path_actions(field, self.sim.state.horizon_deg, goal)
            field = None
            for action in plan:
                if not self._step(action, '', nav_label):
                    self.stats['replans'] += 1
                    if action != 'MoveAhead':
                        return False
                    p = current_pose(self.sim)
                    di, dj = heading(p.rotation_deg)
                    blocked.add((p.i + di, p.j + dj))
                    break
            else:
                return True
        return False

    def act(self, action: str, object_id: str, nav_label: tuple[str, int],
            act_label: tuple[str, int]) -> bool:
        """Do one interaction action on an object, going to an interaction pose first if
        needed. A PutObject is first tried where the put object stays in view (so that it can
        be seen and taken again), then anywhere. On failure the simulator is left as it was
        before the call."""
        passes = (True, False) if action == 'PutObject' else (False,)
        for visible in passes:
            self.visible_puts = visible
            try:
                if self._act(action, object_id, nav_label, act_label):
                    return True
            finally:
                self.visible_puts = False
        return False

    def _act(self, action: str, object_id: str, nav_label: tuple[str, int],
             act_label: tuple[str, int]) -> bool:
        sim = self.sim
        obj = sim.scene.get(object_id)
        openable = action in ('OpenObject', 'CloseObject')
        here = current_pose(sim)
        tried: set[Pose] = {here}
        start = sim.snapshot()
        n_rec = len(self.records)
        if in_frustum(obj, here.i, here.j, here.rotation_deg, here.horizon_deg,
                      sim.config.eye_height_m, self.reach):
            if self._step(action, object_id, act_label):
                return True
            sim.restore(start)
            del self.records[n_rec:]
        for _ in range(MAX_POSE_TRIES):
            field = distance_field(sim)
            cand = next(iter(visible_poses(sim.scene, self.probe, obj, field,
                                           sim.state.horizon_deg, self.reach, openable,
                                           exclude=tried)), None)
            if cand is None:
                break
            tried.add(cand.pose)
            self.stats['pose_tries'] += 1
            ok = self.navigate(cand.pose, nav_label, field) and self._step(action, object_id,
                                                                           act_label)
            if ok:
                return True
            sim.restore(start)
            del self.records[n_rec:]
            self.stats['undone_actions'] += 1
        return False


def _resolve_piece(scene: Scene, piece_of: str, exclude: set[str]) -> list[SceneObject]:
    return [o for o in scene.objects.values()
            if o.object_id.startswith(piece_of + '|') and o.is_sliced
            and o.object_id not in exclude and not o.is_picked_up]


def _held(sim: Simulator) -> str:
    held = sim.state.held_object
    if held is None:
        raise ExpertError('the plan expects a held object, the hand is empty')
    return held


def run_plan(sim: Simulator, steps: Sequence[PlanStep], task: TaskSpec | None = None,
             probe: PoseProbe | None = None) -> Demonstration:
    """Execute a plan from the simulator's current state; returns the demonstration.

    With ``task``, the goal conditions are judged at the end (``goal``, ``success``); without
    it ``success`` means every step was done.
    """
    ex = Executor(sim, probe)
    placed_pieces: set[str] = set()
    resolved: dict[int, tuple[str, ...]] = {}
    message = ''
    try:
        for idx, step in enumerate(steps):
            if step.type == GOTO:
                continue
            after_goto = idx > 0 and steps[idx - 1].type == GOTO
            nav_label = ('goto', idx - 1) if after_goto else ('auto', idx)
            act_label = ('step', idx)
            obj_id = _step_object(sim, step, placed_pieces, ex)
            prims = primitives(step, sim.scene, obj_id)
            resolved[idx] = _object_ids(step, obj_id)
            if step.piece_of:
                placed_pieces.add(obj_id)
            for n, (action, oid) in enumerate(prims):
                label = nav_label if n == 0 else act_label
                if not ex.act(action, oid, label, act_label):
                    raise ExpertError(f'step {idx} ({step.type}): {action} {oid} failed')
    except (ExpertError, SimError, KeyError) as error:
        message = str(error)
    done = not message
    subgoals, actions = _assemble(steps, ex.records, resolved)
    goal = evaluate(sim, task) if task is not None else None
    success = done and (goal is None or goal.success)
    if done and goal is not None and not goal.success:
        message = f'plan done but goal conditions {goal.met}/{goal.total}'
    return Demonstration(subgoals, actions, [r.pose for r in ex.records], current_pose(sim), goal,
                         success, message, dict(ex.stats), list(ex.records))


def _step_object(sim: Simulator, step: PlanStep, placed: set[str], ex: Executor) -> str:
    """The object a step acts on: fixed, the held one, or the piece cheapest to reach."""
    if step.piece_of:
        pieces = _resolve_piece(sim.scene, step.piece_of, placed)
        if not pieces:
            raise ExpertError(f'no piece of {step.piece_of} left to pick up')
        return _cheapest(ex, pieces)
    if step.type in ('PutObject', 'HeatObject', 'CoolObject', 'CleanObject'):
        return _held(sim)
    return step.obj


def _cheapest(ex: Executor, objs: list[SceneObject]) -> str:
    """The object with the cheapest visible pose (the first one when none is visible: hidden
    pieces are reached by opening what hides them)."""
    sim = ex.sim
    field = distance_field(sim)
    best: tuple[int, str] | None = None
    for obj in objs:
        cand = next(iter(visible_poses(sim.scene, ex.probe, obj, field, sim.state.horizon_deg,
                                       ex.reach, False)), None)
        if cand is not None and (best is None or cand.cost < best[0]):
            best = (cand.cost, obj.object_id)
    return best[1] if best else objs[0].object_id


def _object_ids(step: PlanStep, obj_id: str) -> tuple[str, ...]:
    """The instances a subgoal involves (SubgoalSpec.object_ids): Pickup / Slice / Toggle: the
    object (Slice: and the knife); Put / Heat / Cool: the object and the receptacle; Clean: the
    object, the SinkBasin and the Faucet."""
    if step.type in ('PickupObject', 'ToggleObject'):
        return (obj_id,)
    if step.type == 'SliceObject':
        return (obj_id, step.tool)
    if step.type == 'CleanObject':
        return (obj_id, step.recep, step.tool)
    return (obj_id, step.recep)


MAIN_ACTION: dict[str, str] = {
    'PickupObject': 'PickupObject', 'PutObject': 'PutObject', 'HeatObject': 'PutObject',
    'CoolObject': 'PutObject', 'CleanObject': 'PutObject', 'SliceObject': 'SliceObject',
    'ToggleObject': 'ToggleObjectOn',
}


def _main_record(records: list[Recorded], step: PlanStep, idx: int) -> Recorded | None:
    want = MAIN_ACTION[step.type]
    for r in records:
        if r.label == ('step', idx) and r.action == want:
            return r
    return None


def _spec(k: int, step: PlanStep, idx: int, ids: tuple[str, ...],
          records: list[Recorded]) -> SubgoalSpec:
    r = _main_record(records, step, idx)
    if r is None:
        return SubgoalSpec(k, step.type, '', object_ids=ids)
    if step.type in ('PickupObject', 'SliceObject'):
        return SubgoalSpec(k, step.type, r.object_type, r.parent_type, '', ids)
    if step.type == 'ToggleObject':
        return SubgoalSpec(k, step.type, r.object_type, '', '', ids)
    # Put / Heat / Cool / Clean: the held object goes into r's object.
    return SubgoalSpec(k, step.type, r.held_type, '', r.object_type, ids)


def _goto_spec(k: int, nxt: SubgoalSpec, nxt_step: PlanStep, nxt_idx: int,
               records: list[Recorded]) -> SubgoalSpec:
    """A navigation subgoal's (target, container), by the rules of the target object parser's
    labels, and the object its interaction pose is for."""
    first = next((r for r in records if r.label == ('step', nxt_idx) and r.object_id), None)
    lead = (first.object_id,) if first is not None else ()
    t = nxt.type
    if t in ('PickupObject', 'SliceObject'):
        return SubgoalSpec(k, GOTO, nxt.target, nxt.container, '', lead)
    if t == 'PutObject':
        main = _main_record(records, nxt_step, nxt_idx)
        movable = main is not None and kind(main.object_type).movable_receptacle
        container = main.parent_type if movable and main is not None else ''
        return SubgoalSpec(k, GOTO, nxt.receptacle, container, '', lead)
    if t in ('HeatObject', 'CoolObject', 'CleanObject'):
        return SubgoalSpec(k, GOTO, nxt.receptacle, '', '', lead)
    return SubgoalSpec(k, GOTO, nxt.target, '', '', lead)


def _assemble(steps: Sequence[PlanStep], records: list[Recorded],
              resolved: dict[int, tuple[str, ...]],
              ) -> tuple[list[SubgoalSpec], list[ExpertAction]]:
    """Subgoals in execution order (empty GotoLocations dropped, needed ones added) and the
    actions with their subgoal index."""
    moved = {r.label for r in records if r.label[0] == 'auto' and r.action == 'MoveAhead'}
    labels = [r.label if r.label[0] != 'auto' or r.label in moved else ('step', r.label[1])
              for r in records]
    keep: list[tuple[str, int]] = []
    for label in labels:
        if label not in keep:
            keep.append(label)
    index = {label: k for k, label in enumerate(keep)}
    actions = [ExpertAction(r.action, r.object_id, index[lab])
               for r, lab in zip(records, labels, strict=True)]
    specs: dict[tuple[str, int], SubgoalSpec] = {}
    for label in keep:
        if label[0] == 'step':
            specs[label] = _spec(index[label], steps[label[1]], label[1],
                                 resolved.get(label[1], ()), records)
    for label in keep:
        if label[0] != 'step':
            nxt_idx = label[1] + 1 if label[0] == 'goto' else label[1]
            nxt = specs.get(('step', nxt_idx))
            if nxt is not None:
                specs[label] = _goto_spec(index[label], nxt, steps[nxt_idx], nxt_idx, records)
            else:
                specs[label] = SubgoalSpec(index[label], GOTO, '')
    return [specs[label] for label in keep], actions


# ---------------------------------------------------------------------------------------------
# Oracle services


@dataclass(frozen=True)
class ExpertNavigation:
    """The expert's navigation to a subgoal's interaction pose (possibly perturbed)."""

    success: bool
    message: str
    actions: tuple[str, ...] = ()
    goal: Pose | None = None
    unperturbed_goal: Pose | None = None
    action: str = ''      # the interaction the pose is for, and its object
    object_id: str = ''


def subgoal_source(task: TaskSpec) -> list[SubgoalSpec]:
    """The oracle subgoal source: the task's subgoals with targets, containers and
    instructions, as the expert planned them."""
    return list(task.subgoals)


def _by_type(scene: Scene, object_type: str, container: str = '') -> list[SceneObject]:
    from amslam_sim.benchmark.goals import matches

    table = scene.rules.sliced_into
    objs = [o for o in scene.objects.values() if matches(o.object_type, object_type, table)
            and not o.is_picked_up]
    if container:
        inside = [o for o in objs if o.parent and matches(scene.get(o.parent).object_type,
                                                          container, table)]
        objs = inside or objs
    return objs


def first_primitive(sim: Simulator, spec: SubgoalSpec) -> list[Primitive]:
    """Candidate first interaction actions of a subgoal in the simulator's current state (one
    per instance that could be meant, the planned one first)."""
    scene, held = sim.scene, sim.state.held_object
    ids = [oid for oid in spec.object_ids if oid in scene.objects]
    t = spec.type
    out: list[Primitive] = []
    if t in ('PickupObject', 'SliceObject', 'ToggleObject'):
        planned = [ids[0]] if ids and spec.object_ids and ids[0] == spec.object_ids[0] else []
        names = planned + [o.object_id for o in _by_type(scene, spec.target, spec.container)
                           if o.object_id not in planned]
        for oid in names:
            out.append(primitives(PlanStep(t, oid, tool=spec.object_ids[-1] if t == 'SliceObject'
                                           else ''), scene, oid)[0])
        return out
    recep_ids = [spec.object_ids[1]] if len(spec.object_ids) > 1 and \
        spec.object_ids[1] in scene.objects else []
    recep_ids += [o.object_id for o in _by_type(scene, spec.receptacle)
                  if o.object_id not in recep_ids]
    obj = held or (spec.object_ids[0] if spec.object_ids else '')
    for rid in recep_ids:
        tool = ''
        if t == 'CleanObject':
            tool = next((o.object_id for o in scene.objects.values() if o.controls == rid), '')
            if not tool:
                continue
        out.append(primitives(PlanStep(t, obj, recep=rid, tool=tool), scene, obj)[0])
    return out


def _try_at(sim: Simulator, pose: Pose, action: str, object_id: str) -> bool:
    """Would the action succeed from this pose? (The simulator is left unchanged.)"""
    snap = sim.snapshot()
    try:
        sim.set_agent_pose(pose)
        mask = sim.object_mask(object_id)
        if not mask.any():
            return False
        result = sim.step(action, mask)
        return bool(result.success and result.target == object_id)
    except SimError:
        return False
    finally:
        sim.restore(snap)


def interaction_pose(sim: Simulator, prims: list[Primitive], probe: PoseProbe | None = None,
                     field: DistanceField | None = None, max_tries: int = MAX_POSE_TRIES,
                     ) -> tuple[Pose, Primitive] | None:
    """The cheapest pose (from the current state) where the first primitive that can succeed
    does (the planned instance first, others of its type after); the first visible pose when
    none could be verified; None when nothing is visible."""
    probe = probe or PoseProbe(sim.config.camera)
    field = field or distance_field(sim)
    fallback: tuple[Pose, Primitive] | None = None
    for action, oid in prims:
        obj = sim.scene.get(oid)
        poses = visible_poses(sim.scene, probe, obj, field, sim.state.horizon_deg,
                              sim.config.visibility_distance_m,
                              action in ('OpenObject', 'CloseObject'))
        for tries, cand in enumerate(poses):
            if tries >= max_tries:
                break
            if fallback is None:
                fallback = (cand.pose, (action, oid))
            if _try_at(sim, cand.pose, action, oid):
                return cand.pose, (action, oid)
    return fallback


def perturb(field: DistanceField, goal: Pose, displacement_cells: int,
            random_horizon: bool, rng: np.random.Generator) -> Pose:
    """The Table 1 perturbations: the goal cell moved by a random offset in
    [-N, N]^2 (not 0; a reachable cell), and / or a random final horizon in {60, ..., -30}."""
    i, j = goal.i, goal.j
    if displacement_cells > 0:
        n = displacement_cells
        offsets = [(di, dj) for di in range(-n, n + 1) for dj in range(-n, n + 1)
                   if (di, dj) != (0, 0)
                   and field.cost(goal.i + di, goal.j + dj, goal.rotation_deg) >= 0]
        if offsets:
            di, dj = offsets[int(rng.integers(len(offsets)))]
            i, j = goal.i + di, goal.j + dj
    h = int(rng.choice(HORIZONS)) if random_horizon else goal.horizon_deg
    return Pose(i, j, goal.rotation_deg, h)


def navigation_to_subgoal(sim: Simulator, task: TaskSpec, subgoal_index: int,
                          displacement_cells: int = 0, random_horizon: bool = False,
                          seed: int = 0, probe: PoseProbe | None = None) -> ExpertNavigation:
    """The expert's navigation actions from the simulator's CURRENT state to the interaction
    pose of navigation subgoal ``subgoal_index`` (the pose from which the next subgoal's first
    interaction succeeds), optionally perturbed. The simulator is not changed."""
    subgoals = task.subgoals
    if not 0 <= subgoal_index < len(subgoals):
        return ExpertNavigation(False, f'subgoal index {subgoal_index} out of range '
                                     f'(0..{len(subgoals) - 1})')
    if subgoals[subgoal_index].type != GOTO:
        return ExpertNavigation(False, f'subgoal {subgoal_index} is '
                                     f'{subgoals[subgoal_index].type}, not {GOTO}')
    if subgoal_index + 1 >= len(subgoals):
        return ExpertNavigation(False, f'subgoal {subgoal_index} is the last one')
    prims = first_primitive(sim, subgoals[subgoal_index + 1])
    if not prims:
        return ExpertNavigation(False, f'no object for subgoal {subgoal_index + 1} '
                                     f'({subgoals[subgoal_index + 1].target}) in the scene')
    field = distance_field(sim)
    found = interaction_pose(sim, prims, probe, field)
    if found is None:
        return ExpertNavigation(False, f'no interaction pose for {prims[0][0]} {prims[0][1]}')
    goal, (action, oid) = found
    rng = np.random.default_rng(seed)
    final = perturb(field, goal, displacement_cells, random_horizon, rng)
    actions = path_actions(field, sim.state.horizon_deg, final)
    return ExpertNavigation(True, 'ok', tuple(actions), final, goal, action, oid)


# ---------------------------------------------------------------------------------------------
# CLI


def replay(sim: Simulator, task: TaskSpec) -> tuple[int, str]:
    """Replay a task's recorded expert actions (instance masks for interactions); returns the
    number of actions that succeeded before the first failure and a message."""
    for n, act in enumerate(task.expert_actions):
        if act.action in NAV_ACTIONS:
            result = sim.step(act.action)
        else:
            mask = sim.object_mask(act.object_id)
            if not mask.any():
                return n, f'action {n} {act.action}: {act.object_id} not in view'
            result = sim.step(act.action, mask)
        if not result.success:
            return n, f'action {n} {act.action}: {result.message}'
    return len(task.expert_actions), 'ok'


def run_episode(scene: Scene, task: TaskSpec, mode: str = 'replan',
                extras: dict[str, object] | None = None) -> tuple[bool, int, str, bool]:
    """Run the expert (or replay its demonstration) from a task's start state in a fresh
    simulator with the standard limits (1000 steps, 10 failures); returns (goal conditions all
    met, actions, message, same actions as the recorded demonstration)."""
    sim = Simulator()
    sim.reset_scene(scene, task.split, task.index, task.seed)
    if mode == 'replay':
        n, message = replay(sim, task)
        goal = evaluate(sim, task)
        return goal.success and n == task.expert_steps, n, message, n == task.expert_steps
    plan = (extras or {}).get('plan')
    if plan is None:
        return False, 0, 'the episode carries no plan to re-run (use --mode replay)', False
    demo = run_plan(sim, plan, task)  # type: ignore[arg-type]
    ok = demo.success and not sim.state.done
    return ok, len(demo.actions), demo.message, tuple(demo.actions) == task.expert_actions

