"""Egocentric camera and the NumPy ray-box caster (RGB, planar depth and instance ids, one pass).

Camera (docs/conventions.md): pinhole, square pixels, ``f = (W / 2) / tan(fov / 2)``, principal
point ``((W - 1) / 2, (H - 1) / 2)``, eye at the agent's cell centre ``eye_height_m`` above the
floor; rotation clockwise from north, horizon positive looking down.

Why it is fast: with rotations in {0, 90, 180, 270} and a tilt about the camera's horizontal axis,
a ray's world component along the camera's lateral axis depends only on the pixel column, and its
other two components only on the row. The slab test of a box therefore splits into a per-column
interval and a per-row interval (1-D arrays for all boxes at once); the exact bounding rectangle
of each box on screen falls out of them (culling, and no near-plane special case), and only that
rectangle is combined in 2-D. The room shell (floor, ceiling, four walls) is the exit of the ray
from the room box, computed the same way over the whole image.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from amslam_sim.render.surface import Rays, SurfaceShader, SurfaceTables
from amslam_sim.world.catalogue import colour

# Faces: index 2 * axis + (1 if the outward normal points to +axis else 0).
FACE_NORMALS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]],
                        dtype=np.float64)
LIGHT_DIR = np.array([0.4, 0.6, 1.0]) / np.linalg.norm([0.4, 0.6, 1.0])
AMBIENT, DIFFUSE = 0.45, 0.55
SHADE = AMBIENT + DIFFUSE * np.maximum(0.0, FACE_NORMALS @ LIGHT_DIR)  # [6]

_TINY = 1e-9


@dataclass(frozen=True)
class CameraConfig:
    """Image size in pixels, field of view and eye height; ``near_m`` clips what is too close."""

    width: int = 300
    height: int = 300
    fov_deg: float = 60.0
    eye_height_m: float = 1.5
    near_m: float = 0.01

    @property
    def focal_px(self) -> float:
        return (self.width / 2) / math.tan(math.radians(self.fov_deg) / 2)


@dataclass(frozen=True)
class CameraPose:
    """Camera position (world metres) and orientation (degrees)."""

    x: float
    y: float
    z: float
    rotation_deg: int
    horizon_deg: float


@dataclass
class PackedScene:
    """Boxes to draw as arrays: ``lo``, ``hi`` [N, 3] metres, ``ids`` [N] instance ids.

    ``shell_lo``, ``shell_hi`` [3] bound the room interior; ``shell_ids`` [6] are the instance ids
    of its faces by face index (0: east wall, 1: west wall, 2: north wall, 3: south wall,
    4: ceiling, 5: floor). ``lut`` [(max_id + 1) * 6, 3] uint8 holds the shaded colour of each
    (instance, face) pair; with ``surface`` (textured, the varied appearance) ``lut`` is
    [(max_id + 1) * 6 * LEVELS, 3], the colour of texture level l at row ``(6 k + f) * LEVELS + l``.
    """

    lo: np.ndarray
    hi: np.ndarray
    ids: np.ndarray
    shell_lo: np.ndarray
    shell_hi: np.ndarray
    shell_ids: np.ndarray
    lut: np.ndarray
    surface: SurfaceTables | None = None


@dataclass
class RenderedFrame:
    """One rendered frame: ``depth`` float32 [H, W] (planar, metres), ``instance_ids`` int32
    [H, W], ``face`` int8 [H, W] (face index of the hit), the camera ``pose``, and (computed on
    first use) ``rgb`` uint8 [H, W, 3] (by ``shader``) and ``reach`` float32 [H, W]: horizontal
    distance (metres) from the camera's vertical axis to each pixel's hit point, which is what
    AI2-THOR's visibility distance limits. ``horizontal`` [H, W] is the horizontal ray length per
    metre of planar depth."""

    depth: np.ndarray
    instance_ids: np.ndarray
    face: np.ndarray
    pose: CameraPose | None = None
    horizontal: np.ndarray | None = None
    shader: Callable[[RenderedFrame], np.ndarray] | None = None

    @cached_property
    def rgb(self) -> np.ndarray:
        if self.shader is None:
            raise ValueError('frame without a shader: no rgb')
        return self.shader(self)

    @cached_property
    def reach(self) -> np.ndarray:
        if self.horizontal is None:
            raise ValueError('frame without ray geometry: no reach')
        return self.depth * self.horizontal


def colour_lut(types_by_id: dict[int, str]) -> np.ndarray:
    """[(max_id + 1) * 6, 3] uint8: colour of instance k seen on face f at row ``6 k + f``."""
    n = max(types_by_id, default=0) + 1
    base = np.zeros((n, 3))
    for iid, object_type in types_by_id.items():
        base[iid] = colour(object_type)
    shaded = base[:, None, :] * SHADE[None, :, None]
    return np.clip(np.rint(shaded), 0, 255).astype(np.uint8).reshape(n * 6, 3)


def _safe_inverse(d: np.ndarray) -> np.ndarray:
    return 1.0 / np.where(np.abs(d) < _TINY, np.copysign(_TINY, d), d)


class Renderer:
    """Casts one ray per pixel against a :class:`PackedScene` from a :class:`CameraPose`."""

    def __init__(self, config: CameraConfig) -> None:
        self.config = config
        f = config.focal_px
        self.a = (np.arange(config.width) - (config.width - 1) / 2) / f    # [W], right
        self.b = (np.arange(config.height) - (config.height - 1) / 2) / f  # [H], down
        # Ray length per unit of planar depth (the ray direction has unit optical-axis part).
        self.ray_norm = np.sqrt(1.0 + self.a[None, :] ** 2 + self.b[:, None] ** 2).astype(
            np.float32)
        self._horizontal: dict[float, np.ndarray] = {}
        self._k6 = np.empty((config.height, config.width), np.int32)
        self._surface = SurfaceShader(config.height, config.width)

    def horizontal_norm(self, horizon_deg: float) -> np.ndarray:
        """float32 [H, W]: horizontal length of each pixel's ray per unit of planar depth."""
        if horizon_deg not in self._horizontal:
            h = math.radians(horizon_deg)
            p = math.cos(h) - self.b * math.sin(h)
            self._horizontal[horizon_deg] = np.sqrt(p[:, None] ** 2 + self.a[None, :] ** 2) \
                .astype(np.float32)
        return self._horizontal[horizon_deg]

    # -- ray directions -------------------------------------------------------------------------
    def _directions(self, pose: CameraPose) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """(col_axis, d_col [W], d_rowh [H], d_z [H]): world ray components per column / row."""
        r = int(pose.rotation_deg) % 360
        h = math.radians(pose.horizon_deg)
        p = math.cos(h) - self.b * math.sin(h)
        dz = -math.sin(h) - self.b * math.cos(h)
        col_axis = 0 if r in (0, 180) else 1
        s_col = 1.0 if r in (0, 270) else -1.0
        s_row = 1.0 if r in (0, 90) else -1.0
        return col_axis, s_col * self.a, s_row * p, dz

    def world_points(self, pose: CameraPose, depth: np.ndarray, sel: np.ndarray) -> np.ndarray:
        """[K, 3] world points (metres) hit by the selected pixels (bool [H, W]) of a frame."""
        c, d_col, d_row, d_z = self._directions(pose)
        v, u = np.nonzero(sel)
        t = depth[v, u].astype(np.float64)
        out = np.empty((len(t), 3))
        out[:, c] = pose.x * (c == 0) + pose.y * (c == 1) + t * d_col[u]
        out[:, 1 - c] = (pose.y if c == 0 else pose.x) + t * d_row[v]
        out[:, 2] = pose.z + t * d_z[v]
        return out

    # -- rendering ------------------------------------------------------------------------------
    def render(self, scene: PackedScene, pose: CameraPose) -> RenderedFrame:
        """Render depth and instance ids; the shaded RGB follows when the frame's ``rgb`` is
        first read (visibility queries never pay for it)."""
        c, d_col, d_row, d_z = self._directions(pose)
        q = 1 - c
        o = np.array([pose.x, pose.y, pose.z])
        inv_c, inv_q, inv_z = _safe_inverse(d_col), _safe_inverse(d_row), _safe_inverse(d_z)
        col_face = (2 * c + (d_col < 0)).astype(np.int8)                   # [W]
        depth, face = self._shell(scene, o, c, q, inv_c, inv_q, inv_z, col_face, d_row, d_z)
        ids = scene.shell_ids[face].astype(np.int32)
        if len(scene.ids):
            self._boxes(scene, o, c, q, inv_c, inv_q, inv_z, col_face, d_row, d_z,
                        depth, face, ids)
        return RenderedFrame(depth, ids, face, pose, self.horizontal_norm(pose.horizon_deg),
                             lambda frame: self.shade(scene, frame))

    def shade(self, scene: PackedScene, frame: RenderedFrame) -> np.ndarray:
        """uint8 [H, W, 3]: flat colour per (instance, face), or with ``scene.surface`` the
        texture level of each hit point (in the object's frame) looked up per (instance, face)."""
        k6 = np.multiply(frame.instance_ids, 6, out=self._k6)
        k6 += frame.face
        if scene.surface is not None and frame.pose is not None:
            c, d_col, d_row, d_z = self._directions(frame.pose)
            p = frame.pose
            rays = Rays(c, d_col, d_row, d_z, (p.x, p.y, p.z))
            k6 = self._surface.lut_rows(scene.surface, rays, frame.depth, frame.face, k6)
        return np.take(scene.lut, k6, axis=0)

    def _shell(self, scene: PackedScene, o: np.ndarray, c: int, q: int, inv_c: np.ndarray,
               inv_q: np.ndarray, inv_z: np.ndarray, col_face: np.ndarray, d_row: np.ndarray,
               d_z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Exit distance from the room box and the face it exits through, [H, W] each."""
        lo, hi = scene.shell_lo, scene.shell_hi
        t_col = np.maximum((lo[c] - o[c]) * inv_c, (hi[c] - o[c]) * inv_c)    # [W]
        t_q = np.maximum((lo[q] - o[q]) * inv_q, (hi[q] - o[q]) * inv_q)      # [H]
        t_z = np.maximum((lo[2] - o[2]) * inv_z, (hi[2] - o[2]) * inv_z)      # [H]
        row_face = np.where(t_z < t_q, 4 + (d_z < 0), 2 * q + (d_row < 0)).astype(np.int8)
        t_row = np.minimum(t_q, t_z)
        depth = np.minimum(t_row[:, None], t_col[None, :]).astype(np.float32)
        face = np.where(t_col[None, :] < t_row[:, None], col_face[None, :], row_face[:, None])
        return depth, face.astype(np.int8)

    def _boxes(self, scene: PackedScene, o: np.ndarray, c: int, q: int, inv_c: np.ndarray,
               inv_q: np.ndarray, inv_z: np.ndarray, col_face: np.ndarray, d_row: np.ndarray,
               d_z: np.ndarray, depth: np.ndarray, face: np.ndarray, ids: np.ndarray) -> None:
        """Z-buffer every box into depth / face / ids within its exact screen rectangle
        (2-D work in float32; the 1-D slab intervals are computed in float64)."""
        lo, hi, near = scene.lo, scene.hi, self.config.near_m
        cn, cf = _slab(lo[:, c] - o[c], hi[:, c] - o[c], inv_c)                 # [N, W]
        qn, qf = _slab(lo[:, q] - o[q], hi[:, q] - o[q], inv_q)                 # [N, H]
        zn, zf = _slab(lo[:, 2] - o[2], hi[:, 2] - o[2], inv_z)                 # [N, H]
        rn = np.maximum(np.maximum(qn, zn), near)
        rf = np.minimum(qf, zf)
        row_face = np.where(zn > qn, (4 + (d_z < 0))[None, :], (2 * q + (d_row < 0))[None, :])
        row_ok, col_ok = rn < rf, cn < cf
        inside = np.all((lo < o) & (o < hi), axis=1)
        rows_any, cols_any = row_ok.any(axis=1), col_ok.any(axis=1)
        todo = np.flatnonzero(rows_any & cols_any & ~inside)
        if not len(todo):
            return
        h, w = depth.shape
        v0 = np.argmax(row_ok, axis=1)
        v1 = h - np.argmax(row_ok[:, ::-1], axis=1)
        u0 = np.argmax(col_ok, axis=1)
        u1 = w - np.argmax(col_ok[:, ::-1], axis=1)
        row_face = row_face.astype(np.int8)
        rn, rf, cn, cf = (a.astype(np.float32) for a in (rn, rf, cn, cf))
        box_ids = scene.ids
        for k in todo:
            a0, a1, b0, b1 = v0[k], v1[k], u0[k], u1[k]
            rnk, cnk = rn[k, a0:a1, None], cn[k, None, b0:b1]
            tn = np.maximum(rnk, cnk)
            zr = depth[a0:a1, b0:b1]
            lim = np.minimum(rf[k, a0:a1, None], cf[k, None, b0:b1])
            np.minimum(lim, zr, out=lim)
            hit = tn < lim
            np.copyto(zr, tn, where=hit)
            np.copyto(ids[a0:a1, b0:b1], box_ids[k], where=hit)
            fk = np.where(cnk > rnk, col_face[None, b0:b1], row_face[k, a0:a1, None])
            np.copyto(face[a0:a1, b0:b1], fk, where=hit)


def _slab(lo_rel: np.ndarray, hi_rel: np.ndarray, inv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit parameters [N, K] of rays (inverse components ``inv`` [K]) for N slabs."""
    t1 = lo_rel[:, None] * inv[None, :]
    t2 = hi_rel[:, None] * inv[None, :]
    return np.minimum(t1, t2), np.maximum(t1, t2)
