"""Procedural scenes: a layout from its key, an arrangement from (split, seed), a start pose.

    scene = scene_for('train', 5)               # split scene
    scene = layout_scene('kitchen', 1000, 3)    # any training-space layout, arrangement seed 3
    info = start(sim, 'valid_unseen', 1)        # the scene, loaded into a Simulator
    info = start_layout(sim, 'kitchen', 3)      # a training-space layout, loaded

Deterministic: the same arguments give the same scene, bit for bit. See
:mod:`amslam_sim.scenes.splits` for the split table and the disjoint seed spaces.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from amslam_sim.errors import LayoutError, SceneIndexError, UnknownSplitError
from amslam_sim.scenes.furnish import Furnisher, LayoutFailedError
from amslam_sim.scenes.layout import FloorPlan
from amslam_sim.scenes.populate import populate
from amslam_sim.scenes.rooms import RECIPES, ROOM_CELLS, ROOM_HEIGHT_M
from amslam_sim.scenes.splits import (
    ROOM_TYPES,
    SPLITS,
    LayoutKey,
    arrangement_rng,
    layout_key,
    layout_rng,
)
from amslam_sim.world import navigation
from amslam_sim.world.geometry import GRID_M, HALF_CELL_M, Box
from amslam_sim.world.scene import Pose, Scene
from amslam_sim.world.scene_builder import SceneBuilder

if TYPE_CHECKING:
    from amslam_sim.simulator import SceneInfo, Simulator

MAX_ATTEMPTS = 60


def check_split(split: str, index: int) -> None:
    if split not in SPLITS:
        raise UnknownSplitError(f'unknown split {split!r}; known: {", ".join(SPLITS)}')
    if not isinstance(index, (int, np.integer)) or not 0 <= index < SPLITS[split]:
        raise SceneIndexError(f'index {index!r} out of range for split {split!r} '
                              f'(0..{SPLITS[split] - 1})')


def build_layout(key: LayoutKey) -> SceneBuilder:
    """Room, furniture, fixtures and clutter of a layout (no small objects yet)."""
    if key.room_type not in RECIPES:
        raise UnknownSplitError(f'unknown room type {key.room_type!r}; '
                                f'known: {", ".join(ROOM_TYPES)}')
    last = ''
    for attempt in range(MAX_ATTEMPTS):
        rng = layout_rng(key, attempt)
        lo, hi = ROOM_CELLS[key.room_type]
        nx, ny = int(rng.integers(lo, hi + 1)), int(rng.integers(lo, hi + 1))
        bounds = Box.of(-HALF_CELL_M, -HALF_CELL_M, 0.0, nx * GRID_M - HALF_CELL_M,
                        ny * GRID_M - HALF_CELL_M, ROOM_HEIGHT_M)
        name = f'{key.space}/{key.room_type}/{key.number}'
        builder = SceneBuilder(name, key.room_type, bounds, layout_key=(key.space, key.room_type,
                                                                         key.number))
        try:
            RECIPES[key.room_type](Furnisher(builder, FloorPlan(nx, ny), rng))
        except LayoutFailedError as e:
            last = str(e)
            continue
        return builder
    raise LayoutError(f'layout {key} did not fit in {MAX_ATTEMPTS} attempts ({last})')


def generate(key: LayoutKey, arrangement_space: str, seed: int) -> Scene:
    """The scene of a layout with the arrangement of (space, seed)."""
    scene = build_layout(key).build(Pose(0, 0, 0, 30))
    rng = arrangement_rng(arrangement_space, key, seed)
    populate(scene, rng)
    scene.agent_start = start_pose(scene, rng)
    return scene


def start_pose(scene: Scene, rng: np.random.Generator) -> Pose:
    """A random navigable cell of the largest connected free area, random rotation, horizon 30."""
    grid = navigation.navigable(scene)
    cells = np.argwhere(grid)
    if not len(cells):
        raise LayoutError(f'{scene.name}: no navigable cell')
    best = navigation.reachable(grid, (int(cells[0][0]), int(cells[0][1])))
    left = grid & ~best
    while left.any():
        i, j = (int(v) for v in np.argwhere(left)[0])
        comp = navigation.reachable(grid, (i, j))
        best = comp if comp.sum() > best.sum() else best
        left &= ~comp
    cells = np.argwhere(best)
    a, b = cells[int(rng.integers(len(cells)))]
    rot = int(rng.choice([0, 90, 180, 270]))
    return Pose(int(a) + scene.origin[0], int(b) + scene.origin[1], rot, 30)


def scene_for(split: str, index: int, seed: int = 0) -> Scene:
    """Scene ``index`` of a procedural split with arrangement ``seed``."""
    check_split(split, index)
    return generate(layout_key(split, int(index)), split, seed)


def layout_scene(room_type: str, number: int, seed: int = 0) -> Scene:
    """Training-space layout ``number`` (any integer) of a room type; numbers 0..26 are the
    train split's scenes of that type (same arrangement as train for the same seed)."""
    if room_type not in ROOM_TYPES:
        raise UnknownSplitError(f'unknown room type {room_type!r}; known: {", ".join(ROOM_TYPES)}')
    return generate(LayoutKey('train', room_type, int(number)), 'train', seed)


def start(sim: Simulator, split: str, index: int, seed: int = 0) -> SceneInfo:
    """Load procedural scene ``index`` of ``split`` ('train', 'valid_seen', 'valid_unseen',
    'test_unseen') into ``sim``; ``seed`` varies the arrangement of small objects and the start
    pose. Errors (unknown split, index out of range) leave ``sim`` as it was."""
    return sim.reset_scene(scene_for(split, index, seed), split, index, seed, copy=False)


def start_layout(sim: Simulator, room_type: str, number: int, seed: int = 0) -> SceneInfo:
    """Load training-space layout ``number`` of a room type (any integer; 0..26 are the train
    split's scenes of that type) into ``sim``: unlimited training layouts."""
    scene = layout_scene(room_type, number, seed)
    return sim.reset_scene(scene, 'train_layout', number, seed, copy=False)
