"""The explored-area map on a known action sequence (allocentric and egocentric views)."""

import numpy as np
import pytest

from amslam_common.map_frame import START_POSE, step_pose
from amslam_mapping.explored_area import ExploredArea

ACTIONS = ['MoveAhead', 'RotateRight', 'MoveAhead']


def run(backend):
    area = ExploredArea(backend=backend)
    pose = START_POSE
    area.update(pose)
    for a in ACTIONS:
        pose = step_pose(pose, a)
        area.update(pose)
    return area, pose


def expected_allocentric():
    e = np.zeros((37, 37), dtype=np.float32)
    e[14:19, 17:20] = 1  # (18, 18) facing up: rows 14..18, cols 17..19
    e[13:18, 17:20] = 1  # (17, 18) facing up
    e[16:19, 17:22] = 1  # (17, 18) facing right: cols 17..21, rows 16..18
    e[16:19, 19:24] = 1  # (17, 19) facing right: cols 19..23
    return e


@pytest.mark.parametrize('backend', ['integer', 'stn'])
def test_allocentric_on_known_sequence(backend):
    area, pose = run(backend)
    assert pose == (17, 19, 90)
    e = expected_allocentric()
    np.testing.assert_array_equal(area.allocentric(mark_agent=False), e)
    e[17, 19] = 2
    np.testing.assert_array_equal(area.allocentric(), e)


@pytest.mark.parametrize('backend', ['integer', 'stn'])
def test_egocentric_on_known_sequence(backend):
    area, _ = run(backend)
    ego = area.egocentric()
    assert ego[18, 18] == 2
    # Agent at (17, 19) facing right: ego (i, j) is 18 - i ahead (map +col), j - 18 right
    # (map +row). Map cell (r, c) -> ego (18 - (c - 19), 18 + (r - 17)).
    alloc = expected_allocentric()
    expected = np.zeros_like(alloc)
    for r, c in zip(*np.nonzero(alloc), strict=True):
        expected[18 - (c - 19), 18 + (r - 17)] = 1
    expected[18, 18] = 2
    np.testing.assert_array_equal(ego, expected)
    # Spot checks: behind the agent (map (17, 17)) is 2 below the centre; the far end of the
    # last rectangle (map (18, 23)) is 4 ahead, 1 right; the first rectangle's top-left
    # (map (13, 17)) is 2 behind and 4 left.
    assert ego[20, 18] == 1 and ego[14, 19] == 1 and ego[20, 14] == 1
    assert ego[13, 18] == 0  # 5 ahead: never explored
    assert ego.sum() == 2 + alloc.sum() - 1


def test_egocentric_at_start_is_the_rectangle_ahead():
    area = ExploredArea()
    area.update(START_POSE)
    ego = area.egocentric()
    expected = np.zeros((37, 37), dtype=np.float32)
    expected[14:19, 17:20] = 1
    expected[18, 18] = 2
    np.testing.assert_array_equal(ego, expected)
    # Facing another way the egocentric view is the same; the allocentric one rotates.
    area2 = ExploredArea()
    area2.update((18, 18, 180))
    np.testing.assert_array_equal(area2.egocentric(), expected)
    assert area2.allocentric(mark_agent=False)[18:23, 17:20].all()


def test_reset_and_errors():
    area = ExploredArea()
    with pytest.raises(ValueError):
        area.egocentric()
    area.update((0, 0, 0))  # mostly off the map: only the agent row survives
    assert area.allocentric(mark_agent=False).sum() == 2
    area.reset()
    assert area.allocentric().sum() == 0
