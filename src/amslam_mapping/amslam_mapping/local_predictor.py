"""The Neural SLAM local map predictor: the observations at one pose -> an egocentric patch.

The paper's predictor is a CNN over the images taken at 3 horizons at one ``(x, y, r)``; it
outputs the ``(N_large + 1) x 10 x 7`` partial map in front of the agent. :class:`LocalPredictor`
is that interface; :class:`OracleLocalPredictor` is a *ground-truth* stand-in that projects the
simulator's depth and instance ids, for running and testing the pipeline before the CNN exists.

Output patch: ``float32 [21, 10, 7]`` confidences in [0, 1], egocentric ``[C, D, W]`` with the far
row first: ``[:, 9, 3]`` is the agent's own cell, ``[:, 0, 3]`` is 9 cells ahead, column 0 is 3
cells to the left. Channels 0..19 are ``LARGE_TYPES``, channel 20 is navigable.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from amslam_common.map_frame import CELL_SIZE_M
from amslam_common.registry import Registry
from amslam_common.vocabulary import MAP_CHANNELS, NAVIGABLE_CHANNEL, map_channel

from .camera import CameraModel
from .instance_table import IdTableEntry, types_of
from .observations import CameraFrame

LOCAL_DEPTH = 10
"""Rows of the local patch: the agent's row and 9 ahead."""
LOCAL_WIDTH = 7
"""Columns of the local patch: the agent's column and 3 on each side."""
N_MAP_CHANNELS = len(MAP_CHANNELS)
"""21: the 20 large types and navigable."""
LOCAL_ANCHOR = (LOCAL_DEPTH - 1, LOCAL_WIDTH // 2)
"""The agent's cell in the local patch, ``(9, 3)``."""
MAX_FRAMES = 3
"""Frames per pose the predictor consumes (the zigzag gives 3 horizons)."""
_COUNT_CACHE_SIZE = 8
_Counts = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class LocalPredictor(ABC):
    """Interface of the local map predictor (implemented by the learned CNN later).

    ``needs_ground_truth``: the predictor reads ``frame.depth_m`` / ``frame.instance_ids`` and
    the instance table (an ORACLE); learned predictors read ``frame.rgb`` only.
    """

    depth: int = LOCAL_DEPTH
    width: int = LOCAL_WIDTH
    n_channels: int = N_MAP_CHANNELS
    needs_ground_truth: bool = False

    def set_id_table(self, id_table: Mapping[int, IdTableEntry]) -> None:  # noqa: B027
        """The simulator's instance table of the step (only ORACLE predictors use it)."""

    @abstractmethod
    def predict(self, frames: Sequence[CameraFrame]) -> np.ndarray:
        """Patch ``float32 [21, 10, 7]`` in [0, 1] from up to 3 frames taken at one (x, y, r).

        Each frame carries its own horizon; the frames are at different horizons.
        """

    @staticmethod
    def check_frames(frames: Sequence[CameraFrame]) -> None:
        """Validate the predictor input (1..3 frames, distinct horizons)."""
        if not 1 <= len(frames) <= MAX_FRAMES:
            raise ValueError(f'1 to {MAX_FRAMES} frames expected, got {len(frames)}')
        horizons = [f.horizon_deg for f in frames]
        if len(set(horizons)) != len(horizons):
            raise ValueError(f'frames must be at distinct horizons, got {horizons}')


LOCAL_PREDICTORS: Registry[LocalPredictor] = Registry('local_predictor')
"""The local predictors by name; factories take the mapping node's parameters."""


class OracleLocalPredictor(LocalPredictor):
    """ORACLE local predictor: projects ground-truth depth and instance ids (no learning).

    For every pixel of every frame the planar depth is back-projected with the camera model and
    the frame's horizon to an egocentric point (forward, right, height above floor). Points fall
    into the patch cell ``ahead = round(forward / 0.25)``, ``lateral = round(right / 0.25)``.

    - navigable (channel 20) = 1 where at least ``min_floor_points`` points have
      ``height <= floor_max_height_m`` and *no* point has
      ``obstacle_min_height_m < height <= obstacle_max_height_m``; the agent's own cell is
      navigable when ``mark_agent_cell`` (the agent stands on it);
    - large-type channel ``c`` = 1 where at least ``min_object_points`` pixels of instances whose
      type maps to ``c`` (``map_channel``, so ``SinkBasin`` -> ``Sink``) have their ground footprint
      (any height);
    - everything else, including unobserved cells, is 0;
    - with ``fill_blind_rows = k > 0``: the first ``k`` rows ahead of the agent are below the
      view at horizons <= 45 (the lowest ray meets the floor about 0.4 m ahead). An unobserved
      cell there (no point at all) takes the navigability of the cell just beyond it in the same
      column: the rays to that cell passed over it without meeting an obstacle (free-space
      carving). Off by default (strictly what the pixels show); mapping_node turns it on,
      since otherwise the agent's neighbours are never navigable and nothing can plan a first
      move.

    Args:
        id_table: instance id -> object type / objectId / (objectId, type); ids not in it are
            treated as structure (they still count for navigability).
        camera: the camera model (defaults: 300 x 300, 60 deg, eye 1.5 m).
    """

    needs_ground_truth = True

    def __init__(self, id_table: Mapping[int, IdTableEntry], camera: CameraModel | None = None,
                 floor_max_height_m: float = 0.1, obstacle_min_height_m: float = 0.1,
                 obstacle_max_height_m: float | None = None, min_floor_points: int = 1,
                 min_object_points: int = 1, mark_agent_cell: bool = True,
                 fill_blind_rows: int = 0) -> None:
        self.camera = camera or CameraModel()
        self.floor_max_height_m = floor_max_height_m
        self.obstacle_min_height_m = obstacle_min_height_m
        self.obstacle_max_height_m = (self.camera.eye_height_m if obstacle_max_height_m is None
                                      else obstacle_max_height_m)
        self.min_floor_points = min_floor_points
        self.min_object_points = min_object_points
        self.mark_agent_cell = mark_agent_cell
        if not 0 <= fill_blind_rows < LOCAL_ANCHOR[0]:
            raise ValueError(f'fill_blind_rows must be in [0, {LOCAL_ANCHOR[0] - 1}]')
        self.fill_blind_rows = fill_blind_rows
        self._counts: OrderedDict[int, tuple[CameraFrame, _Counts]] = OrderedDict()
        self._rays: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._id_channel: dict[int, int | None] | None = None
        self.set_id_table(id_table)

    def set_id_table(self, id_table: Mapping[int, IdTableEntry]) -> None:
        """Replace the instance table (e.g. after slicing created new instances).

        The memoised per-frame counts stay valid when no id changes its map channel.
        """
        channels = {i: map_channel(t) for i, t in types_of(id_table).items()}
        if channels == self._id_channel:
            return
        self._id_channel = channels
        self._counts.clear()
        known = {i: c for i, c in channels.items() if c is not None and i >= 0}
        # channel of id i at _lut[i]; ids outside [0, max] read the -1 sentinel at the end
        self._lut = np.full((max(known) + 2) if known else 1, -1, dtype=np.int64)
        for i, c in known.items():
            self._lut[i] = c

    def _channels_of(self, ids: np.ndarray) -> np.ndarray:
        """Map channel (-1 for none) of every pixel of an ``int [H, W]`` id image."""
        index = np.asarray(ids, dtype=np.int64)
        outside = (index < 0) | (index >= len(self._lut) - 1)
        return self._lut[np.where(outside, len(self._lut) - 1, index)]

    def _rays_at(self, horizon_deg: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(forward, right, up) per metre of depth of every pixel at a horizon, memoised."""
        rays = self._rays.get(horizon_deg)
        if rays is None:
            d = self.camera.ray_directions(horizon_deg)
            rays = (np.ascontiguousarray(d[..., 0]), np.ascontiguousarray(d[..., 1]),
                    np.ascontiguousarray(d[..., 2]))
            self._rays[horizon_deg] = rays
        return rays

    def predict(self, frames: Sequence[CameraFrame]) -> np.ndarray:
        self.check_frames(frames)
        n_cells = self.depth * self.width
        floor = np.zeros(n_cells, dtype=np.int64)
        obstacle = np.zeros(n_cells, dtype=np.int64)
        objects = np.zeros((self.n_channels - 1) * n_cells, dtype=np.int64)
        seen = np.zeros(n_cells, dtype=np.int64)
        for frame in frames:
            f_floor, f_obstacle, f_objects, f_seen = self._frame_counts(frame)
            floor += f_floor
            obstacle += f_obstacle
            objects += f_objects
            seen += f_seen
        patch = np.zeros((self.n_channels, self.depth, self.width), dtype=np.float32)
        patch[:NAVIGABLE_CHANNEL] = (objects.reshape(-1, self.depth, self.width)
                                     >= self.min_object_points)
        nav = ((floor >= self.min_floor_points) & (obstacle == 0)).reshape(self.depth,
                                                                         self.width)
        self._fill_blind(nav, seen.reshape(self.depth, self.width) > 0)
        patch[NAVIGABLE_CHANNEL] = nav
        if self.mark_agent_cell:
            patch[NAVIGABLE_CHANNEL, LOCAL_ANCHOR[0], LOCAL_ANCHOR[1]] = 1.0
        return patch

    def _fill_blind(self, nav: np.ndarray, seen: np.ndarray) -> None:
        """Unseen cells of the first ``fill_blind_rows`` rows ahead copy the cell beyond."""
        for ahead in range(self.fill_blind_rows, 0, -1):
            i = LOCAL_ANCHOR[0] - ahead
            blind = ~seen[i]
            nav[i, blind] = nav[i - 1, blind]

    def _frame_counts(self, frame: CameraFrame) -> _Counts:
        """Per-cell point counts of one frame (floor, obstacle, objects), memoised per frame.

        A frame is predicted once alone and again with the other frames of its pose (the
        mapping node previews the current pose's map at every frame), so the counts of the last
        few frames are kept, keyed by the frame object itself.
        """
        cached = self._counts.get(id(frame))
        if cached is not None and cached[0] is frame:
            return cached[1]
        counts = self._count_points(frame)
        self._counts[id(frame)] = (frame, counts)
        while len(self._counts) > _COUNT_CACHE_SIZE:
            self._counts.popitem(last=False)
        return counts

    def _count_points(self, frame: CameraFrame) -> _Counts:
        """Per-cell counts of one frame's points, as CameraModel.backproject places them.

        Floor (height <= floor_max) and obstacle (obstacle_min < height <= obstacle_max)
        points, object pixels per channel, and every point in the patch (``seen``).
        """
        if frame.depth_m is None or frame.instance_ids is None:
            raise ValueError('OracleLocalPredictor needs depth_m and instance_ids')
        cam = self.camera
        if frame.depth_m.shape != (cam.height, cam.width):
            raise ValueError(f'depth must be [{cam.height}, {cam.width}], got '
                             f'{frame.depth_m.shape}')
        n_cells = self.depth * self.width
        depth = frame.depth_m.astype(np.float64)
        ray_fwd, ray_right, ray_up = self._rays_at(frame.horizon_deg)
        fwd, right = ray_fwd * depth, ray_right * depth
        h = ray_up * depth
        h += cam.eye_height_m
        ok = np.isfinite(fwd) & np.isfinite(right) & np.isfinite(h) & (frame.depth_m > 0)
        with np.errstate(invalid='ignore'):
            i = LOCAL_ANCHOR[0] - np.floor(fwd / CELL_SIZE_M + 0.5)
            j = LOCAL_ANCHOR[1] + np.floor(right / CELL_SIZE_M + 0.5)
            ok &= (i >= 0) & (i < self.depth) & (j >= 0) & (j < self.width)
        cell = (i[ok] * self.width + j[ok]).astype(np.int64)
        h_ok = h[ok]
        is_obst = (h_ok > self.obstacle_min_height_m) & (h_ok <= self.obstacle_max_height_m)
        floor = np.bincount(cell[h_ok <= self.floor_max_height_m], minlength=n_cells)
        obstacle = np.bincount(cell[is_obst], minlength=n_cells)
        seen = np.bincount(cell, minlength=n_cells)
        chan = self._channels_of(frame.instance_ids)[ok]
        is_obj = chan >= 0
        objects = np.bincount(chan[is_obj] * n_cells + cell[is_obj],
                              minlength=(self.n_channels - 1) * n_cells)
        return floor, obstacle, objects, seen


@LOCAL_PREDICTORS.register('oracle', 'ORACLE: ground-truth depth and instance ids projected')
def oracle_local_predictor(settings: Any) -> LocalPredictor:
    """The ORACLE predictor with the node's ``oracle_fill_blind_rows``."""
    return OracleLocalPredictor({}, fill_blind_rows=int(settings.oracle_fill_blind_rows))


LOCAL_PREDICTORS.register_lazy(
    'neural', 'amslam_mapping.neural_predictor:from_parameters',
    'the Neural SLAM CNN on the RGB frames (checkpoint local_predictor_checkpoint, '
    "'' = the shipped one; docs/neural_slam.md)")
