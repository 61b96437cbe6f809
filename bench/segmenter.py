"""Segmenter benchmark: time per 300 x 300 frame on one core, resize to the model's input and
masks back at 300 x 300 included.

    .venv/bin/python bench/segmenter.py [--checkpoint PATH] [--frames 200] [--threads 1]

Frames are rendered by the simulator (varied appearance, 300 x 300, procedural train layouts of
the four room types, the agent turning and looking around). Prints one JSON object: per frame
``Segmenter.detect`` (resize, network, instances, masks at 300 x 300) p50 / p90 / mean in wall
time and in the thread's CPU time (on a loaded machine the wall time includes waiting for a
core), the parts alone, and the instances per frame. Target: <= 20 ms per frame on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import numpy as np
import torch

from amslam_mapping.segmenter.inference import Segmenter
from amslam_mapping.segmenter.postprocess import resize_labels
from amslam_sim.scenes import procedural
from amslam_sim.simulator import SimConfig, Simulator

SIZE = 300
WALK = ('LookDown', 'RotateRight', 'MoveAhead', 'RotateRight', 'LookDown', 'MoveAhead',
        'RotateLeft', 'LookUp', 'MoveAhead', 'RotateLeft')


def frames(count: int) -> list[np.ndarray]:
    """``count`` simulator frames ``uint8 [300, 300, 3]`` (fewer distinct ones, cycled)."""
    sim = Simulator(SimConfig(width=SIZE, height=SIZE))
    out: list[np.ndarray] = []
    for k, room in enumerate(procedural.ROOM_TYPES):
        procedural.start_layout(sim, room, k)
        for action in WALK:
            sim.step(action)
            out.append(sim.observe().rgb.copy())
    return [out[k % len(out)] for k in range(count)]


def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values) * 1000.0
    return {'p10_ms': round(float(np.percentile(a, 10)), 3),
            'p50_ms': round(float(np.percentile(a, 50)), 3),
            'p90_ms': round(float(np.percentile(a, 90)), 3), 'mean_ms': round(float(a.mean()), 3)}


def run(checkpoint: str, count: int, threads: int) -> dict[str, Any]:
    torch.set_num_threads(threads)
    seg = Segmenter.load(checkpoint or None)
    images = frames(count)
    for rgb in images[:10]:  # warm-up
        seg.detect(rgb)
    wall, cpu, parts, found = [], [], {'resize': [], 'network': [], 'instances': [],
                                       'masks': []}, []
    for rgb in images:
        t0, c0 = time.perf_counter(), time.thread_time()
        dets = seg.detect(rgb)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        found.append(len(dets))
        c = time.thread_time()
        small = seg.prepare(rgb)
        parts['resize'].append(time.thread_time() - c)
        c = time.thread_time()
        maps = seg.maps(small[None])
        parts['network'].append(time.thread_time() - c)
        c = time.thread_time()
        inst, _ = seg.instances(maps)
        parts['instances'].append(time.thread_time() - c)
        c = time.thread_time()
        labels = resize_labels(inst.labels, SIZE, SIZE)
        _ = [labels == i.label for i in inst.instances]
        parts['masks'].append(time.thread_time() - c)
    return {'what': f'Segmenter.detect on one {SIZE}x{SIZE} frame (resize to '
                    f'{seg.size}x{seg.size}, network, instances, masks at {SIZE}x{SIZE})',
            'checkpoint': seg.source, 'frames': count, 'torch_threads': torch.get_num_threads(),
            'wall': _stats(wall), 'cpu': _stats(cpu),
            'cpu_parts': {k: _stats(v) for k, v in parts.items()},
            'instances_per_frame': round(float(np.mean(found)), 1),
            'load_average': [round(v, 2) for v in os.getloadavg()], 'cpus': os.cpu_count(),
            'target_ms': 20.0}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--checkpoint', default='', help="'' = the shipped checkpoint")
    p.add_argument('--frames', type=int, default=200)
    p.add_argument('--threads', type=int, default=1)
    args = p.parse_args()
    print(json.dumps(run(args.checkpoint, args.frames, args.threads), indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
