"""Recording one ALFRED trajectory for the perception dataset: pose groups of 3 frames each.

A *pose group* is one ``(x, y, r)`` seen at the zigzag's three horizons (15, 30 and 45 deg:
what the exploration's action augmentation shows the mapper at every visited pose), with the
ground-truth egocentric patch ``bool [21, 10, 7]`` at that pose
(:func:`amslam_sim.render.gt_semantic_map.local_patch`: the 20 large types' footprints and the
navigable grid, in the local predictor's layout) and ``seen`` ``bool [10, 7]``: the patch cells
that some pixel of the three frames hits. Groups come from the expert's replay (every distinct
``(x, y, r)`` it stands at, in the scene state of that moment) and from poses sampled uniformly
over the navigable cells and the four rotations of the starting scene. The horizon is set by
teleporting (:meth:`Simulator.set_agent_pose`), so the expert's own actions replay unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from amslam_common.objects import TYPE_NAMES
from amslam_common.vocabulary import NAVIGATION_ACTIONS
from amslam_sim.render.appearance import stable_seed
from amslam_sim.render.gt_semantic_map import (
    PATCH_DEPTH,
    PATCH_WIDTH,
    local_patch,
    semantic_raster,
)
from amslam_sim.simulator import Simulator
from amslam_sim.world import navigation
from amslam_sim.world.geometry import GRID_M
from amslam_sim.world.scene import Pose

HORIZONS: tuple[int, ...] = (15, 30, 45)
EXPERT, SAMPLED = 0, 1
_SIN = {0: 0, 90: 1, 180: 0, 270: -1}
_COS = {0: 1, 90: 0, 180: -1, 270: 0}
TYPE_INDEX = {name: k for k, name in enumerate(TYPE_NAMES)}


@dataclass
class Recording:
    """What one trajectory gave: frames (``rgb`` uint8 [S, S, 3], ``ids`` uint16 [S, S]), their
    group, and per group the pose ``(i, j, r)``, source (EXPERT / SAMPLED), expert step (-1 for
    sampled), ``patch`` bool [21, 10, 7] and ``seen`` bool [10, 7]; ``table``: instance id ->
    (objectId, type) of every instance seen; ``replayed``: expert actions that succeeded before
    the first failure (or all)."""

    rgb: list[np.ndarray] = field(default_factory=list)
    ids: list[np.ndarray] = field(default_factory=list)
    frame_group: list[int] = field(default_factory=list)
    frame_horizon: list[int] = field(default_factory=list)
    pose: list[tuple[int, int, int]] = field(default_factory=list)
    source: list[int] = field(default_factory=list)
    expert_step: list[int] = field(default_factory=list)
    patch: list[np.ndarray] = field(default_factory=list)
    seen: list[np.ndarray] = field(default_factory=list)
    table: dict[int, tuple[str, str]] = field(default_factory=dict)
    replayed: int = 0


def seen_cells(points: np.ndarray, i: int, j: int, rotation_deg: int) -> np.ndarray:
    """bool [10, 7]: patch cells (of an agent at cell (i, j) facing ``rotation_deg``) holding
    one of the world points ``[K, 3]`` (metres), a point's cell being its nearest grid cell."""
    r = rotation_deg % 360
    s, c = _SIN[r], _COS[r]
    di = np.rint(points[:, 0] / GRID_M).astype(np.int64) - i
    dj = np.rint(points[:, 1] / GRID_M).astype(np.int64) - j
    row = PATCH_DEPTH - 1 - (di * s + dj * c)
    col = PATCH_WIDTH // 2 + (di * c - dj * s)
    ok = (row >= 0) & (row < PATCH_DEPTH) & (col >= 0) & (col < PATCH_WIDTH)
    out = np.zeros(PATCH_DEPTH * PATCH_WIDTH, dtype=bool)
    out[row[ok] * PATCH_WIDTH + col[ok]] = True
    return out.reshape(PATCH_DEPTH, PATCH_WIDTH)


class TrajectoryRecorder:
    """Records the pose groups of one episode in a simulator (see the module docstring)."""

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        self.out = Recording()
        self._raster: tuple[int, np.ndarray] | None = None

    def group(self, i: int, j: int, r: int, source: int, step: int) -> None:
        """The three zigzag frames at cell (i, j) facing r, then the pose as it was (nothing
        when the cell is not navigable now)."""
        sim, out = self.sim, self.out
        grid, origin = sim.navigable_grid()
        if not navigation.is_free(grid, origin, i, j):
            return
        before = sim.state
        g = len(out.pose)
        seen = np.zeros((PATCH_DEPTH, PATCH_WIDTH), dtype=bool)
        every = np.ones((sim.config.height, sim.config.width), dtype=bool)
        for h in HORIZONS:
            sim.set_agent_pose(Pose(i, j, r, h))
            obs = sim.observe()
            out.rgb.append(obs.rgb)
            out.ids.append(obs.instance_ids.astype(np.uint16))
            out.frame_group.append(g)
            out.frame_horizon.append(h)
            seen |= seen_cells(sim.renderer.world_points(sim.camera_pose(), obs.depth, every),
                               i, j, r)
        out.pose.append((i, j, r))
        out.source.append(source)
        out.expert_step.append(step)
        out.patch.append(local_patch(self._semantic_raster(), sim.scene.origin, i, j, r))
        out.seen.append(seen)
        bi, bj = before.cell
        sim.set_agent_pose(Pose(bi, bj, before.rotation_deg, before.horizon_deg))

    def _semantic_raster(self) -> np.ndarray:
        version = self.sim.scene.version
        if self._raster is None or self._raster[0] != version:
            grid, _ = self.sim.navigable_grid()
            self._raster = (version, semantic_raster(self.sim.scene, grid))
        return self._raster[1]

    def note_instances(self) -> None:
        for iid, info in self.sim.instance_table().items():
            self.out.table.setdefault(iid, (info.object_id, info.object_type))


def sampled_poses(sim: Simulator, n: int, rng: np.random.Generator) -> list[tuple[int, int, int]]:
    """n poses (i, j, r) uniformly over the navigable cells and the four rotations."""
    grid, origin = sim.navigable_grid()
    free = np.argwhere(grid)
    if not len(free) or n <= 0:
        return []
    picks = free[rng.integers(len(free), size=n)]
    rotations = rng.integers(4, size=n) * 90
    return [(int(a + origin[0]), int(b + origin[1]), int(r))
            for (a, b), r in zip(picks, rotations, strict=True)]


def record(sim: Simulator, actions: list[tuple[str, str]], n_sampled: int,
           key: tuple[Any, ...]) -> Recording:
    """Record an episode already reset in ``sim``: ``n_sampled`` sampled groups (drawn with a
    generator seeded by ``key``), then the expert's ``actions`` [(action, objectId)] with a
    group at every new (x, y, r), up to the first failed action."""
    rec = TrajectoryRecorder(sim)
    rec.note_instances()
    rng = np.random.default_rng(stable_seed('dataset-poses', *key))
    for i, j, r in sampled_poses(sim, n_sampled, rng):
        rec.group(i, j, r, SAMPLED, -1)
    visited: set[tuple[int, int, int]] = set()
    for step, (action, object_id) in enumerate([*actions, ('', '')]):
        s = sim.state
        here = (s.cell[0], s.cell[1], s.rotation_deg)
        if here not in visited:
            visited.add(here)
            rec.group(*here, EXPERT, step)
        if not action or not _act(sim, action, object_id):
            break
        rec.out.replayed += 1
    rec.note_instances()
    return rec.out


def _act(sim: Simulator, action: str, object_id: str) -> bool:
    if action in NAVIGATION_ACTIONS:
        return sim.step(action).success
    if object_id not in sim.scene.objects:
        return False
    mask = sim.object_mask(object_id)
    return bool(mask.any()) and sim.step(action, mask).success
