"""The "+ rand. exploration" ablation policy (appendix "Details for Ablation Studies I").

1. 4 RotateRight (with the zigzag injected by the augmentation: a 360 deg, 3-horizon view).
2. Sample a point uniformly (seeded RNG) on the boundary of the navigable area estimated by the
   Neural SLAM map: navigable cells with at least one 4-neighbour that is not navigable (or off
   the map), among those reachable from the agent, other than its own cell.
3. Navigate there with Dijkstra, one action per call, re-planning every step (the driver injects
   the spins and the zigzag along the way; a spin's 4 RotateRight leave the heading unchanged).
4. On arrival (or when the target becomes unreachable) sample again. A MoveAhead that did not
   move the agent marks that transition blocked for the rest of the task.

The paper repeats step 2-3 "until the stop condition is satisfied", and this strategy has no
Stop of its own: exploration ends by the driver's budget (500 steps, 4 failures). When no
boundary cell can be reached (a small room whose post-processed navigable area does not reach
past the agent yet), the policy takes a uniformly random navigation action (MoveAhead,
RotateLeft, RotateRight; same RNG) so that the map can grow, instead of stopping.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from amslam_common.map_frame import MapPose
from amslam_planning.dijkstra import plan_path, reachable_cells
from amslam_planning.errors import NoPathError

from .policy import ExplorationObservation, ExplorationPolicy, ExplorationTask

RANDOM_ACTIONS = ('MoveAhead', 'RotateLeft', 'RotateRight')


def navigable_boundary(navigable: np.ndarray) -> np.ndarray:
    """``bool [H, W]``: navigable cells with a non-navigable (or off-map) 4-neighbour."""
    nav = np.asarray(navigable, dtype=bool)
    p = np.pad(nav, 1, constant_values=False)
    all_nbrs = p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return nav & ~all_nbrs


class RandomExplorationPolicy(ExplorationPolicy):
    """Random boundary-point exploration (seeded; the RNG restarts from ``seed`` on reset).

    Args:
        seed: RNG seed.
        initial_rotations: RotateRights before the first sample (4).
        max_samples: targets tried per step before falling back to a random action.
    """

    def __init__(self, seed: int = 0, initial_rotations: int = 4, max_samples: int = 20) -> None:
        self.seed = seed
        self.initial_rotations = initial_rotations
        self.max_samples = max_samples
        self.reset(ExplorationTask())

    def reset(self, task: ExplorationTask) -> None:
        self.rng = np.random.default_rng(self.seed)
        self._spins_left = self.initial_rotations
        self.target: tuple[int, int] | None = None
        self.blocked: set[tuple[int, int, int]] = set()
        self.visited: set[tuple[int, int]] = set()
        self._last: tuple[MapPose, str] | None = None
        self.n_targets = 0

    def _sample(self, nav: np.ndarray, free: np.ndarray, pose: MapPose) -> tuple[int, int] | None:
        cand = navigable_boundary(nav) & reachable_cells(free, pose, self.blocked)
        cand[pose.row, pose.col] = False
        cells = np.argwhere(cand)
        if len(cells) == 0:
            return None
        r, c = cells[int(self.rng.integers(len(cells)))]
        self.n_targets += 1
        return int(r), int(c)

    def act(self, observation: ExplorationObservation) -> str:
        pose = MapPose(*(int(v) for v in observation.map_pose))
        self.visited.add((pose.row, pose.col))
        if self._last is not None:
            last_pose, last_action = self._last
            if last_action == 'MoveAhead' and (last_pose.row, last_pose.col) == (pose.row,
                                                                                 pose.col):
                self.blocked.add((last_pose.row, last_pose.col, last_pose.rot))
        action = self._decide(observation, pose)
        self._last = (pose, action)
        return action

    def _decide(self, observation: ExplorationObservation, pose: MapPose) -> str:
        if self._spins_left > 0:
            self._spins_left -= 1
            return 'RotateRight'
        if observation.navigable is None:
            raise ValueError('RandomExplorationPolicy needs observation.navigable')
        nav = np.asarray(observation.navigable, dtype=bool)
        free = nav.copy()
        for r, c in self.visited:
            free[r, c] = True
        if self.target == (pose.row, pose.col):
            self.target = None
        for _ in range(self.max_samples):
            if self.target is None:
                self.target = self._sample(nav, free, pose)
                if self.target is None:
                    break
            try:
                actions = plan_path(free, pose, (*self.target, None), self.blocked)
            except NoPathError:
                actions = []
            if actions:
                return actions[0]
            self.target = None
        return RANDOM_ACTIONS[int(self.rng.integers(len(RANDOM_ACTIONS)))]


def random_policy(settings: Any) -> ExplorationPolicy:
    """The registered ``random`` policy, seeded with the node's ``seed``."""
    return RandomExplorationPolicy(int(settings.seed))
