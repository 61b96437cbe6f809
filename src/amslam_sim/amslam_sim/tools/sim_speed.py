"""Speed of step + render: ``python -m amslam_sim.tools.sim_speed [--steps N]`` prints JSON.

Runs a fixed random navigation walk (MoveAhead / Rotate / Look, with the frame rendered after
every step, as an agent would) in one train scene of each room type at 300x300 and 128x128,
then measures how the cost grows when extra boxes are added to a scene.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator
from amslam_sim.world.geometry import Box
from amslam_sim.world.scene import SceneObject

WALK = ('MoveAhead', 'MoveAhead', 'MoveAhead', 'RotateLeft', 'RotateRight', 'LookUp',
        'LookDown')
SCENES = (0, 27, 54, 81)  # one train scene per room type


def _changing(sim: Simulator, action: str) -> str:
    """The action, or one that changes the view when it would fail (so every frame is new)."""
    s, cfg = sim.state, sim.config
    if action == 'MoveAhead':
        grid, origin = sim.navigable_grid()
        di, dj = {0: (0, 1), 90: (1, 0), 180: (0, -1), 270: (-1, 0)}[s.rotation_deg]
        a, b = s.cell[0] + di - origin[0], s.cell[1] + dj - origin[1]
        free = 0 <= a < grid.shape[0] and 0 <= b < grid.shape[1] and grid[a, b]
        return action if free else 'RotateRight'
    if action == 'LookUp' and s.horizon_deg <= cfg.horizon_min_deg:
        return 'LookDown'
    if action == 'LookDown' and s.horizon_deg >= cfg.horizon_max_deg:
        return 'LookUp'
    return action


def walk_rate(sim: Simulator, steps: int, seed: int = 0) -> float:
    """Steps per second of step() + observe() along a fixed random walk; every step changes the
    pose, so every observe() renders a new frame."""
    rng = np.random.default_rng(seed)
    actions = [WALK[k] for k in rng.integers(len(WALK), size=steps)]
    sim.observe()
    t0 = time.perf_counter()
    for a in actions:
        sim.step(_changing(sim, a))
        sim.observe()
    return steps / (time.perf_counter() - t0)


def _fresh(size: int) -> Simulator:
    cfg = SimConfig(width=size, height=size, max_steps=10**9, max_failures=10**9)
    return Simulator(cfg)


def rate_for_size(size: int, steps: int) -> dict[str, float]:
    sim, rates = _fresh(size), {}
    for index in SCENES:
        info = procedural.start(sim, 'train', index)
        rates[info.room_type] = round(walk_rate(sim, steps), 1)
    return rates


def add_boxes(sim: Simulator, n: int, seed: int = 0) -> None:
    """Scatter n small free-floating boxes (30 cm above the floor) over the room."""
    rng = np.random.default_rng(seed)
    lo, hi = sim.scene.shell.bounds.lo, sim.scene.shell.bounds.hi
    for k in range(n):
        x, y = rng.uniform(lo[0] + 0.2, hi[0] - 0.2), rng.uniform(lo[1] + 0.2, hi[1] - 0.2)
        box = Box.of(x - 0.05, y - 0.05, 0.3, x + 0.05, y + 0.05, 0.4)
        sim.scene.add(SceneObject(f'Apple|bench|{k}', 'Apple', shape=[box]))


def scaling(size: int, steps: int) -> list[dict[str, float]]:
    out = []
    for extra in (0, 50, 100, 200):
        sim = _fresh(size)
        procedural.start(sim, 'train', SCENES[0])
        add_boxes(sim, extra)
        n_boxes = len(sim._packed().ids)
        out.append({'extra_boxes': extra, 'boxes': n_boxes,
                    'steps_per_s': round(walk_rate(sim, steps), 1)})
    return out


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument('--steps', type=int, default=300, help='steps per scene and size')
    args = p.parse_args(argv)
    r300, r128 = rate_for_size(300, args.steps), rate_for_size(128, args.steps)
    print(json.dumps({
        'steps_per_s_300': round(float(np.mean(list(r300.values()))), 1),
        'steps_per_s_128': round(float(np.mean(list(r128.values()))), 1),
        'per_room_300': r300, 'per_room_128': r128,
        'scaling_300': scaling(300, args.steps // 2),
        'steps': args.steps, 'python': platform.python_version(), 'numpy': np.__version__,
    }, indent=2))


if __name__ == '__main__':
    main()
