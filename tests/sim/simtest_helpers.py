"""Small hand-built scenes for the simulator tests (helpers, not tests)."""

from __future__ import annotations

import numpy as np

from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.geometry import Box
from amslam_sim.world.scene import Pose, Scene
from amslam_sim.world.scene_builder import SceneBuilder


def room(nx: int = 16, ny: int = 16, height: float = 2.6,
         room_type: str = 'kitchen') -> SceneBuilder:
    """An empty room of nx x ny cells; cell (i, j) is centred at (0.25 i, 0.25 j)."""
    bounds = Box.of(-0.125, -0.125, 0.0, nx * 0.25 - 0.125, ny * 0.25 - 0.125, height)
    return SceneBuilder('test', room_type, bounds)


def cells(i0: int, j0: int, i1: int, j1: int) -> tuple[float, float, float, float]:
    """Footprint of cells [i0, i1) x [j0, j1), inset 5 mm."""
    return (i0 * 0.25 - 0.12, j0 * 0.25 - 0.12, i1 * 0.25 - 0.13, j1 * 0.25 - 0.13)


def start(scene: Scene | SceneBuilder, pose: Pose, **config: object) -> Simulator:
    if isinstance(scene, SceneBuilder):
        scene = scene.build(pose)
    sim = Simulator(SimConfig(**config))  # type: ignore[arg-type]
    sim.reset_scene(scene)
    sim.set_agent_pose(pose)
    return sim


def mask_of(sim: Simulator, object_id: str) -> np.ndarray:
    m = sim.object_mask(object_id)
    assert m.any(), f'{object_id} is not in view'
    return m
