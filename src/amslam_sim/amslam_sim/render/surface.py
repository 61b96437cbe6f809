"""Per-pixel surface texture: the atlas level of each pixel's hit point, in the object's frame.

A pixel that hits face ``f`` of instance ``i`` reads row ``k6 = 6 i + f`` of the tables. Surface
coordinates, in texels (:data:`~amslam_sim.render.textures.TEXELS_PER_M` per metre, world
coordinates shifted by :data:`WORLD_SHIFT` texels to stay positive): on vertical faces
``s = x + y`` (one of the two is constant on the face, so ``s`` runs along it) and ``u = z``; on
horizontal faces ``s = x`` and ``u = y + z`` (``z`` is constant there). The row's offsets (the
object's own origin and a per-instance shift) are subtracted, so the texture is fixed to the
object: it stays put as the camera moves and moves with the object. Texel coordinates wrap every
:data:`~amslam_sim.render.textures.TEXELS` (the tiles are periodic).

Cost: about 25 whole-image NumPy operations (two of them small-table gathers) into buffers
kept between frames: allocating fresh image-sized temporaries costs more than the arithmetic.
One gather fetches a row's texel offsets and pattern slot together, packed into one int32
(:func:`pack_rows`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from amslam_sim.render.textures import LEVELS, PATTERNS, TEXELS, TEXELS_PER_M

WORLD_SHIFT = 8192.0       # texels added to world x, y, z (keeps coordinates > 0 down to -64 m)
_MASK = TEXELS - 1
_BITS = TEXELS.bit_length() - 1
assert 1 << _BITS == TEXELS, 'TEXELS must be a power of two'
# Packed differences D = ((u - u0) << U_AT) + (s - s0) + (slot << SLOT_AT): s - s0 < 2^14 and
# u - u0 < 2^13 texels (surfaces up to 128 m and 64 m), pattern slots < 16.
U_AT, SLOT_AT = 14, 27
assert len(PATTERNS) <= 16 and 2 * _BITS <= U_AT
_U_MASK = _MASK << _BITS            # u's texel bits once moved from bit U_AT to bit _BITS
_SLOT_MASK = ~((1 << 2 * _BITS) - 1)  # the slot once moved from bit SLOT_AT to bit 2 * _BITS


@dataclass(frozen=True)
class SurfaceTables:
    """Texture lookup per (instance, face) row: ``packed`` int32 [R] (:func:`pack_rows`: texel
    offsets and pattern slot) and ``atlas`` uint8 [P * T * T]
    (:func:`amslam_sim.render.textures.atlas`)."""

    packed: np.ndarray
    atlas: np.ndarray


def pack_rows(s0: np.ndarray, u0: np.ndarray, slot: np.ndarray) -> np.ndarray:
    """int32 [R]: ``(u0 << U_AT) + s0 - (slot << SLOT_AT)`` from int64 [R] texel offsets (each at
    most the smallest coordinate of the row's surface, in shifted texels) and pattern slots, so
    that a pixel's ``((u << U_AT) + s) - packed`` holds ``s - s0``, ``u - u0`` and the slot in
    separate bits."""
    return ((u0 << U_AT) + s0 - (slot << SLOT_AT)).astype(np.int32)


@dataclass(frozen=True)
class Rays:
    """World ray components of a frame (see ``Renderer._directions``): the world axis (0: x,
    1: y) that varies along image columns, its component per column ``d_col`` [W], the other
    horizontal component per row ``d_row`` [H], the vertical one ``d_z`` [H], and the camera
    position (metres)."""

    col_axis: int
    d_col: np.ndarray
    d_row: np.ndarray
    d_z: np.ndarray
    origin: tuple[float, float, float]


def surface_origins(lo: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """int64 [K, 2, 2]: (s0, u0) of vertical (``[:, 0]``) and horizontal (``[:, 1]``) faces of K
    objects whose bounding boxes start at ``lo`` [K, 3] (metres), their textures shifted by
    ``shift`` [K, 2] texels (>= 1, so that float error never makes a coordinate < its origin)."""
    x, y, z = (TEXELS_PER_M * lo[:, k] + WORLD_SHIFT for k in range(3))
    s, u = shift[:, 0], shift[:, 1]
    out = np.stack([np.stack([x + y - s, z - u], -1), np.stack([x - s, y + z - u], -1)], 1)
    return np.floor(out).astype(np.int64)


class SurfaceShader:
    """Turns a frame's depth, faces and (instance, face) rows into LUT rows
    ``k6 * LEVELS + level``, with work buffers reused from frame to frame (one image size)."""

    def __init__(self, height: int, width: int) -> None:
        shape = (height, width)
        self._f = [np.empty(shape, np.float32) for _ in range(4)]
        self._i = [np.empty(shape, np.int32) for _ in range(3)]
        self._horizontal = np.empty(shape, np.bool_)
        self._level = np.empty(shape, np.uint8)

    def lut_rows(self, tables: SurfaceTables, rays: Rays, depth: np.ndarray, face: np.ndarray,
                 k6: np.ndarray) -> np.ndarray:
        """int32 [H, W]: ``k6`` (int32 [H, W], overwritten) times LEVELS plus each pixel's level;
        ``depth`` float32 [H, W] planar metres, ``face`` int8 [H, W]."""
        s, u = self._coords(rays, depth, face)
        si, ui, g = self._i
        si[...] = s
        ui[...] = u
        ui <<= U_AT
        ui += si
        np.take(tables.packed, k6, out=g, mode='clip')
        ui -= g                                  # D: (u - u0), (s - s0) and the slot
        np.right_shift(ui, SLOT_AT - 2 * _BITS, out=si)
        si &= _SLOT_MASK                         # slot * T * T
        np.right_shift(ui, U_AT - _BITS, out=g)
        g &= _U_MASK                             # (u mod T) * T
        si |= g
        ui &= _MASK                              # s mod T
        ui |= si
        np.take(tables.atlas, ui, out=self._level, mode='clip')
        k6 *= LEVELS
        k6 += self._level
        return k6

    def _coords(self, rays: Rays, depth: np.ndarray,
                face: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(s, u) float32 [H, W] surface coordinates in shifted texels."""
        a, b, z, t = self._f
        k, o = np.float32(TEXELS_PER_M), rays.origin
        c = rays.col_axis
        shift = [np.float32(TEXELS_PER_M * v + WORLD_SHIFT) for v in o]
        np.multiply(depth, (rays.d_col * k).astype(np.float32)[None, :], out=a)
        a += shift[c]
        np.multiply(depth, (rays.d_row * k).astype(np.float32)[:, None], out=b)
        b += shift[1 - c]
        np.multiply(depth, (rays.d_z * k).astype(np.float32)[:, None], out=z)
        z += shift[2]
        x, y = (a, b) if c == 0 else (b, a)
        np.greater_equal(face, 4, out=self._horizontal)
        np.multiply(y, self._horizontal, out=t)  # y on horizontal faces, else 0
        x += y
        x -= t                                   # s: x + y on vertical faces, x on horizontal
        z += t                                   # u: z on vertical faces, y + z on horizontal
        return x, z
