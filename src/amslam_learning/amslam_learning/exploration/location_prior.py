"""The semantic search's location prior, counted from ALFRED's train scenes (no language model).

    python -m amslam_learning.exploration prior [--split alfred_train] [--scenes 1500]
        [--out src/amslam_exploration/amslam_exploration/checkpoints/location_prior.json]

For a sample of train trajectories (spread evenly; the held-out selection floor plans and
alfred_dev_unseen excluded) the replica scene of the trajectory's start is built and counted:

- ``on[t][R]``: objects of small type ``t`` whose nearest large ancestor (the receptacle chain:
  an apple in a bowl on a counter counts for CounterTop) is of large type ``R``;
- ``near[L][M]``: instances of large type ``L`` within ``near_m`` metres (footprint to footprint)
  of an instance of large type ``M``;
- ``instances[R]``: instances of every large type, and ``scenes`` / ``type_scenes``.

:class:`amslam_exploration.semantic_search.LocationPrior` turns the counts into ``w(t, R)``, the
expected number of ``t`` per instance of ``R``.
"""

from __future__ import annotations

import json
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

from amslam_common.progress import Progress
from amslam_common.vocabulary import LARGE_TYPES, STRUCTURE_TYPES, is_large, map_type
from amslam_exploration.learning.segments import SELECTION_FLOOR_PLANS
from amslam_exploration.learning.training import git_commit
from amslam_sim.alfred import replica as alfred_replica
from amslam_sim.alfred.replay import select
from amslam_sim.world.scene import Scene


def large_ancestor(scene: Scene, object_id: str) -> str | None:
    """The map type of the nearest large object up the receptacle chain (None: none)."""
    obj = scene.get(object_id)
    seen = {object_id}
    while obj.parent is not None and obj.parent not in seen:
        seen.add(obj.parent)
        obj = scene.get(obj.parent)
        if is_large(obj.object_type):
            return map_type(obj.object_type)
    return None


def _gap_m(a: Any, b: Any) -> float:
    """Horizontal gap between two boxes' footprints (0 when they overlap)."""
    dx = max(a.lo[0] - b.hi[0], b.lo[0] - a.hi[0], 0.0)
    dy = max(a.lo[1] - b.hi[1], b.lo[1] - a.hi[1], 0.0)
    return float((dx * dx + dy * dy) ** 0.5)


def count_scene(scene: Scene, on: dict[str, Counter[str]], near: dict[str, Counter[str]],
                instances: Counter[str], type_scenes: Counter[str], near_m: float) -> None:
    large = [o for o in scene.objects.values() if is_large(o.object_type)]
    present = set()
    for o in scene.objects.values():
        t = o.object_type
        if t in STRUCTURE_TYPES:
            continue
        present.add(map_type(t))
        if is_large(t):
            continue
        anc = large_ancestor(scene, o.object_id)
        if anc is not None:
            on[t][anc] += 1
    for o in large:
        instances[map_type(o.object_type)] += 1
        near_types = {map_type(m.object_type) for m in large
                      if m is not o and _gap_m(o.bbox, m.bbox) <= near_m}
        for m in near_types:
            near[map_type(o.object_type)][m] += 1
    type_scenes.update(present)


def build(split: str = 'alfred_train', n_scenes: int = 1500, near_m: float = 1.0,
          directory: str | None = None) -> dict[str, Any]:
    provider = alfred_replica.provider(directory)
    refs = provider.trajectory_refs(split)
    on: dict[str, Counter[str]] = defaultdict(Counter)
    near: dict[str, Counter[str]] = defaultdict(Counter)
    instances: Counter[str] = Counter()
    type_scenes: Counter[str] = Counter()
    chosen = select(len(refs), None, n_scenes)
    bar = Progress(len(chosen), 'location prior')
    used = 0
    plans: set[str] = set()
    for k in chosen:
        traj = provider.store.trajectory(refs[k])
        plan = traj['scene']['floor_plan']
        bar.update(1)
        if plan in SELECTION_FLOOR_PLANS:
            continue
        spec = provider.trajectory_episode(traj, split, k)
        count_scene(spec.scene, on, near, instances, type_scenes, near_m)
        used += 1
        plans.add(plan)
    bar.close()
    return {'on': {t: dict(c) for t, c in sorted(on.items())},
            'near': {t: dict(c) for t, c in sorted(near.items())},
            'instances': dict(instances), 'type_scenes': dict(type_scenes), 'scenes': used,
            'floor_plans': len(plans), 'large_types': list(LARGE_TYPES), 'near_m': near_m,
            'excluded_floor_plans': list(SELECTION_FLOOR_PLANS), 'split': split}


def main_prior(args: Any) -> int:
    t0 = time.monotonic()
    prior = build(args.split, args.scenes, args.near_m, args.alfred_data)
    prior['command'] = 'python -m amslam_learning.exploration ' + ' '.join(args.argv)
    prior['time_s'] = round(time.monotonic() - t0, 1)
    prior['git_commit'] = git_commit()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(prior, indent=1, sort_keys=True) + '\n')
    print(json.dumps({'out': str(out), 'scenes': prior['scenes'],
                      'floor_plans': prior['floor_plans'], 'types': len(prior['on'])}))
    return 0
