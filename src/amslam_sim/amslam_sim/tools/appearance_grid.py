"""The picture of docs/appearance.md: the same views with the flat and the varied appearance.

    python -m amslam_sim.tools.appearance_grid [--out docs/img/appearance_grid.png]

One column per ALFRED train floor plan (a kitchen, a living room, a bedroom, a bathroom and a
second kitchen: the first trajectory of each), showing the frame just before the expert's first
interaction; the top row is rendered ``flat``, the bottom row ``varied``. Without ALFRED data
it falls back on procedural train rooms (the frame after a short fixed walk).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

from amslam_common.vocabulary import NAVIGATION_ACTIONS
from amslam_sim.alfred import data as alfred_data
from amslam_sim.render.topdown import write_png
from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.scene import Scene

FLOOR_PLANS = ('FloorPlan1', 'FloorPlan205', 'FloorPlan316', 'FloorPlan402', 'FloorPlan26')
LABEL_PX = 22


def alfred_views() -> list[tuple[str, Scene, tuple[str, ...], int]]:
    """(label, scene, navigation actions to the view, trajectory index) per floor plan."""
    from amslam_sim.alfred import replica

    provider = replica.provider()
    refs = provider.trajectory_refs('alfred_train')
    out = []
    for plan in FLOOR_PLANS:
        k = next((i for i, r in enumerate(refs) if r.floor_plan == plan), None)
        if k is None:
            raise ValueError(f'{plan} has no alfred_train trajectory')
        spec = provider.trajectory_episode(provider.store.trajectory(refs[k]), 'alfred_train', k)
        moves = []
        for act in spec.task.expert_actions:
            if act.action not in NAVIGATION_ACTIONS:
                break
            moves.append(act.action)
        out.append((plan, spec.scene, tuple(moves), k))
    return out


def procedural_views() -> list[tuple[str, Scene, tuple[str, ...], int]]:
    sim = Simulator()
    out: list[tuple[str, Scene, tuple[str, ...], int]] = []
    for index in (0, 27, 54, 81, 5):
        info = procedural.start(sim, 'train', index)
        out.append((info.name, sim.scene.copy(), ('RotateRight', 'LookDown'), index))
    return out


def render(scene: Scene, moves: tuple[str, ...], index: int, appearance: str,
           size: int) -> np.ndarray:
    """uint8 [size, size, 3]: the view after ``moves`` from the scene's start."""
    split = 'alfred_train' if scene.name.startswith('alfred') else 'train'
    sim = Simulator(SimConfig(width=size, height=size, appearance=appearance))
    sim.reset_scene(scene, split, index)
    for action in moves:
        sim.step(action)
    return sim.observe().rgb


def label(width: int, text: str) -> np.ndarray:
    strip = np.full((LABEL_PX, width, 3), 255, np.uint8)
    cv2.putText(strip, text, (4, LABEL_PX - 7), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1,
                cv2.LINE_AA)
    return strip


def grid(size: int = 200) -> np.ndarray:
    """uint8 [2 * (size + label) + label, columns * size, 3] RGB."""
    views = alfred_views() if alfred_data.has_data() else procedural_views()
    columns = []
    for name, scene, moves, index in views:
        tiles = [label(size, name.split('/')[-1])]
        for appearance in ('flat', 'varied'):
            tiles += [label(size, appearance), render(scene, moves, index, appearance, size)]
        columns.append(np.concatenate(tiles, axis=0))
    return np.concatenate(columns, axis=1)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--out', type=Path, default=Path('docs/img/appearance_grid.png'))
    parser.add_argument('--size', type=int, default=200, help='tile size in pixels')
    args = parser.parse_args(argv)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_png(args.out, grid(args.size))
    print(args.out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
