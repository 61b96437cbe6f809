"""The map picture of --record-dir: cells, trajectory, waypoints where they belong."""

from __future__ import annotations

import numpy as np

from amslam_bringup.recorder import (
    BLOCKED,
    CELL_PX,
    FREE,
    MARGIN_PX,
    TRAJECTORY,
    UNKNOWN,
    MapPicture,
    class_colour,
    draw_map,
    title_lines,
)
from amslam_common.vocabulary import MAP_CHANNELS

FRIDGE = list(MAP_CHANNELS).index('Fridge')


def pixel(picture: np.ndarray, row: int, col: int, dx: int = 2, dy: int = 2) -> tuple:
    """The colour near the top-left corner of a cell (clear of centre lines and arrows)."""
    return tuple(int(v) for v in picture[MARGIN_PX + row * CELL_PX + dy,
                                         MARGIN_PX + col * CELL_PX + dx])


def picture_of(**kw) -> np.ndarray:
    conf = np.zeros((len(MAP_CHANNELS), 37, 37), np.float32)
    conf[-1, 10:25, 10:25] = 1.0
    conf[FRIDGE, 10:12, 20:23] = 1.0
    occupancy = np.full((37, 37), -1, np.int8)
    occupancy[9:26, 9:26] = 100
    occupancy[conf[-1] > 0.5] = 0
    return draw_map(MapPicture(conf, list(MAP_CHANNELS), occupancy=occupancy, **kw))


def test_cells_show_free_blocked_unknown_and_objects() -> None:
    picture = picture_of()
    assert picture.shape[:2] == (37 * CELL_PX + 3 * MARGIN_PX, 37 * CELL_PX + 2 * MARGIN_PX
                                 + 300)
    assert pixel(picture, 15, 15) == FREE
    assert pixel(picture, 9, 15) == BLOCKED
    assert pixel(picture, 2, 2, 5, 5) == UNKNOWN
    assert pixel(picture, 10, 21) == class_colour(FRIDGE)


def test_trajectory_and_waypoints_are_drawn_at_their_cells() -> None:
    plain = picture_of()
    drawn = picture_of(trajectory=[(18, 18, 0), (17, 18, 0), (16, 18, 0), (16, 18, 90)],
                       waypoints=[{'row': 14, 'col': 20, 'rotation': 0, 'horizon': 30,
                                   'source': 'object_map', 'reason': 'Fridge: most confident'}],
                       title=['valid_unseen/3 [rand-horizon]'])
    centre = (MARGIN_PX + 18 * CELL_PX + CELL_PX // 2, MARGIN_PX + 17 * CELL_PX + CELL_PX // 2)
    assert tuple(int(v) for v in drawn[centre[1], centre[0]]) == TRAJECTORY
    wp_centre = (MARGIN_PX + 20 * CELL_PX + CELL_PX // 2, MARGIN_PX + 14 * CELL_PX + 4)
    assert not np.array_equal(drawn[wp_centre[1], wp_centre[0]], plain[wp_centre[1], wp_centre[0]])
    panel = drawn[:, MARGIN_PX * 2 + 37 * CELL_PX:]
    assert (panel != plain[:, MARGIN_PX * 2 + 37 * CELL_PX:]).any()   # title and waypoint list


def test_title_names_the_episode_and_its_outcome() -> None:
    lines = title_lines({'split': 'valid_unseen', 'index': 4, 'variant': 'gt-nav',
                         'task_type': 'pick_cool_then_place_in_recep', 'goal': 'Chill an egg.',
                         'success': False, 'goal_conditions_met': 1,
                         'goal_conditions_total': 3, 'steps': 62})
    assert lines[0] == 'valid_unseen/4 [gt-nav]'
    assert lines[-1] == 'FAILURE: goal conditions 1/3, 62 steps'
