"""How large an object's mask is when the agent is close enough to act on it, from ALFRED's experts.

    python -m amslam_learning.exploration areas [--trajectories 400]
        [--out src/amslam_exploration/amslam_exploration/checkpoints/close_areas.json]

The expert acts on every object from within reach (1.5 m), so the mask of its target in the
frame of each interaction (the graph's 300 x 300 camera) is what "close" looks like. Over a
sample of alfred_train trajectories (the selection floor plans left out) this records, per object
type, the quartiles of that area; the semantic search counts a sighting as close once its mask
is at least the first quartile of its type (:mod:`amslam_exploration.semantic_search`).
"""

from __future__ import annotations

import json
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from amslam_common.progress import Progress
from amslam_common.vocabulary import NAVIGATION_ACTIONS
from amslam_exploration.learning.segments import SELECTION_FLOOR_PLANS
from amslam_exploration.learning.training import git_commit
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.simulator import SimConfig, Simulator

CAMERA_SIZE = 300


def interaction_areas(split: str, n: int, directory: str | None = None
                      ) -> tuple[dict[str, list[int]], int]:
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(split)
    sim = Simulator(SimConfig(width=CAMERA_SIZE, height=CAMERA_SIZE, max_steps=10**6,
                              max_failures=10**6))
    areas: dict[str, list[int]] = defaultdict(list)
    chosen = select(len(refs), None, n)
    bar = Progress(len(chosen), 'close areas')
    used = 0
    for k in chosen:
        bar.update(1)
        traj = provider.store.trajectory(refs[k])
        if traj['scene']['floor_plan'] in SELECTION_FLOOR_PLANS:
            continue
        spec = provider.trajectory_episode(traj, split, k)
        sim.reset_scene(spec.scene, split, k, 0, copy=False)
        used += 1
        for a in spec.task.expert_actions:
            if a.action in NAVIGATION_ACTIONS:
                ok = sim.step(a.action).success
            elif a.object_id in sim.scene.objects:
                mask = sim.object_mask(a.object_id)
                if mask.any():
                    areas[sim.scene.get(a.object_id).object_type].append(int(mask.sum()))
                ok = bool(mask.any()) and sim.step(a.action, mask).success
            else:
                ok = False
            if not ok:
                break
    bar.close()
    return areas, used


def main_areas(args: Any) -> int:
    t0 = time.monotonic()
    areas, used = interaction_areas(args.split, args.trajectories, args.alfred_data)
    table = {t: {'n': len(v), 'p25': float(np.percentile(v, 25)),
                 'median': float(np.median(v)), 'p75': float(np.percentile(v, 75))}
             for t, v in sorted(areas.items())}
    out = {'types': table, 'camera_px': CAMERA_SIZE, 'trajectories': used, 'split': args.split,
           'excluded_floor_plans': list(SELECTION_FLOOR_PLANS),
           'command': 'python -m amslam_learning.exploration ' + ' '.join(args.argv),
           'time_s': round(time.monotonic() - t0, 1), 'git_commit': git_commit()}
    path = Path(args.out)
    path.write_text(json.dumps(out, indent=1, sort_keys=True) + '\n')
    print(json.dumps({'out': str(path), 'types': len(table), 'trajectories': used}))
    return 0
