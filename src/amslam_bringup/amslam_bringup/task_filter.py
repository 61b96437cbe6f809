"""``orchestrate.py eval --floor-plans``: the task indices of a split on chosen floor plans.

Agent-level settings are chosen on tasks the learned models never saw in training: the
alfred_train tasks on the segmenter's held-out floor plans (``segmenter-validation``), never on
alfred_dev_unseen. With a filter, ``--start``/``--stride``/``--episodes`` count within the
filtered list (so ``--stride`` still spreads the sample over the task types), and the results
keep the split's own task indices.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence

from amslam_mapping.segmenter.data import floor_plan_filter
from amslam_sim.alfred.data import SPLIT_PREFIX
from amslam_sim.alfred.store import TrajectoryRef

__all__ = ['floor_plan_filter', 'floor_plan_tasks', 'tasks_on']


def tasks_on(refs: Sequence[TrajectoryRef], floor_plans: Collection[str]) -> list[int]:
    """Task indices (one per annotation, in the split's order) of the trajectories on
    ``floor_plans``."""
    indices: list[int] = []
    offset = 0
    for ref in refs:
        if ref.floor_plan in floor_plans:
            indices.extend(range(offset, offset + ref.n_annotations))
        offset += ref.n_annotations
    return indices


def floor_plan_tasks(split: str, floor_plans: Collection[str],
                     directory: str | None = None) -> list[int]:
    """The task indices of ``split`` on ``floor_plans``; ValueError when the split is not an
    ALFRED one, or none of its tasks is on them (the message lists its floor plans)."""
    if not split.startswith(SPLIT_PREFIX):
        raise ValueError(f"--floor-plans needs an ALFRED split (alfred_...), got '{split}'")
    from amslam_sim.alfred.replica import AlfredReplicaProvider, AlfredUnavailableError

    try:
        refs = AlfredReplicaProvider(directory).trajectory_refs(split)
    except (AlfredUnavailableError, OSError) as error:
        raise ValueError(f'--floor-plans: {error}') from error
    indices = tasks_on(refs, floor_plans)
    if not indices:
        known = sorted({r.floor_plan for r in refs}, key=lambda n: (len(n), n))
        raise ValueError(f"no task of '{split}' is on {', '.join(sorted(floor_plans))} "
                         f"(its floor plans: {', '.join(known)})")
    return indices
