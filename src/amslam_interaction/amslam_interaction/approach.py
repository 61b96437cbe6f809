"""Approaching an object whose interaction was refused because it is out of reach (no rclpy).

A waypoint of a small object is the pose it was *seen* from (the paper's instance-mask
waypoints); when its best sighting was a small mask, that pose is metres away and the simulator
refuses the action ("bad interact mask": the instance under the mask is beyond the 1.5 m
visibility distance). On 80 alfred_dev_unseen tasks this was the first failure of 27 of the 49
failed episodes of semantic-search exploration and of 42 of the 65 of random exploration. The
approach walks towards the instance in view and tries again, without any ground truth:

- **Steering** (:func:`approach_actions`): the mask's centroid column picks MoveAhead (middle
  third of the image) or a sidestep towards it (RotateLeft, MoveAhead, RotateRight, or the
  mirror), ALFRED having no strafe action.
- **When to try again** (:class:`ReachEstimate`): each try of the action is a failed action of
  the episode (ALFRED's limit is 10), so the agent does not try after every move. Walking
  straight at an object from distance D to D - 0.25 m grows its mask area by (D / (D - 0.25 m))^2;
  from the growth after m straight moves the estimate is D = 0.25 m * m * r / (r - 1), with
  r = sqrt(area / first area), and the action is tried again once the remaining distance is
  within reach (1.4 m), or when a MoveAhead is blocked (standing at the furniture the object
  lies on), or after the last allowed move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STEP_M = 0.25
REACH_M = 1.4  # a little inside the simulator's 1.5 m visibility distance
LEFT = ('RotateLeft', 'MoveAhead', 'RotateRight')
RIGHT = ('RotateRight', 'MoveAhead', 'RotateLeft')
AHEAD = ('MoveAhead',)
LOOK_DOWN_ROW = 0.7
"""A mask whose centroid is below this fraction of the image height: look down after a move."""


def centroid(mask: np.ndarray) -> tuple[float, float]:
    """(row, column) of a mask's centroid as fractions of the image height and width."""
    rows, cols = np.nonzero(mask)
    if rows.size == 0:
        raise ValueError('empty mask')
    h, w = mask.shape[:2]
    return float(rows.mean() + 0.5) / h, float(cols.mean() + 0.5) / w


def approach_actions(mask: np.ndarray) -> tuple[str, ...]:
    """The moves of one approach step towards the instance under ``mask``."""
    _, col = centroid(mask)
    if col < 1 / 3:
        return LEFT
    if col > 2 / 3:
        return RIGHT
    return AHEAD


@dataclass
class ReachEstimate:
    """The distance to an approached object from the growth of its mask (module docstring)."""

    first_area: int
    straight_moves: int = 0
    area: int = 0

    def moved(self, actions: tuple[str, ...], area: int) -> None:
        if actions == AHEAD:
            self.straight_moves += 1
        self.area = area

    def distance_m(self) -> float | None:
        """The estimated remaining distance, or None while the mask has not grown."""
        if self.straight_moves == 0 or self.first_area <= 0 or self.area <= self.first_area:
            return None
        r = math.sqrt(self.area / self.first_area)  # > 1: the mask has grown
        start = STEP_M * self.straight_moves * r / (r - 1.0)
        return max(0.0, start - STEP_M * self.straight_moves)

    def within_reach(self) -> bool:
        d = self.distance_m()
        return d is not None and d <= REACH_M
