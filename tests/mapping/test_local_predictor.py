"""Oracle local predictor on analytic frames: flat floor, a box, a wall, a ceiling.

The depth and instance images are synthesized here from first principles (a pinhole camera
pitched down by the horizon, rays intersected with the analytic scene), independently of the
predictor's own back-projection code.
"""

import math

import numpy as np
import pytest

from amslam_common.vocabulary import NAVIGABLE_CHANNEL, map_channel
from amslam_mapping.camera import CameraModel
from amslam_mapping.local_predictor import LocalPredictor, OracleLocalPredictor
from amslam_mapping.observations import CameraFrame

N = 300
EYE = 1.5
CEILING = 2.6
WALL_FWD = 2.2  # a wall across the view 2.2 m ahead (in patch row 0: 9 cells ahead)
BOX = {'fwd': (1.15, 1.6), 'right': (-0.35, 0.1), 'up': (0.0, 0.6)}  # cells ahead 5-6, lat -1..0
IDS = {'floor': 1, 'wall': 2, 'ceiling': 3, 'box': 4}
TABLE = {1: 'Floor', 2: 'Wall', 3: 'Ceiling', 4: 'Dresser|1.0|0.0|2.0'}


def camera_rotation(horizon_deg):
    """Columns: the camera's right, down and optical axes in (forward, right, up) coordinates."""
    h = math.radians(horizon_deg)
    pitch = np.array([[math.cos(h), 0, math.sin(h)],   # rotation about the right axis,
                      [0, 1, 0],                        # nose down by h
                      [-math.sin(h), 0, math.cos(h)]])
    level = np.array([[0, 0, 1],    # camera x (right) -> ego right; y (down) -> -up;
                      [1, 0, 0],    # z (optical) -> forward
                      [0, -1, 0]], dtype=float)
    return pitch @ level


def ray_cast(horizon_deg):
    f = (N / 2) / math.tan(math.radians(30))
    c = (N - 1) / 2
    v, u = np.meshgrid(np.arange(N), np.arange(N), indexing='ij')
    cam = np.stack([(u - c) / f, (v - c) / f, np.ones((N, N))], axis=-1)  # unit planar depth
    d = cam @ camera_rotation(horizon_deg).T  # (fwd, right, up) per metre of planar depth
    origin = np.array([0.0, 0.0, EYE])
    t = np.full((N, N), np.inf)
    ids = np.zeros((N, N), dtype=np.int32)

    def consider(tc, name):
        better = (tc > 1e-9) & (tc < t)
        t[better] = tc[better]
        ids[better] = IDS[name]

    with np.errstate(divide='ignore', invalid='ignore'):
        consider(np.where(d[..., 2] < 0, -EYE / d[..., 2], np.inf), 'floor')
        consider(np.where(d[..., 2] > 0, (CEILING - EYE) / d[..., 2], np.inf), 'ceiling')
        consider(np.where(d[..., 0] > 0, WALL_FWD / d[..., 0], np.inf), 'wall')
        # Slab test for the axis-aligned box.
        lo = np.array([BOX['fwd'][0], BOX['right'][0], BOX['up'][0]]) - origin
        hi = np.array([BOX['fwd'][1], BOX['right'][1], BOX['up'][1]]) - origin
        t1, t2 = lo / d, hi / d
        tmin = np.nanmax(np.minimum(t1, t2), axis=-1)
        tmax = np.nanmin(np.maximum(t1, t2), axis=-1)
        consider(np.where(tmax >= tmin, tmin, np.inf), 'box')
    assert np.isfinite(t).all()
    return CameraFrame(horizon_deg, depth_m=t.astype(np.float32), instance_ids=ids)


def visible_fraction(ahead, lateral, horizons, k=11):
    """Fraction of k x k floor samples of a cell (borders included) that some frame sees."""
    s = (np.linspace(-0.5, 0.5, k) * 0.25)
    fwd, right = np.meshgrid(ahead * 0.25 + s, lateral * 0.25 + s, indexing='ij')
    pts = np.stack([fwd, right, np.zeros_like(fwd)], axis=-1).reshape(-1, 3)
    seen = np.zeros(len(pts), dtype=bool)
    f = (N / 2) / math.tan(math.radians(30))
    c = (N - 1) / 2
    for h in horizons:
        cam = (pts - [0, 0, EYE]) @ camera_rotation(h)  # ego -> camera (right, down, optical)
        z = cam[:, 2]
        with np.errstate(divide='ignore', invalid='ignore'):
            u, v = c + f * cam[:, 0] / z, c + f * cam[:, 1] / z
        in_image = (z > 0) & (u > -0.5) & (u < N - 0.5) & (v > -0.5) & (v < N - 0.5)
        # Occlusion by the box: does the segment eye -> point cross it?
        occluded = np.zeros(len(pts), dtype=bool)
        for i, p in enumerate(pts):
            dirn = p - [0, 0, EYE] + 1e-12
            lo = (np.array([BOX['fwd'][0], BOX['right'][0], BOX['up'][0]]) - [0, 0, EYE]) / dirn
            hi = (np.array([BOX['fwd'][1], BOX['right'][1], BOX['up'][1]]) - [0, 0, EYE]) / dirn
            tmin = np.max(np.minimum(lo, hi))
            tmax = np.min(np.maximum(lo, hi))
            occluded[i] = tmax >= tmin and 0 < tmin < 1 - 1e-9
        seen |= in_image & ~occluded & (p_behind_wall(pts) == 0)
    return seen.mean()


def p_behind_wall(pts):
    return (pts[:, 0] > WALL_FWD).astype(int)


BOX_CELLS = {(4, 2), (4, 3), (3, 2), (3, 3)}  # patch (i, j) = (9 - ahead, 3 + lateral)


@pytest.fixture(scope='module')
def frames():
    return [ray_cast(h) for h in (15, 30, 45)]


def test_synthesized_frames_are_sane(frames):
    # At horizon 45 the middle image row meets the floor 1.5 m ahead at planar depth
    # 1.5 * sqrt(2) whatever the column; column 211 looks ~0.5 m right, clear of the box.
    f45 = frames[2]
    assert f45.instance_ids[150, 211] == IDS['floor']
    assert f45.depth_m[150, 211] == pytest.approx(1.5 * math.sqrt(2), rel=0.01)
    assert f45.instance_ids[150, 150] == IDS['box']
    # The camera model's back-projection agrees with the synthesized geometry.
    pts = CameraModel().backproject(f45.depth_m, 45)
    floor = f45.instance_ids == IDS['floor']
    assert np.abs(pts[floor][:, 2]).max() < 1e-4
    assert np.abs(pts[f45.instance_ids == IDS['wall']][:, 0] - WALL_FWD).max() < 1e-4


def test_oracle_patch_matches_analytic_scene(frames):
    pred = OracleLocalPredictor(TABLE)
    assert isinstance(pred, LocalPredictor)
    patch = pred.predict(frames)
    assert patch.shape == (21, 10, 7) and patch.dtype == np.float32
    assert set(np.unique(patch)) <= {0.0, 1.0}
    dresser = map_channel('Dresser')
    # The box's footprint, exactly, on its channel; nothing on other object channels.
    got = {(int(i), int(j)) for i, j in zip(*np.nonzero(patch[dresser]), strict=True)}
    assert got == BOX_CELLS
    others = np.delete(np.arange(NAVIGABLE_CHANNEL), dresser)
    assert not patch[others].any()
    nav = patch[NAVIGABLE_CHANNEL]
    assert nav[9, 3] == 1  # the agent's own cell
    assert not nav[0].any()  # the wall row
    checked_free = checked_unseen = 0
    for i in range(10):
        for j in range(7):
            ahead, lateral = 9 - i, j - 3
            if (i, j) in BOX_CELLS or i == 0 or (i, j) == (9, 3):
                assert nav[i, j] == ((i, j) == (9, 3))
                continue
            frac = visible_fraction(ahead, lateral, (15, 30, 45))
            if frac >= 0.1:
                assert nav[i, j] == 1, (i, j, frac)
                checked_free += 1
            elif frac == 0:
                assert nav[i, j] == 0, (i, j)
                checked_unseen += 1
    assert checked_free >= 20 and checked_unseen >= 5
    # Cells right behind the box are in its shadow; near cells are below the view.
    assert nav[2, 3] == 0 and nav[8, 3] == 0
    assert nav[6, 3] == 1 and nav[7, 3] == 1


def test_single_frame_sees_less(frames):
    pred = OracleLocalPredictor(TABLE)
    up = pred.predict([frames[0]])  # horizon 15: floor from ~1.5 m out
    down = pred.predict([frames[2]])  # horizon 45: from 0.4 m
    nav_up, nav_down = up[NAVIGABLE_CHANNEL], down[NAVIGABLE_CHANNEL]
    assert nav_down[7, 3] == 1 and nav_up[7, 3] == 0  # 2 ahead: only looking down
    assert nav_up.sum() < nav_down.sum()
    # No cell has floor in one frame and an obstacle in another here, so the 3-frame patch
    # is the union of the single-frame ones.
    full = pred.predict(frames)[NAVIGABLE_CHANNEL]
    mid = pred.predict([frames[1]])[NAVIGABLE_CHANNEL]
    np.testing.assert_array_equal(full, np.maximum.reduce([nav_up, mid, nav_down]))


def test_mark_agent_cell_switch_and_input_checks(frames):
    patch = OracleLocalPredictor(TABLE, mark_agent_cell=False).predict(frames)
    assert patch[NAVIGABLE_CHANNEL, 9, 3] == 0  # not seen at horizons <= 45
    with pytest.raises(ValueError):
        OracleLocalPredictor(TABLE).predict([])
    with pytest.raises(ValueError):
        OracleLocalPredictor(TABLE).predict([frames[0], frames[0]])
    with pytest.raises(ValueError):
        OracleLocalPredictor(TABLE).predict([CameraFrame(30)])


def test_oracle_through_pipeline_lands_in_the_map_frame(frames):
    from amslam_mapping.pipeline import MappingPipeline

    slam = MappingPipeline(OracleLocalPredictor(TABLE))
    for f in frames:
        slam.observe(f, map_pose=(18, 18, 90))  # facing right on the map
    slam.flush()
    dresser = slam.semantic_map.channel('Dresser')
    # 5-6 cells ahead (+col) and 0..1 cells left (-row) of (18, 18).
    got = {(int(r), int(c)) for r, c in zip(*np.nonzero(dresser), strict=True)}
    assert got == {(17, 23), (18, 23), (17, 24), (18, 24)}
    assert slam.semantic_map.best_cell('Dresser', near=(18, 18)) == (18, 23)


def reference_patch(frames_: list[CameraFrame], table: dict[int, str], fill: int,
                    cam: CameraModel) -> np.ndarray:
    """The oracle patch the plain way: every pixel back-projected with CameraModel, counted in
    Python dictionaries (no memo, no lookup tables)."""
    floor, obstacle, seen, objects = {}, {}, {}, {}
    for f in frames_:
        pts = cam.backproject(f.depth_m, f.horizon_deg)
        for v in range(0, pts.shape[0]):
            for u in range(0, pts.shape[1]):
                p = pts[v, u]
                if not (np.isfinite(p).all() and f.depth_m[v, u] > 0):
                    continue
                i = 9 - math.floor(p[0] / 0.25 + 0.5)
                j = 3 + math.floor(p[1] / 0.25 + 0.5)
                if not (0 <= i < 10 and 0 <= j < 7):
                    continue
                seen[i, j] = seen.get((i, j), 0) + 1
                if p[2] <= 0.1:
                    floor[i, j] = floor.get((i, j), 0) + 1
                if 0.1 < p[2] <= 1.5:
                    obstacle[i, j] = obstacle.get((i, j), 0) + 1
                c = map_channel(table.get(int(f.instance_ids[v, u]), 'Wall'))
                if c is not None:
                    objects[c, i, j] = 1
    patch = np.zeros((21, 10, 7), np.float32)
    for (c, i, j) in objects:
        patch[c, i, j] = 1.0
    for i in range(10):
        for j in range(7):
            patch[NAVIGABLE_CHANNEL, i, j] = floor.get((i, j), 0) >= 1 and not obstacle.get((i, j))
    for ahead in range(fill, 0, -1):
        i = 9 - ahead
        for j in range(7):
            if not seen.get((i, j)):
                patch[NAVIGABLE_CHANNEL, i, j] = patch[NAVIGABLE_CHANNEL, i - 1, j]
    patch[NAVIGABLE_CHANNEL, 9, 3] = 1.0
    return patch


def test_vectorised_counts_equal_the_plain_reference_on_simulator_frames() -> None:
    """The fast path (memoised rays, id -> channel table, kept counts while the instance table
    does not change) gives exactly the plain computation's patches."""
    from amslam_sim.scenes import procedural
    from amslam_sim.simulator import SimConfig, Simulator

    sim = Simulator(SimConfig(width=60, height=60))
    procedural.start_layout(sim, 'kitchen', 0)
    table = {i: v.object_type for i, v in sim.instance_table().items()}
    shots = []
    for action in ('LookDown', 'RotateRight', 'MoveAhead', 'LookUp', 'LookUp'):
        sim.step(action)
        obs = sim.observe()
        shots.append(CameraFrame(sim.state.horizon_deg, obs.rgb, obs.depth, obs.instance_ids))
    content = 0.0
    for fill in (0, 1):
        cam = CameraModel(60, 60)
        predictor = OracleLocalPredictor(table, camera=cam, fill_blind_rows=fill)
        for k in range(len(shots)):
            group = shots[max(0, k - 2):k + 1]
            if len({f.horizon_deg for f in group}) < len(group):
                group = group[-1:]
            predictor.set_id_table(dict(table))            # the same table again: memo kept
            got = predictor.predict(group)
            np.testing.assert_array_equal(got, reference_patch(group, table, fill, cam))
            content += float(got.sum()) - 1.0               # beyond the agent's own cell
    assert content > 0                                       # the frames showed something
