"""The simulator: a scene, the agent in it, ALFRED's actions, and egocentric observations.

    sim = Simulator(SimConfig())
    info = procedural.start(sim, 'train', 0)   # amslam_sim.scenes.procedural
    obs = sim.observe()                      # rgb [H, W, 3] uint8, depth [H, W] float32 (m),
                                             # instance_ids [H, W] int32
    result = sim.step('MoveAhead')           # StepResult(success, message, state, ...)
    mask = sim.object_mask('Fridge|...')     # bool [H, W] in the current frame
    result = sim.step('OpenObject', mask)

Bad input (an unknown action, a missing / wrong-shape / non-bool / empty mask, a step after the
episode ended) returns a StepResult with ``error`` set and changes nothing (no step counted).
A failed action (blocked move, bad interact mask, ...) counts as a step and as a failure.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amslam_common.vocabulary import INTERACTION_ACTIONS, NAVIGATION_ACTIONS
from amslam_sim.actions.interaction import Context, interact
from amslam_sim.errors import SimError
from amslam_sim.render.appearance import Appearance, add_sensor_noise, check_appearance
from amslam_sim.render.drawlist import pack
from amslam_sim.render.renderer import (
    CameraConfig,
    CameraPose,
    PackedScene,
    RenderedFrame,
    Renderer,
)
from amslam_sim.world import navigation
from amslam_sim.world.agent import AgentPose, AgentState
from amslam_sim.world.geometry import GRID_M, HALF_CELL_M
from amslam_sim.world.scene import Pose, Scene

ACTIONS: tuple[str, ...] = (*NAVIGATION_ACTIONS, *INTERACTION_ACTIONS)


class StepError:
    """Codes of :attr:`StepResult.error` (bad input: nothing changed, no step counted)."""

    UNKNOWN_ACTION = 'unknown_action'
    BAD_MASK = 'bad_mask'
    EMPTY_MASK = 'empty_mask'
    EPISODE_DONE = 'episode_done'
    NO_SCENE = 'no_scene'


@dataclass(frozen=True)
class SimConfig:
    """Simulator settings (the paper's / ALFRED's values as defaults).

    ``appearance``: ``'varied'`` (materials per instance, per-scene light, sensor noise:
    :mod:`amslam_sim.render.appearance`) or ``'flat'`` (one flat colour per type, no noise).
    """

    width: int = 300
    height: int = 300
    fov_deg: float = 60.0
    eye_height_m: float = 1.5
    visibility_distance_m: float = 1.5
    max_steps: int = 1000
    max_failures: int = 10
    start_horizon_deg: int = 30
    horizon_min_deg: int = -30
    horizon_max_deg: int = 60
    horizon_step_deg: int = 15
    appearance: str = 'varied'

    def __post_init__(self) -> None:
        check_appearance(self.appearance)

    @property
    def camera(self) -> CameraConfig:
        return CameraConfig(self.width, self.height, self.fov_deg, self.eye_height_m)


@dataclass(frozen=True)
class SceneInfo:
    """What a reset produced."""

    name: str
    split: str
    index: int
    seed: int
    room_type: str
    size_m: tuple[float, float]
    n_objects: int
    agent_start: Pose


@dataclass(frozen=True)
class StepResult:
    success: bool
    message: str
    state: AgentState
    action: str
    target: str | None = None
    error: str | None = None


@dataclass(frozen=True)
class Observation:
    """Egocentric frame: rgb uint8 [H, W, 3]; depth float32 [H, W] planar metres; instance_ids
    int32 [H, W] (see :meth:`Simulator.instance_table`)."""

    rgb: np.ndarray
    depth: np.ndarray
    instance_ids: np.ndarray


@dataclass(frozen=True)
class InstanceInfo:
    object_id: str
    object_type: str


@dataclass
class Snapshot:
    """Everything that changes during an episode (for planning: restore to try again)."""

    scene: Scene
    pose: AgentPose
    held: str | None
    steps: int
    failures: int
    done_reason: str
    info: SceneInfo | None = None


@dataclass
class _Episode:
    pose: AgentPose
    held: str | None = None
    steps: int = 0
    failures: int = 0
    done_reason: str = ''
    cache: dict = field(default_factory=dict)


class Simulator:
    """ALFRED-style household simulator over the project's own world model and renderer."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self.renderer = Renderer(self.config.camera)
        self._scene: Scene | None = None
        self._ep: _Episode | None = None
        self.info: SceneInfo | None = None

    # -- resets ---------------------------------------------------------------------------------
    def reset_scene(self, scene: Scene, split: str = 'external', index: int = 0,
                    seed: int = 0, copy: bool = True) -> SceneInfo:
        """Start an episode in ``scene`` (a copy of it, unless ``copy`` is False and the caller
        hands the scene over). Scenes come from the layers above: procedural rooms
        (:func:`amslam_sim.scenes.procedural.start`), the benchmark's tasks, the ALFRED replica."""
        return self._start(scene.copy() if copy else scene, split, index, seed)

    def _start(self, scene: Scene, split: str, index: int, seed: int) -> SceneInfo:
        s = scene.agent_start
        self._scene = scene
        pose = AgentPose(s.i, s.j, s.rotation_deg % 360, self.config.start_horizon_deg)
        self._ep = _Episode(pose)
        lo, hi = scene.shell.bounds.lo, scene.shell.bounds.hi
        self.info = SceneInfo(scene.name, split, index, seed, scene.room_type,
                              (hi[0] - lo[0], hi[1] - lo[1]), len(scene.objects), s)
        return self.info

    # -- access ---------------------------------------------------------------------------------
    @property
    def scene(self) -> Scene:
        """The live world model (treat as read-only; use snapshot() to experiment)."""
        if self._scene is None:
            raise SimError('no scene loaded: call reset() first')
        return self._scene

    @property
    def _episode(self) -> _Episode:
        if self._ep is None:
            raise SimError('no scene loaded: call reset() first')
        return self._ep

    @property
    def state(self) -> AgentState:
        ep = self._episode
        x, y = ep.pose.xy
        held_type = self.scene.get(ep.held).object_type if ep.held else None
        return AgentState(x, y, ep.pose.rotation_deg, ep.pose.horizon_deg, ep.held, held_type,
                          ep.steps, ep.failures, bool(ep.done_reason), ep.done_reason)

    def camera_pose(self) -> CameraPose:
        x, y = self._episode.pose.xy
        p = self._episode.pose
        return CameraPose(x, y, self.config.eye_height_m, p.rotation_deg, p.horizon_deg)

    def navigable_grid(self) -> tuple[np.ndarray, tuple[int, int]]:
        """(bool [ni, nj], origin cell): cells the agent may stand in now."""
        grid = self._cached('nav', self.scene.version, lambda: navigation.navigable(self.scene))
        return grid, self.scene.origin

    def _cached(self, name: str, key: object, make: Callable[[], Any]) -> Any:
        """One cached value per name, recomputed when its key changes."""
        cache = self._episode.cache
        if name not in cache or cache[name][0] != key:
            cache[name] = (key, make())
        return cache[name][1]

    # -- observations ---------------------------------------------------------------------------
    def appearance(self) -> Appearance | None:
        """The episode's varied look (None with ``appearance='flat'``), a function of the
        reset's (split, index, seed) and the scene's name."""
        if self.config.appearance == 'flat' or self.info is None:
            return None
        i = self.info
        return self._cached('appearance', (i.split, i.index, i.seed, i.name),
                            lambda: Appearance.for_episode(i.split, i.index, i.seed, i.name))

    def _packed(self) -> PackedScene:
        return self._cached('pack', self.scene.version,
                            lambda: pack(self.scene, self.appearance()))

    def _frame(self) -> RenderedFrame:
        pose = self.camera_pose()
        return self._cached('frame', (self.scene.version, pose),
                            lambda: self.renderer.render(self._packed(), pose))

    def observe(self) -> Observation:
        """The current frame; with the varied appearance its RGB carries sensor noise, fixed by
        the episode (appearance seed), the step count and the camera pose (frames taken at one
        step from poses set with :meth:`set_agent_pose` get their own noise)."""
        f = self._frame()
        look = self.appearance()
        if look is None:
            return Observation(f.rgb, f.depth, f.instance_ids)
        steps, pose = self._episode.steps, self.camera_pose()
        rgb = self._cached('noisy', (self.scene.version, pose, steps), lambda: add_sensor_noise(
            f.rgb, look.seed, steps, pose.x, pose.y, pose.rotation_deg, pose.horizon_deg))
        return Observation(rgb, f.depth, f.instance_ids)

    def instance_table(self) -> dict[int, InstanceInfo]:
        """Instance id -> (objectId, type) for every object of the scene (oracle use)."""
        return {o.instance_id: InstanceInfo(o.object_id, o.object_type)
                for o in self.scene.objects.values()}

    def object_mask(self, object_id: str) -> np.ndarray:
        """bool [H, W]: pixels of the object in the current frame (all False if not seen)."""
        iid = self.scene.get(object_id).instance_id
        return self._frame().instance_ids == iid

    def visible_objects(self, max_distance_m: float | None = None) -> dict[str, float]:
        """objectId -> horizontal metres from the agent to its nearest visible pixel, for objects
        seen within the distance (default: the visibility distance: what the agent can touch)."""
        limit = self.config.visibility_distance_m if max_distance_m is None else max_distance_m
        f = self._frame()
        ids = f.instance_ids.ravel()
        best = np.full(int(ids.max()) + 1, np.inf)
        np.minimum.at(best, ids, f.reach.ravel())
        by_iid = self.scene.by_instance()
        return {by_iid[int(i)].object_id: float(best[i])
                for i in np.flatnonzero(best <= limit) if int(i) in by_iid}

    def object_metadata(self) -> list[dict[str, object]]:
        """ALFRED-like metadata of every object: objectId, objectType, states, parentReceptacles,
        receptacleObjectIds, position (box centre, world metres x, y, z), bbox, visible (within
        the visibility distance in the current frame)."""
        visible = self.visible_objects()
        out = []
        for obj in self.scene.objects.values():
            meta = obj.states()
            b = obj.bbox
            meta.update(position=b.centre, bbox=(b.lo, b.hi), visible=obj.object_id in visible,
                        receptacleObjectIds=[c.object_id for c in self.scene.children(
                            obj.object_id)])
            out.append(meta)
        return out

    def interaction_poses(self, object_id: str, limit: int = 1,
                          min_pixels: int = 1) -> list[Pose]:
        """Poses reachable from the agent's cell from which the object can be interacted with
        (visible within the visibility distance, outside its door sweep); see reachability."""
        from amslam_sim.actions.reachability import interaction_poses

        p = self._episode.pose
        return interaction_poses(self.scene, self.renderer, object_id,
                                 self.config.visibility_distance_m, limit, min_pixels,
                                 start=(p.i, p.j), packed=self._packed())

    def topdown(self, cell_px: int = 16) -> np.ndarray:
        """Top-down debug image (uint8 [H, W, 3] RGB): navigable cells, objects, agent arrow."""
        from amslam_sim.render.topdown import draw

        grid, origin = self.navigable_grid()
        return draw(self.scene, grid, origin, self._episode.pose, cell_px)

    # -- snapshots ------------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        ep = self._episode
        return Snapshot(self.scene.copy(), AgentPose(**vars(ep.pose)), ep.held, ep.steps,
                        ep.failures, ep.done_reason, self.info)

    def restore(self, snap: Snapshot) -> None:
        self._scene = snap.scene.copy()
        self._ep = _Episode(AgentPose(**vars(snap.pose)), snap.held, snap.steps, snap.failures,
                            snap.done_reason)
        self.info = snap.info

    def set_agent_pose(self, pose: Pose) -> None:
        """Teleport (a tool for planners and tests, not an action: nothing is counted)."""
        grid, origin = self.navigable_grid()
        if not navigation.is_free(grid, origin, pose.i, pose.j):
            raise SimError(f'cell ({pose.i}, {pose.j}) is not navigable')
        if pose.rotation_deg % 90 or not self._horizon_ok(pose.horizon_deg):
            raise SimError(f'bad rotation / horizon {pose.rotation_deg} / {pose.horizon_deg}')
        self._episode.pose = AgentPose(pose.i, pose.j, pose.rotation_deg % 360, pose.horizon_deg)

    def _horizon_ok(self, h: int) -> bool:
        c = self.config
        return c.horizon_min_deg <= h <= c.horizon_max_deg and h % c.horizon_step_deg == 0

    # -- stepping -------------------------------------------------------------------------------
    def step(self, action: str, mask: np.ndarray | None = None) -> StepResult:
        """Execute one action. Interaction actions need a bool [H, W] mask."""
        if self._ep is None:
            return self._reject(action, StepError.NO_SCENE, 'no scene loaded: call reset() first')
        why = self._validate(action, mask)
        if why is not None:
            return self._reject(action, *why)
        if action in NAVIGATION_ACTIONS:
            ok, message, target = (*self._navigate(action), None)
        else:
            outcome = interact(self._context(), action, mask)  # type: ignore[arg-type]
            ok, message, target = outcome.success, outcome.message, outcome.target
            if ok and action == 'PickupObject':
                self._ep.held = target
            elif ok and action == 'PutObject':
                self._ep.held = None
        self._count(ok)
        return StepResult(ok, message, self.state, action, target)

    def _reject(self, action: str, code: str, message: str) -> StepResult:
        state = self.state if self._ep is not None else None
        return StepResult(False, message, state, action, None, code)  # type: ignore[arg-type]

    def _validate(self, action: str, mask: np.ndarray | None) -> tuple[str, str] | None:
        ep = self._episode
        if ep.done_reason:
            return StepError.EPISODE_DONE, f'the episode has ended ({ep.done_reason}); reset first'
        if action not in ACTIONS:
            return StepError.UNKNOWN_ACTION, (f'unknown action {action!r}; known: '
                                              f'{", ".join(ACTIONS)}')
        if action in NAVIGATION_ACTIONS:
            return None
        shape = (self.config.height, self.config.width)
        if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != shape:
            got = ('no mask' if mask is None else
                   f'{type(mask).__name__} {getattr(mask, "dtype", "")} '
                   f'{getattr(mask, "shape", "")}')
            return StepError.BAD_MASK, f'{action} needs a bool mask of shape {shape}, got {got}'
        if not mask.any():
            return StepError.EMPTY_MASK, f'{action} got an empty mask'
        return None

    def _count(self, ok: bool) -> None:
        ep, cfg = self._episode, self.config
        ep.steps += 1
        ep.failures += 0 if ok else 1
        if ep.failures >= cfg.max_failures:
            ep.done_reason = 'max_failures'
        elif ep.steps >= cfg.max_steps:
            ep.done_reason = 'max_steps'

    def _navigate(self, action: str) -> tuple[bool, str]:
        p, cfg = self._episode.pose, self.config
        if action == 'MoveAhead':
            return self._move_ahead()
        if action in ('RotateLeft', 'RotateRight'):
            p.rotation_deg = p.turned(-90 if action == 'RotateLeft' else 90)
            return True, f'rotated to {p.rotation_deg} deg'
        step = -cfg.horizon_step_deg if action == 'LookUp' else cfg.horizon_step_deg
        new = p.horizon_deg + step
        if not cfg.horizon_min_deg <= new <= cfg.horizon_max_deg:
            limit = cfg.horizon_min_deg if step < 0 else cfg.horizon_max_deg
            return False, f'cannot {action}: horizon {p.horizon_deg} deg is at the limit {limit}'
        p.horizon_deg = new
        return True, f'horizon {new} deg'

    def _move_ahead(self) -> tuple[bool, str]:
        p = self._episode.pose
        i, j = p.ahead()
        grid, origin = self.navigable_grid()
        if navigation.is_free(grid, origin, i, j):
            p.i, p.j = i, j
            return True, f'moved to cell ({i}, {j})'
        return False, f'MoveAhead blocked: cell ({i}, {j}) ahead is {self._blocker(i, j)}'

    def _blocker(self, i: int, j: int) -> str:
        scene = self.scene
        if not navigation.is_free(scene.floor, scene.origin, i, j):
            return 'outside the room (wall)'
        x, y, h = i * GRID_M, j * GRID_M, HALF_CELL_M
        x0, y0, x1, y1 = x - h, y - h, x + h, y + h
        for obj in scene.objects.values():
            if obj.blocks_floor and obj.parent is None and not obj.is_picked_up and any(
                    b.overlaps_xy(x0, y0, x1, y1, 1e-3) and b.lo[2] < navigation.AGENT_HEIGHT_M
                    for b in obj.boxes):
                return f'occupied by {obj.object_id}' + (' (open)' if obj.is_open else '')
        return 'not navigable'

    def _context(self) -> Context:
        f = self._frame()
        pose = self.camera_pose()
        return Context(self.scene, f, self._episode.pose.xy, self._episode.held,
                       self.config.visibility_distance_m,
                       points=lambda sel: self.renderer.world_points(pose, f.depth, sel))
