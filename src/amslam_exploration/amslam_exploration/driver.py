"""Runs an exploration policy with the action augmentation, the stop conditions and coverage.

Per step, a node calls :meth:`ExplorationDriver.next_action` with the current observation,
executes the returned action, then calls :meth:`ExplorationDriver.report` with the outcome and
the new map pose. The policy is only asked when no injected action is pending; a Stop moves on to
the next navigation subgoal (the policy's ``start_subgoal`` hook) and ends exploration after the
last one.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import replace

from amslam_common.map_frame import MapPose

from .augmentation import STOP, ActionAugmenter, AugmentedAction
from .budget import ExplorationBudget
from .coverage import CoverageTracker
from .policy import ExplorationObservation, ExplorationPolicy, ExplorationTask


class ExplorationDriver:
    """Augmented exploration loop around a policy.

    Args:
        policy: the exploration policy.
        augmenter: the action augmentation (default: spins + zigzag as in the paper).
        budget: the stop conditions (default 500 steps, 4 failures).
    """

    def __init__(self, policy: ExplorationPolicy, augmenter: ActionAugmenter | None = None,
                 budget: ExplorationBudget | None = None) -> None:
        self.policy = policy
        self.augmenter = augmenter if augmenter is not None else ActionAugmenter()
        self.budget = budget if budget is not None else ExplorationBudget()
        self.coverage = CoverageTracker()
        self.history: list[AugmentedAction] = []
        self._queue: deque[AugmentedAction] = deque()
        self._pending: AugmentedAction | None = None
        self.subgoal_index = 0
        self.n_subgoals = 1

    def reset(self, task: ExplorationTask, start_pose: MapPose | Sequence[int]) -> None:
        """Start a task's exploration phase at ``start_pose``."""
        self.policy.reset(task)
        self.augmenter.reset()
        self.budget.reset()
        self.coverage.reset()
        self.coverage.visit(start_pose)
        self.history = []
        self._queue = deque(self.augmenter.start())
        self._pending = None
        self.subgoal_index = 0
        self.n_subgoals = max(1, len(task.subgoals))
        self.policy.start_subgoal(0)

    @property
    def done(self) -> bool:
        """True when exploration is over (see :attr:`stop_reason`)."""
        return self.budget.exhausted

    @property
    def policy_turn(self) -> bool:
        """True when the next :meth:`next_action` asks the policy (no injected action queued)."""
        return not self._queue and self._pending is None and not self.done

    @property
    def stop_reason(self) -> str | None:
        """``'stop'``, ``'failures'``, ``'steps'`` or None."""
        return self.budget.stop_reason

    def next_action(self, observation: ExplorationObservation) -> AugmentedAction | None:
        """The next action to execute, or None when exploration is over."""
        if self._pending is not None:
            raise RuntimeError('report() the outcome of the previous action first')
        if self.done:
            return None
        if not self._queue:
            while True:
                obs = replace(observation, subgoal_index=self.subgoal_index,
                              step=self.budget.steps)
                action = self.policy.act(obs)
                if action != STOP:
                    self._queue.extend(self.augmenter.expand(action))
                    break
                self.history.append(AugmentedAction(STOP))
                if self.subgoal_index + 1 >= self.n_subgoals:
                    self.budget.record_stop()
                    return None
                self.subgoal_index += 1
                self.policy.start_subgoal(self.subgoal_index)
        self._pending = self._queue.popleft()
        return self._pending

    def report(self, success: bool, map_pose: MapPose | Sequence[int]) -> None:
        """Outcome of the action last returned, and the agent's map pose after it."""
        if self._pending is None:
            raise RuntimeError('no action pending')
        self.budget.record(success)
        self.coverage.record_step(self._pending.injected)
        self.coverage.visit(map_pose)
        self.history.append(self._pending)
        self._pending = None
