"""Core pieces planner_node relies on: telling a boxed-in start from an unreachable goal."""

from __future__ import annotations

import numpy as np

from amslam_planning.online_planner import start_boxed_in


def test_start_boxed_in() -> None:
    free = np.zeros((7, 7), dtype=bool)
    assert start_boxed_in(free, (3, 3, 0))            # nothing free around
    free[3, 4] = True
    assert not start_boxed_in(free, (3, 3, 0))        # one free neighbour (needs a turn)
    assert start_boxed_in(free, (9, 3, 0))            # off the map
    assert start_boxed_in(free, (-1, 0, 90))
    free[:] = False
    free[3, 3] = True
    assert start_boxed_in(free, (3, 3, 180))          # its own cell free, no way out
