"""World <-> map pose conversion and pose stepping, against the conventions' examples."""

import itertools

import pytest

from amslam_common.map_frame import (
    START_POSE,
    MapPose,
    WorldPose,
    forward_vector,
    map_to_world,
    right_vector,
    step_pose,
    world_to_map,
)


def test_start_is_centre_facing_up():
    for r0 in (0, 90, 180, 270):
        start = WorldPose(1.25, -2.5, r0)
        assert world_to_map(start, start) == MapPose(18, 18, 0)


def test_moving_along_the_start_heading_goes_up_the_map():
    # Start facing east (rotation 90, heading (1, 0)): one cell east is one row up.
    start = (0.0, 0.0, 90)
    assert world_to_map((0.25, 0.0, 90), start) == (17, 18, 0)
    # South is to the agent's right when it faces east: one column right.
    assert world_to_map((0.0, -0.25, 180), start) == (18, 19, 90)
    # Start facing north: east is right.
    assert world_to_map((0.5, 0.0, 270), (0.0, 0.0, 0)) == (18, 20, 270)


@pytest.mark.parametrize('r0', [0, 90, 180, 270])
def test_round_trip(r0):
    start = WorldPose(0.75, 1.5, r0)
    for row, col, rot in itertools.product(range(10, 27, 3), range(5, 30, 4), (0, 90, 180, 270)):
        world = map_to_world((row, col, rot), start)
        assert world_to_map(world, start) == (row, col, rot)


@pytest.mark.parametrize('r0', [0, 90, 180, 270])
def test_world_move_matches_map_forward(r0):
    # A MoveAhead in the world (heading (sin r, cos r)) equals forward_vector in the map.
    start = WorldPose(0.0, 0.0, r0)
    for r in (0, 90, 180, 270):
        import math
        dx = round(math.sin(math.radians(r))) * 0.25
        dy = round(math.cos(math.radians(r))) * 0.25
        a = world_to_map((0.0, 0.0, r), start)
        b = world_to_map((dx, dy, r), start)
        assert (b.row - a.row, b.col - a.col) == forward_vector(a.rot)


def test_right_is_forward_rotated_clockwise():
    assert right_vector(0) == forward_vector(90) == (0, 1)
    assert right_vector(90) == (1, 0)
    assert right_vector(270) == (-1, 0)


def test_step_pose():
    p = step_pose(START_POSE, 'MoveAhead')
    assert p == (17, 18, 0)
    p = step_pose(p, 'RotateRight')
    assert p == (17, 18, 90)
    assert step_pose(p, 'MoveAhead') == (17, 19, 90)
    assert step_pose(p, 'RotateLeft') == (17, 18, 0)
    assert step_pose(START_POSE, 'RotateLeft') == (18, 18, 270)
    assert step_pose(p, 'LookDown') == p
