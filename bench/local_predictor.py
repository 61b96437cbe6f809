"""Local-map predictor benchmark: the neural predictor's time per pose on one core.

    .venv/bin/python bench/local_predictor.py [--checkpoint PATH] [--poses 200] [--threads 1]

Prints one JSON object: milliseconds per ``predict(frames)`` of one pose (3 frames of 300 x 300
RGB at 15 / 30 / 45 deg, the camera's size, so the resize is included), p50 / p90 / mean, with
the resize alone and the network alone, and the process CPU time per pose (on a loaded machine
the wall time includes waiting for a core). Target: <= 15 ms per pose on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from typing import Any

import numpy as np
import torch

from amslam_mapping.neural_predictor.frames import resize_rgb
from amslam_mapping.neural_predictor.predictor import NeuralLocalPredictor
from amslam_mapping.observations import CameraFrame

SIZE = 300


def _stats(values: list[float]) -> dict[str, float]:
    a = np.asarray(values) * 1000.0
    return {'p50_ms': round(float(np.percentile(a, 50)), 3),
            'p90_ms': round(float(np.percentile(a, 90)), 3), 'mean_ms': round(float(a.mean()), 3)}


def run(checkpoint: str, poses: int, threads: int, seed: int = 0) -> dict[str, Any]:
    predictor = NeuralLocalPredictor.from_checkpoint(checkpoint or None, threads=threads)
    rng = np.random.default_rng(seed)
    frames = [[CameraFrame(h, rng.integers(0, 256, (SIZE, SIZE, 3), dtype=np.uint8))
               for h in (15, 30, 45)] for _ in range(8)]
    for group in frames:  # warm-up
        predictor.predict(group)
    wall, cpu, resize, network = [], [], [], []
    images, present = predictor.inputs([frames[0]])
    for k in range(poses):
        group = frames[k % len(frames)]
        t0, c0 = time.perf_counter(), time.process_time()
        predictor.predict(group)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        t0 = time.perf_counter()
        for f in group:
            assert f.rgb is not None
            resize_rgb(f.rgb[None], predictor.config.image_size)
        resize.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        with torch.no_grad():
            predictor.model(images, present)
        network.append(time.perf_counter() - t0)
    return {'what': 'NeuralLocalPredictor.predict, one pose of 3 frames 300x300',
            'checkpoint': checkpoint or 'shipped', 'poses': poses, 'torch_threads': threads,
            'wall': _stats(wall), 'cpu': _stats(cpu), 'resize_wall': _stats(resize),
            'network_wall': _stats(network), 'load_average': list(os.getloadavg()),
            'cpus': os.cpu_count(), 'target_ms': 15.0}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--checkpoint', default='', help="'' = the shipped checkpoint")
    p.add_argument('--poses', type=int, default=200)
    p.add_argument('--threads', type=int, default=1)
    args = p.parse_args()
    print(json.dumps(run(args.checkpoint, args.poses, args.threads), indent=1))
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
