"""Speed of step + render: ``python -m amslam_sim.tools.sim_speed [--steps N]`` prints JSON.

Runs a fixed random navigation walk (MoveAhead / Rotate / Look, with the frame rendered after
every step, as an agent would) in one train scene of each room type at 300x300 and 128x128, with
the ``varied`` appearance (the default: materials, texture, lighting, sensor noise) and the
``flat`` one, alternating between them in the same run so that both see the same machine load,
then measures how the cost grows when extra boxes are added to a scene. The process is pinned to
one CPU core (``cpu`` in the output) where the OS allows it.

Top-level figures (``steps_per_s_300``: varied, ``flat_steps_per_s_300``, ``varied_over_flat_300``
and the 128 ones) are wall-clock rates; ``wall_time`` has them per room and ``cpu_time`` the
same from the thread's CPU time, which other processes on a shared machine do not inflate.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Iterator
from contextlib import contextmanager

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


def walk_seconds(sim: Simulator, steps: int, seed: int = 0) -> tuple[float, float]:
    """(wall, CPU) seconds of ``steps`` step() + observe() along a fixed random walk; every step
    changes the pose, so every observe() renders a new frame. CPU time is this thread's: what
    the walk costs one core, whatever else the machine runs."""
    rng = np.random.default_rng(seed)
    actions = [WALK[k] for k in rng.integers(len(WALK), size=steps)]
    sim.observe()
    t0, c0 = time.perf_counter(), time.thread_time()
    for a in actions:
        sim.step(_changing(sim, a))
        sim.observe()
    return time.perf_counter() - t0, time.thread_time() - c0


def walk_rate(sim: Simulator, steps: int, seed: int = 0) -> float:
    """Steps per wall-clock second along the walk of :func:`walk_seconds`."""
    return steps / walk_seconds(sim, steps, seed)[0]


APPEARANCES = ('varied', 'flat')
ROUNDS = 2  # alternations of the appearances per scene


def _fresh(size: int, appearance: str = 'varied') -> Simulator:
    cfg = SimConfig(width=size, height=size, max_steps=10**9, max_failures=10**9,
                    appearance=appearance)
    return Simulator(cfg)


def rate_for_size(size: int, steps: int) -> dict[str, dict[str, dict[str, float]]]:
    """Steps/s by clock ('wall', 'cpu'), appearance and room type: each scene walked ``ROUNDS``
    times per appearance, alternating, ``steps / ROUNDS`` steps each (total steps over total
    time)."""
    sims = {a: _fresh(size, a) for a in APPEARANCES}
    rates: dict[str, dict[str, dict[str, float]]] = {
        clock: {a: {} for a in APPEARANCES} for clock in ('wall', 'cpu')}
    per_round = max(1, steps // ROUNDS)
    for index in SCENES:
        seconds = {a: np.zeros(2) for a in APPEARANCES}
        for a in APPEARANCES:
            room = procedural.start(sims[a], 'train', index).room_type
        for k in range(ROUNDS):
            for a in APPEARANCES:
                seconds[a] += walk_seconds(sims[a], per_round, seed=k)
        for a in APPEARANCES:
            for clock, spent in zip(('wall', 'cpu'), seconds[a], strict=True):
                rates[clock][a][room] = round(ROUNDS * per_round / float(spent), 1)
    return rates


def _mean(rates: dict[str, float]) -> float:
    return round(float(np.mean(list(rates.values()))), 1)


def summary(rates: dict[str, dict[str, float]]) -> dict[str, object]:
    """Mean steps/s of each appearance over the rooms, their ratio, and the rooms."""
    varied, flat = _mean(rates['varied']), _mean(rates['flat'])
    return {'varied': varied, 'flat': flat, 'varied_over_flat': round(varied / flat, 3),
            'per_room': rates}


@contextmanager
def one_core() -> Iterator[int | None]:
    """Pin this process to one CPU (the lowest allowed) while inside; yields its number, or None
    where the OS does not support affinity. The previous affinity is restored on exit."""
    if not hasattr(os, 'sched_setaffinity'):
        yield None
        return
    before = os.sched_getaffinity(0)
    cpu = min(before)
    os.sched_setaffinity(0, {cpu})
    try:
        yield cpu
    finally:
        os.sched_setaffinity(0, before)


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
    with one_core() as pinned:
        r300, r128 = rate_for_size(300, args.steps), rate_for_size(128, args.steps)
        scaled = scaling(300, args.steps // 2)
    wall = {size: summary(r['wall']) for size, r in (('300', r300), ('128', r128))}
    cpu = {size: summary(r['cpu']) for size, r in (('300', r300), ('128', r128))}
    print(json.dumps({
        'steps_per_s_300': wall['300']['varied'], 'steps_per_s_128': wall['128']['varied'],
        'flat_steps_per_s_300': wall['300']['flat'], 'flat_steps_per_s_128': wall['128']['flat'],
        'varied_over_flat_300': wall['300']['varied_over_flat'],
        'varied_over_flat_128': wall['128']['varied_over_flat'],
        'cpu_time': cpu, 'wall_time': wall,
        'scaling_300': scaled,
        'steps': args.steps, 'cpu': pinned, 'python': platform.python_version(),
        'numpy': np.__version__,
    }, indent=2))


if __name__ == '__main__':
    main()
