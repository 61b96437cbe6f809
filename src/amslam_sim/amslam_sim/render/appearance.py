"""How a scene looks: per-instance materials, per-scene lighting and per-frame sensor noise.

``flat`` (the original look): one flat colour per type (:func:`amslam_sim.world.catalogue.colour`)
under a fixed light. ``varied`` (the default of :class:`~amslam_sim.simulator.SimConfig`): each
instance draws its colours and surface patterns from its material family
(:mod:`amslam_sim.render.materials`), the scene draws a light (direction, intensity, colour
temperature) and the materials of its walls, floor and ceiling, and every frame gets sensor
noise. Everything is a pure function of the appearance key (the episode's split, index and
seed), the objectId and, for the noise, the step: identical across processes and runs.
Ground truth (depth, instance ids, states) never depends on the appearance.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cache, cached_property

import numpy as np

from amslam_sim.render import materials as mat
from amslam_sim.render.surface import pack_rows, surface_origins
from amslam_sim.render.textures import LEVELS, TEXELS, TWO_TONE, pattern_index
from amslam_sim.world.scene import SceneObject

APPEARANCES: tuple[str, ...] = ('varied', 'flat')
FACE_NORMALS = np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]],
                        dtype=np.float64)
# Colours stay within [NOISE_MAX, 255 - NOISE_MAX] so that noise is added in uint8 exactly.
NOISE_MAX = 6


def check_appearance(name: str) -> str:
    """The name if it is a known appearance; raises ValueError naming the known ones."""
    if name not in APPEARANCES:
        raise ValueError(f'unknown appearance {name!r}; known: {", ".join(APPEARANCES)}')
    return name


def stable_seed(*parts: object) -> int:
    """A 63-bit seed from the parts' text (the same in every process, unlike ``hash``)."""
    text = '\x1f'.join(str(p) for p in parts).encode()
    return int.from_bytes(hashlib.blake2b(text, digest_size=8).digest(), 'little') >> 1


def kelvin_tint(kelvin: float, white_balance: float = 0.6) -> np.ndarray:
    """[3] RGB gains of a black body at ``kelvin`` relative to 6500 K (Planck's law sampled at
    610, 550 and 465 nm) after the camera's white balance has removed the fraction
    ``white_balance`` of the cast (in log gain), scaled to mean 1."""
    wavelengths = np.array([610e-9, 550e-9, 465e-9])

    def planck(t: float) -> np.ndarray:
        return 1.0 / (wavelengths ** 5 * np.expm1(1.4388e-2 / (wavelengths * t)))

    gain = (planck(kelvin) / planck(6500.0)) ** (1.0 - white_balance)
    return gain / gain.mean()


@dataclass(frozen=True)
class Lighting:
    """A directional light: ``direction`` [3] unit vector towards the light (world, z up),
    ``ambient`` and ``diffuse`` intensities, colour temperature ``kelvin``."""

    direction: tuple[float, float, float]
    ambient: float
    diffuse: float
    kelvin: float = 6500.0

    def face_shade(self) -> np.ndarray:
        """[6, 3] RGB gain per face index (Lambert: ambient + diffuse * max(0, n.L), tinted)."""
        lambert = self.ambient + self.diffuse * np.maximum(0.0, FACE_NORMALS @ self.direction)
        return lambert[:, None] * kelvin_tint(self.kelvin)[None, :]


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    n = float(np.linalg.norm(v))
    return (v[0] / n, v[1] / n, v[2] / n)


FLAT_LIGHTING = Lighting(_unit((0.4, 0.6, 1.0)), 0.45, 0.55)


def draw_lighting(rng: np.random.Generator) -> Lighting:
    """A scene's light: any azimuth, 25-75 deg elevation, warm to cool white."""
    azimuth, elevation = rng.uniform(0, 2 * np.pi), np.radians(rng.uniform(25, 75))
    direction = (np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                 np.sin(elevation))
    return Lighting(_unit(direction), rng.uniform(0.35, 0.6), rng.uniform(0.35, 0.65),
                    rng.uniform(2700, 7500))


@dataclass(frozen=True)
class Surface:
    """How one kind of face (sides or tops) of an instance looks: atlas ``pattern`` slot and the
    colour ramp from level 0 (``lo``) to the top level (``hi``), RGB [3] in [0, 1]."""

    pattern: int
    lo: np.ndarray
    hi: np.ndarray


@dataclass(frozen=True)
class Material:
    """An instance's look: ``side`` (faces 0-3) and ``top`` (faces 4-5) surfaces and its texture
    shift (texels along s and u, in [1, TEXELS))."""

    side: Surface
    top: Surface
    shift: tuple[float, float]

    @cached_property
    def ends(self) -> np.ndarray:
        """[2, 2, 3]: (sides, tops) x (lo, hi) RGB ramp ends."""
        return np.array([[self.side.lo, self.side.hi], [self.top.lo, self.top.hi]])


def _surface(fam: mat.Family, main: np.ndarray, pattern: str,
             rng: np.random.Generator) -> Surface:
    contrast = rng.uniform(*fam.contrast)
    if pattern in TWO_TONE:
        independent = rng.random() < 0.5
        second = mat.draw_colour(fam, rng) if independent else main * rng.uniform(0.35, 0.75)
        lo = main + (second - main) * min(1.0, 2.5 * contrast)
        return Surface(pattern_index(pattern), lo, main)
    return Surface(pattern_index(pattern), main * (1.0 - contrast),
                   np.clip(main * (1.0 + 0.3 * contrast), 0.0, 1.0))


def material_key(object_id: str, object_type: str) -> str:
    """The objectId whose material an object takes: its own, or for a slice the whole's."""
    whole, _, piece = object_id.rpartition('|')
    return whole if whole and piece.startswith(f'{object_type}_') else object_id


class Appearance:
    """The varied look of one episode: materials drawn per instance, one light per scene."""

    def __init__(self, key: str) -> None:
        self.key = key
        self.seed = stable_seed('appearance', key)
        self.lighting = draw_lighting(self._rng('lighting'))
        self._palettes: dict[str, list[np.ndarray]] = {}
        self._materials: dict[str, Material] = {}

    @classmethod
    def for_episode(cls, split: str, index: int, seed: int, scene_name: str = '') -> Appearance:
        return cls(f'{split}/{index}/{seed}/{scene_name}')

    def _rng(self, *parts: object) -> np.random.Generator:
        return np.random.default_rng(stable_seed(self.seed, *parts))

    def _palette(self, fam: mat.Family) -> list[np.ndarray]:
        if fam.name not in self._palettes:
            rng = self._rng('palette', fam.name)
            self._palettes[fam.name] = [mat.draw_colour(fam, rng) for _ in range(fam.palette)]
        return self._palettes[fam.name]

    def material(self, obj: SceneObject) -> Material:
        """The instance's material (drawn once per objectId, then kept); the pieces of a sliced
        object (objectId ``<whole>|<PieceType>_<k>``) look like the whole."""
        key = material_key(obj.object_id, obj.object_type)
        if key not in self._materials:
            self._materials[key] = self._draw(key, obj.object_type)
        return self._materials[key]

    def _draw(self, object_id: str, object_type: str) -> Material:
        fam = mat.family_of(object_type)
        rng = self._rng('instance', object_id)
        if fam.shared > 0 and rng.random() < fam.shared:
            palette = self._palette(fam)
            main = mat.jitter(palette[int(rng.integers(len(palette)))], rng)
        else:
            main = mat.draw_colour(fam, rng)
        side_name = fam.patterns[int(rng.integers(len(fam.patterns)))]
        top_name = side_name if rng.random() < 0.6 else \
            fam.patterns[int(rng.integers(len(fam.patterns)))]
        side = _surface(fam, main, side_name, rng)
        top = side if top_name == side_name else _surface(fam, main, top_name, rng)
        shift = (float(rng.uniform(1, TEXELS)), float(rng.uniform(1, TEXELS)))
        return Material(side, top, shift)


@cache
def _noise_buffer(n: int) -> np.ndarray:
    """uint8 [n + _NOISE_PAD]: triangular noise in [0, 2 NOISE_MAX] (fixed seed)."""
    rng = np.random.default_rng(7)
    size = n + _NOISE_PAD
    half = rng.integers(0, NOISE_MAX + 1, size, dtype=np.uint8)
    half += rng.integers(0, NOISE_MAX + 1, size, dtype=np.uint8)
    half.setflags(write=False)
    return half


_NOISE_PAD = 1 << 16


def add_sensor_noise(rgb: np.ndarray, seed: int, step: int, *view: object) -> np.ndarray:
    """uint8 [H, W, 3]: ``rgb`` (values in [NOISE_MAX, 255 - NOISE_MAX]) plus zero-mean noise of
    at most NOISE_MAX levels per channel, the same for the same (seed, step, view); ``view``
    (e.g. the camera pose) tells apart frames taken at one step; a new array."""
    n = rgb.size
    start = stable_seed('noise', seed, step, *view) % _NOISE_PAD
    out = rgb + _noise_buffer(n)[start:start + n].reshape(rgb.shape)
    out -= np.uint8(NOISE_MAX)
    return out


# -- tables for the renderer ----------------------------------------------------------------------
_FACE_KIND = np.array([0, 0, 0, 0, 1, 1])   # sides, sides, sides, sides, bottom, top


def colour_rows(look: Appearance, rows: list[tuple[int, Material]], n: int) -> np.ndarray:
    """uint8 [n * 6 * LEVELS, 3]: the shaded colour of level l on face f of instance i at row
    ``(6 i + f) * LEVELS + l``, for instances ``rows`` [(instance id, material)], ids < n."""
    ends = np.full((n, 2, 2, 3), 0.5)
    if rows:
        ends[[i for i, _ in rows]] = np.stack([m.ends for _, m in rows])
    t = np.linspace(0.0, 1.0, LEVELS)[None, None, :, None]
    ramps = ends[:, :, :1] + t * (ends[:, :, 1:] - ends[:, :, :1])         # [n, 2, L, 3]
    shaded = 255.0 * ramps[:, _FACE_KIND] * look.lighting.face_shade()[None, :, None, :]
    lut = np.clip(np.rint(shaded), NOISE_MAX, 255 - NOISE_MAX).astype(np.uint8)
    return lut.reshape(n * 6 * LEVELS, 3)


def texture_rows(rows: list[tuple[int, Material, np.ndarray]], n: int) -> np.ndarray:
    """int32 [n * 6]: packed texel offsets and pattern slot per (instance, face)
    (:func:`amslam_sim.render.surface.pack_rows`) for instances ``rows`` [(instance id, material,
    bounding-box corner [3] metres)]."""
    s0, u0, slot = (np.zeros((n, 6), dtype=np.int64) for _ in range(3))
    if rows:
        iids = np.array([i for i, _, _ in rows])
        origins = surface_origins(np.array([lo for _, _, lo in rows], dtype=np.float64),
                                  np.array([m.shift for _, m, _ in rows]))   # [K, 2, 2]
        s0[iids] = origins[:, _FACE_KIND, 0]
        u0[iids] = origins[:, _FACE_KIND, 1]
        slot[iids] = np.array([[m.side.pattern, m.top.pattern] for _, m, _ in rows])[
            :, _FACE_KIND]
    return pack_rows(s0.ravel(), u0.ravel(), slot.ravel())
