"""One benchmark episode at a time: what sim_node serves, free of ROS.

:class:`EpisodeSession` owns the simulator and the current task. It resets from any benchmark
split, steps, judges the goal conditions, and answers the oracle queries (ground-truth subgoals,
object masks, the expert's navigation) that oracle variants of the agent use. Every method either
succeeds or raises :class:`SessionError` with a message, leaving the episode as it was.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from amslam_sim.benchmark import goals
from amslam_sim.benchmark import registry as benchmark
from amslam_sim.benchmark.goals import GoalStatus
from amslam_sim.benchmark.registry import SubgoalSpec, TaskSpec
from amslam_sim.errors import SimError
from amslam_sim.simulator import Observation, SimConfig, Simulator, StepResult
from amslam_sim.world.geometry import GRID_M
from amslam_sim.world.scene import Pose


class SessionError(ValueError):
    """A request sim_node refuses (with the reason); nothing changed."""


@dataclass(frozen=True)
class ObjectMask:
    object_id: str
    mask: np.ndarray  # bool [H, W]

    @property
    def area(self) -> int:
        return int(self.mask.sum())


@dataclass(frozen=True)
class ExpertRoute:
    actions: tuple[str, ...]
    x: float
    y: float
    rotation_deg: int
    horizon_deg: int


class EpisodeSession:
    """The simulator plus the task being run in it."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.sim = Simulator(config)
        self.task: TaskSpec | None = None

    @property
    def config(self) -> SimConfig:
        return self.sim.config

    def reset(self, split: str, index: int, seed: int) -> TaskSpec:
        """Load (split, index, seed): a fresh scene and its task."""
        try:
            spec = benchmark.episode(split, index, seed)
        except SimError as error:
            raise SessionError(str(error)) from error
        self.sim.reset_scene(spec.scene, split, index, seed)
        self.task = spec.task
        return spec.task

    def _require_task(self) -> TaskSpec:
        if self.task is None:
            raise SessionError('no episode: call /sim/reset first')
        return self.task

    def step(self, action: str, mask: np.ndarray | None) -> StepResult:
        """One action; bad input comes back as a failed StepResult with ``error`` set."""
        self._require_task()
        return self.sim.step(action, mask)

    def observe(self) -> Observation:
        self._require_task()
        return self.sim.observe()

    def evaluate(self) -> GoalStatus:
        """ALFRED's goal conditions of the current task in the current state."""
        return goals.evaluate(self.sim, self._require_task())

    # -- oracle queries (ground truth: only oracle variants may use them) -------------------------
    def gt_subgoals(self) -> tuple[SubgoalSpec, ...]:
        return self._require_task().subgoals

    def gt_object_mask(self, object_type: str, prefer_object_id: str = '',
                       exclude_object_ids: Sequence[str] = ()) -> ObjectMask:
        """The mask of ``prefer_object_id`` if visible, else of the largest visible instance of
        ``object_type`` in the current frame; never one of ``exclude_object_ids``."""
        self._require_task()
        scene = self.sim.scene
        excluded = set(exclude_object_ids)
        if prefer_object_id and prefer_object_id not in excluded:
            if prefer_object_id not in scene.objects:
                raise SessionError(f"unknown objectId '{prefer_object_id}'")
            mask = self.sim.object_mask(prefer_object_id)
            if mask.any():
                return ObjectMask(prefer_object_id, mask)
        candidates = [o.object_id for o in scene.of_type(object_type)]
        if not candidates and not prefer_object_id:
            raise SessionError(f"no object of type '{object_type}' in this scene")
        best: ObjectMask | None = None
        for object_id in candidates:
            if object_id in excluded:
                continue
            mask = self.sim.object_mask(object_id)
            if mask.any() and (best is None or mask.sum() > best.area):
                best = ObjectMask(object_id, mask)
        if best is None:
            other = ' other' if excluded & set(candidates) else ''
            raise SessionError(f"no{other} '{object_type}' is visible in the current frame")
        return best

    def expert_navigation(self, subgoal_index: int, displacement_cells: int,
                          random_horizon: bool, seed: int) -> ExpertRoute:
        """The expert's navigation from the current pose to a GotoLocation subgoal's pose."""
        from amslam_sim.expert import demonstrations as expert

        task = self._require_task()
        if displacement_cells < 0:
            raise SessionError('displacement_cells must be >= 0')
        try:
            plan = expert.navigation_to_subgoal(self.sim, task, subgoal_index,
                                                displacement_cells=displacement_cells,
                                                random_horizon=random_horizon, seed=seed)
        except SimError as error:
            raise SessionError(str(error)) from error
        if not plan.success or plan.goal is None:
            raise SessionError(plan.message)
        return self._route(plan.actions, plan.goal)

    def expert_route_to_action(self, action: str, object_id: str = '',
                               object_type: str = '') -> ExpertRoute:
        """The expert's navigation from the current pose to the cheapest pose from which
        ``action`` succeeds in the current state, on ``object_id`` or else on any instance of
        ``object_type``."""
        from amslam_sim.expert import demonstrations as expert

        self._require_task()
        scene = self.sim.scene
        if object_id:
            if object_id not in scene.objects:
                raise SessionError(f"unknown objectId '{object_id}'")
            candidates = [object_id]
        else:
            candidates = [o.object_id for o in scene.of_type(object_type)]
            if not candidates:
                raise SessionError(f"no object of type '{object_type}' in this scene")
        field = expert.distance_field(self.sim)
        found = expert.interaction_pose(self.sim, [(action, c) for c in candidates], None, field)
        if found is None:
            raise SessionError(f'no pose from which {action} {object_id or object_type} '
                               'can be done')
        goal, _ = found
        actions = expert.path_actions(field, self.sim.state.horizon_deg, goal)
        return self._route(tuple(actions), goal)

    @staticmethod
    def _route(actions: tuple[str, ...], goal: Pose) -> ExpertRoute:
        return ExpertRoute(tuple(actions), goal.i * GRID_M, goal.j * GRID_M, goal.rotation_deg,
                           goal.horizon_deg)
