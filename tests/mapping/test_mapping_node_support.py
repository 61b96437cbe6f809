"""Core pieces mapping_node relies on: stamp grouping, the occupancy view, map/area/store
round trips through messages, the current-pose preview and the predictor's per-frame memo."""

from __future__ import annotations

import numpy as np
import pytest

from amslam_common.map_frame import MapPose
from amslam_common.stamps import split_ns, stamp_ns
from amslam_common.vocabulary import NAVIGABLE_CHANNEL
from amslam_mapping.explored_area import ExploredArea
from amslam_mapping.local_predictor import LocalPredictor, OracleLocalPredictor
from amslam_mapping.neural_slam import SemanticMap
from amslam_mapping.observations import CameraFrame
from amslam_mapping.occupancy import (
    cell_centre_m,
    from_grid_rows,
    grid_origin_m,
    observed_cells,
    occupancy_grid,
    to_grid_rows,
)
from amslam_mapping.pipeline import MappingPipeline
from amslam_mapping.small_objects import ObjectObservation, SmallObjectStore
from amslam_mapping.stamp_grouping import StampGrouper

# ----------------------------------------------------------------------------- stamp grouping


def test_stamp_ns_orders_like_time() -> None:
    from types import SimpleNamespace as Time

    assert stamp_ns(Time(sec=1, nanosec=999_999_999)) < stamp_ns(Time(sec=2, nanosec=0))
    assert stamp_ns(Time(sec=2, nanosec=0)) == 2_000_000_000 and split_ns(2_000_000_001) == (2, 1)


def test_groups_released_when_complete_in_stamp_order() -> None:
    g = StampGrouper(('rgb', 'state'))
    assert g.add('rgb', 20, 'rgb20').ready == []
    assert g.add('rgb', 10, 'rgb10').ready == []
    # 20 completes first but waits for the older stamp 10
    assert g.add('state', 20, 's20').ready == []
    out = g.add('state', 10, 's10')
    assert [grp.stamp for grp in out.ready] == [10, 20]
    assert out.ready[1].items == {'rgb': 'rgb20', 'state': 's20'}
    assert g.pending == 0
    # a straggler of a released stamp is ignored
    assert g.add('rgb', 10, 'late').ready == [] and g.pending == 0


def test_incomplete_group_dropped_after_max_waiting_newer_ones() -> None:
    g = StampGrouper(('a', 'b'), max_waiting=2)
    g.add('a', 1, 'a1')  # b1 never comes
    g.add('a', 2, 'a2')
    assert g.add('b', 2, 'b2').ready == []
    g.add('a', 3, 'a3')
    out = g.add('b', 3, 'b3')
    assert out.dropped == [1]
    assert [grp.stamp for grp in out.ready] == [2, 3]


def test_pending_bounded_and_clear() -> None:
    g = StampGrouper(('a', 'b'), max_pending=3)
    dropped = []
    for s in range(5):
        dropped += g.add('a', s, s).dropped
    assert dropped == [0, 1] and g.pending == 3
    g.clear()
    assert g.pending == 0
    assert [grp.stamp for grp in g.add('b', 0, 'x').ready] == []  # order restarts after clear
    assert [grp.stamp for grp in g.add('a', 0, 'y').ready] == [0]
    with pytest.raises(ValueError):
        StampGrouper(())


# ----------------------------------------------------------------------------- occupancy view


def test_occupancy_free_occupied_unknown() -> None:
    conf = np.zeros((21, 5, 5), dtype=np.float32)
    conf[0, 0, 0] = 0.7                    # an object seen: observed, not navigable
    explored = np.zeros((5, 5))
    explored[4, :] = 1                     # the bottom row explored (an obstacle row, say)
    nav = np.zeros((5, 5), dtype=bool)
    nav[2, 2] = True
    grid = occupancy_grid(nav, observed_cells(conf, explored))
    assert grid.dtype == np.int8
    assert grid[2, 2] == 0 and grid[0, 0] == 100 and (grid[4] == 100).all()
    assert grid[1, 1] == -1 and (grid == -1).sum() == 25 - 1 - 1 - 5


def test_grid_rows_and_geometry() -> None:
    a = np.arange(9).reshape(3, 3)
    assert (to_grid_rows(a)[0] == a[2]).all()
    assert (from_grid_rows(to_grid_rows(a)) == a).all()
    x0, y0 = grid_origin_m()
    assert (x0, y0) == (-18.5 * 0.25, -18.5 * 0.25)
    assert cell_centre_m(18, 18) == (0.0, 0.0)
    assert cell_centre_m(17, 19) == (0.25, 0.25)   # one ahead (row - 1), one right (col + 1)
    # the centre of grid cell (gx, gy) = origin + (g + 0.5) * res lands on the same cell
    row, col = 17, 19
    gx, gy = col, 36 - row
    assert (x0 + (gx + 0.5) * 0.25, y0 + (gy + 0.5) * 0.25) == cell_centre_m(row, col)


# ----------------------------------------------------------------------------- round trips


def test_semantic_map_copy_is_independent() -> None:
    m = SemanticMap()
    patch = np.zeros((21, 10, 7), dtype=np.float32)
    patch[NAVIGABLE_CHANNEL] = 1
    m.update((18, 18, 0), patch)
    c = m.copy()
    assert np.array_equal(c.confidences, m.confidences) and c.n_updates == 1
    patch[3] = 1
    c.update((18, 18, 90), patch)
    assert m.confidences[3].max() == 0 and c.confidences[3].max() == 1


def test_explored_area_from_allocentric_round_trip() -> None:
    area = ExploredArea()
    for pose in [(18, 18, 0), (17, 18, 0), (17, 18, 90)]:
        area.update(pose)
    cells = area.allocentric(mark_agent=True)
    back = ExploredArea.from_allocentric(cells, area.pose)
    assert np.array_equal(back.allocentric(), cells)
    assert np.array_equal(back.egocentric(), area.egocentric())
    with pytest.raises(ValueError):
        ExploredArea.from_allocentric(np.zeros((3, 4)))


def test_store_observations_and_restore() -> None:
    store = SmallObjectStore()
    a = ObjectObservation('Apple', MapPose(17, 18, 90), 45, 120, 0.9)
    s = ObjectObservation('SinkBasin', MapPose(16, 18, 0), 30, 900, 1.0)
    store.restore([a, s])
    assert store.observations() == [a, s]
    assert store.best('Sink') == s and store.best('Apple') == a
    with pytest.raises(ValueError):
        store.restore([a, a])


# ----------------------------------------------------------------------------- preview


class HorizonPredictor(LocalPredictor):
    """Navigable row ``horizon // 15`` cells ahead: each frame adds one cell."""

    def __init__(self) -> None:
        self.calls = 0

    def predict(self, frames):
        self.check_frames(frames)
        self.calls += 1
        p = np.zeros((21, 10, 7), dtype=np.float32)
        for f in frames:
            p[NAVIGABLE_CHANNEL, 9 - f.horizon_deg // 15, 3] = 1.0
        return p


def test_current_map_previews_the_pending_pose_without_committing() -> None:
    slam = MappingPipeline(HorizonPredictor())
    slam.observe(CameraFrame(15), (18, 18, 0))
    slam.observe(CameraFrame(30), (18, 18, 0))
    preview = slam.current_map().navigable_confidence()
    assert preview[17, 18] == 1 and preview[16, 18] == 1 and preview.sum() == 2
    assert slam.semantic_map.navigable_confidence().sum() == 0      # nothing committed yet
    slam.observe(CameraFrame(45), (18, 18, 0))
    full = slam.current_map().confidences.copy()
    slam.flush()
    assert np.array_equal(slam.semantic_map.confidences, full)      # preview == committed
    assert np.array_equal(slam.current_map().confidences, full)     # nothing pending now


def test_oracle_predictor_memo_gives_the_same_patch() -> None:
    rng = np.random.default_rng(3)
    table = {1: 'Floor', 2: 'Fridge', 3: 'Wall'}
    frames = [CameraFrame(h, None, rng.uniform(0.5, 4.0, (30, 30)).astype(np.float32),
                    rng.integers(1, 4, (30, 30)).astype(np.int32)) for h in (15, 30, 45)]
    from amslam_mapping.camera import CameraModel

    cam = CameraModel(width=30, height=30)
    fresh = [OracleLocalPredictor(table, cam).predict(frames[:k]) for k in (1, 2, 3)]
    memo = OracleLocalPredictor(table, cam)
    again = [memo.predict(frames[:k]) for k in (1, 2, 3)]
    for a, b in zip(fresh, again, strict=True):
        assert np.array_equal(a, b)
    assert len(memo._counts) == 3
    memo.set_id_table({1: 'Floor', 2: 'Cabinet', 3: 'Wall'})     # a new table forgets the memo
    assert not memo._counts
    assert not np.array_equal(memo.predict(frames), fresh[2])


def test_stamped_history_latest() -> None:
    from amslam_mapping.stamp_grouping import StampedHistory

    h = StampedHistory(keep=3)
    assert h.latest(10) is None
    h.add(5, 'a')
    h.add(20, 'c')
    h.add(9, 'b')
    assert h.latest(10) == 'b' and h.latest(4) is None and h.latest(100) == 'c'
    assert h.latest(10, after=9) is None and h.latest(10, after=8) == 'b'
    h.add(30, 'd')                        # keeps 3: 'a' forgotten
    assert h.latest(6) is None and h.latest(30) == 'd'
    h.clear()
    assert h.latest(100) is None


def test_episode_start_rule() -> None:
    from amslam_common.episode_start import EpisodeStart, NoEpisodeStartError
    from amslam_common.map_frame import WorldPose

    ep = EpisodeStart()
    with pytest.raises(NoEpisodeStartError):
        ep.to_map(WorldPose(0.0, 0.0, 0))
    assert not ep.update(5, WorldPose(9.0, 9.0, 0))      # mid-episode before any start: ignored
    assert ep.start is None
    assert ep.update(0, WorldPose(1.0, 2.0, 90))          # the start
    assert not ep.update(0, WorldPose(1.0, 2.0, 90))      # a repeated step-0 state: same episode
    assert ep.to_map(WorldPose(1.25, 2.0, 90)) == (17, 18, 0)   # one cell east = ahead
    assert not ep.update(1, WorldPose(1.25, 2.0, 90))
    assert ep.update(0, WorldPose(3.0, 3.0, 180))         # a new episode after steps
    assert ep.to_map(WorldPose(3.0, 2.75, 180)) == (17, 18, 0)
    ep.reset()
    assert ep.start is None and ep.starts_episode(0) and not ep.starts_episode(1)


def test_oracle_fill_blind_rows_on_simulator_frames() -> None:
    from amslam_sim.scenes import procedural
    from amslam_sim.simulator import Simulator

    sim = Simulator()
    procedural.start_layout(sim, 'kitchen', 3)
    table = {k: (v.object_id, v.object_type) for k, v in sim.instance_table().items()}
    frames = []
    for action in ('LookDown', 'LookUp', 'LookUp'):       # the zigzag's 45, 30, 15
        sim.step(action)
        obs = sim.observe()
        frames.append(CameraFrame(sim.state.horizon_deg, obs.rgb, obs.depth, obs.instance_ids))
    plain = OracleLocalPredictor(table).predict(frames)[NAVIGABLE_CHANNEL]
    filled = OracleLocalPredictor(table, fill_blind_rows=1).predict(frames)[NAVIGABLE_CHANNEL]
    assert not plain[8].any()                  # the row 1 ahead is below the view
    # ... and copies the row beyond it where nothing was seen (an obstacle seen there stays)
    assert (filled[8] <= plain[7]).all() and filled[8, 3] == 1 and filled[8].sum() >= 3
    assert np.array_equal(np.delete(filled, 8, axis=0), np.delete(plain, 8, axis=0))
    with pytest.raises(ValueError):
        OracleLocalPredictor(table, fill_blind_rows=9)
