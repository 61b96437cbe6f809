"""Top-down debug picture: navigable cells, objects coloured by type, the agent's pose arrow.

North is up, east to the right; ``cell_px`` pixels per 0.25 m cell. Objects are drawn lowest
first, so what stands on a table covers the table; hidden objects (held, in closed receptacles)
are not drawn.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from amslam_sim.render.drawlist import drawn_objects
from amslam_sim.world.agent import AgentPose
from amslam_sim.world.catalogue import colour
from amslam_sim.world.geometry import GRID_M, HALF_CELL_M, heading
from amslam_sim.world.scene import Scene

NAVIGABLE_RGB = (235, 235, 235)
BLOCKED_RGB = (175, 175, 175)
OUTSIDE_RGB = (60, 60, 60)
AGENT_RGB = (220, 30, 30)


def draw(scene: Scene, grid: np.ndarray, origin: tuple[int, int], pose: AgentPose | None,
         cell_px: int = 16) -> np.ndarray:
    """uint8 [H, W, 3] RGB picture of the room."""
    lo, hi = scene.shell.bounds.lo, scene.shell.bounds.hi
    scale = cell_px / GRID_M

    def px(x: float, y: float) -> tuple[int, int]:
        return round((x - lo[0]) * scale), round((hi[1] - y) * scale)

    w, h = px(hi[0], lo[1])
    img = np.full((h, w, 3), OUTSIDE_RGB, dtype=np.uint8)
    for (a, b), free in np.ndenumerate(scene.floor):
        if free:
            x, y = (a + origin[0]) * GRID_M, (b + origin[1]) * GRID_M
            rgb = NAVIGABLE_RGB if grid[a, b] else BLOCKED_RGB
            p0, p1 = px(x - HALF_CELL_M, y + HALF_CELL_M), px(x + HALF_CELL_M, y - HALF_CELL_M)
            cv2.rectangle(img, p0, (p1[0] - 1, p1[1] - 1), rgb, -1)
    boxes = [(box, o.object_type) for o in drawn_objects(scene) for box in o.boxes]
    for box, object_type in sorted(boxes, key=lambda bt: bt[0].hi[2]):
        p0, p1 = px(box.lo[0], box.hi[1]), px(box.hi[0], box.lo[1])
        cv2.rectangle(img, p0, (max(p0[0], p1[0] - 1), max(p0[1], p1[1] - 1)),
                      colour(object_type), -1)
        cv2.rectangle(img, p0, (max(p0[0], p1[0] - 1), max(p0[1], p1[1] - 1)), (40, 40, 40), 1)
    if pose is not None:
        _agent(img, px, pose, cell_px)
    return img


def _agent(img: np.ndarray, px: Callable[[float, float], tuple[int, int]], pose: AgentPose,
           cell_px: int) -> None:
    x, y = pose.xy
    di, dj = heading(pose.rotation_deg)
    c = px(x, y)
    tip = px(x + di * GRID_M * 0.9, y + dj * GRID_M * 0.9)
    cv2.circle(img, c, max(2, cell_px // 3), AGENT_RGB, -1)
    cv2.arrowedLine(img, c, tip, AGENT_RGB, max(1, cell_px // 8), tipLength=0.4)


def write_png(path: str | Path, rgb: np.ndarray) -> None:
    """Write an RGB uint8 image as PNG."""
    if not cv2.imwrite(str(path), cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)):
        raise OSError(f'could not write {path}')
