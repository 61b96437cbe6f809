"""Procedural surface patterns, precomputed once as a tileable texture atlas.

Each pattern is a ``TEXELS x TEXELS`` tile of levels ``0 .. LEVELS - 1`` (uint8) that repeats
every ``TEXELS / TEXELS_PER_M`` metres in both surface directions: level ``LEVELS - 1`` is an
instance's main colour, level 0 its second colour (the grout of tiles, the dark rings of wood
grain, the other stripe). Axis 0 of a tile runs along the surface's ``u`` coordinate (up on
vertical faces), axis 1 along ``s`` (horizontal). All patterns are periodic by construction
(integer frequencies, noise filtered on the torus), so the tiles join without seams. The atlas
is built from a fixed seed: identical in every process.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np

TEXELS = 128          # tile side in texels (a power of two: coordinates wrap with a mask)
TEXELS_PER_M = 128.0  # texture resolution on surfaces: 7.8 mm texels, 1 m period
LEVELS = 16           # colour levels per instance and face
_SEED = 20261216


def _noise(rng: np.random.Generator, sigma_u: float, sigma_s: float) -> np.ndarray:
    """[T, T] periodic Gaussian-filtered noise, zero mean, unit std; sigmas in texels."""
    white = rng.standard_normal((TEXELS, TEXELS))
    f = np.fft.fftfreq(TEXELS)
    fu, fs = np.meshgrid(f, f, indexing='ij')
    gain = np.exp(-2 * np.pi ** 2 * ((fu * sigma_u) ** 2 + (fs * sigma_s) ** 2))
    field = np.real(np.fft.ifft2(np.fft.fft2(white) * gain))
    return (field - field.mean()) / (field.std() + 1e-12)


def _coords() -> tuple[np.ndarray, np.ndarray]:
    """Texel coordinates (u, s) in [0, 1), [T, T] each."""
    t = np.arange(TEXELS) / TEXELS
    return np.meshgrid(t, t, indexing='ij')


def _cells(coord: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(cell index, position within the cell in [0, 1)) for n cells per period."""
    x = coord * n
    return np.floor(x).astype(int), x - np.floor(x)


def _grain(rng: np.random.Generator) -> np.ndarray:
    u, _ = _coords()
    warp = _noise(rng, 6.0, 24.0)
    rings = 0.5 + 0.5 * np.sin(2 * np.pi * (9 * u + 0.35 * warp))
    streaks = 0.15 * _noise(rng, 0.6, 12.0)
    return np.clip(0.35 + 0.65 * rings ** 3 + streaks, 0, 1)


def _planks(rng: np.random.Generator) -> np.ndarray:
    u, s = _coords()
    board, within = _cells(u, 8)
    tone = rng.uniform(0.55, 1.0, 8)[board % 8]
    shift = rng.uniform(0, 1, 8)[board % 8]
    end = ((s + shift) % 0.5) < 1.5 / TEXELS
    seam = within < 1.5 / 16
    grain = 0.1 * _noise(rng, 0.8, 16.0)
    return np.where(seam | end, 0.0, np.clip(tone + grain, 0, 1))


def _tiles(n: int) -> Callable[[np.random.Generator], np.ndarray]:
    def make(rng: np.random.Generator) -> np.ndarray:
        u, s = _coords()
        (iu, fu), (is_, fs) = _cells(u, n), _cells(s, n)
        grout = 1.5 * n / TEXELS
        tone = rng.uniform(0.8, 1.0, (n, n))[iu % n, is_ % n]
        face = np.clip(tone + 0.04 * _noise(rng, 2.0, 2.0), 0, 1)
        return np.where((fu < grout) | (fs < grout), 0.0, face)
    return make


def _checker(rng: np.random.Generator) -> np.ndarray:
    u, s = _coords()
    (iu, _), (is_, _) = _cells(u, 4), _cells(s, 4)
    return ((iu + is_) % 2).astype(float) * 0.95 + 0.05 * (0.5 + 0.2 * _noise(rng, 1, 1))


def _stripes(axis: int) -> Callable[[np.random.Generator], np.ndarray]:
    def make(rng: np.random.Generator) -> np.ndarray:
        coord = _coords()[axis]
        _, within = _cells(coord, 8)
        return np.where(within < 0.45, 0.0, 1.0) * (0.95 + 0.05 * np.tanh(_noise(rng, 2, 2)))
    return make


def _dots(rng: np.random.Generator) -> np.ndarray:
    u, s = _coords()
    (_, fu), (_, fs) = _cells(u, 8), _cells(s, 8)
    return np.where((fu - 0.5) ** 2 + (fs - 0.5) ** 2 < 0.07, 0.0, 1.0)


def _speckle(rng: np.random.Generator) -> np.ndarray:
    fine = _noise(rng, 0.7, 0.7)
    coarse = _noise(rng, 6.0, 6.0)
    return np.clip(0.75 + 0.08 * coarse + np.where(fine > 1.3, -0.5, 0.0)
                   + np.where(fine < -1.6, 0.25, 0.0), 0, 1)


def _mottle(rng: np.random.Generator) -> np.ndarray:
    return np.clip(0.6 + 0.2 * _noise(rng, 10.0, 10.0) + 0.05 * _noise(rng, 1.5, 1.5), 0, 1)


def _brushed(rng: np.random.Generator) -> np.ndarray:
    return np.clip(0.7 + 0.15 * _noise(rng, 0.5, 30.0) + 0.05 * _noise(rng, 8, 8), 0, 1)


def _weave(rng: np.random.Generator) -> np.ndarray:
    u, s = _coords()
    n = TEXELS // 4
    threads = np.sin(2 * np.pi * n * u) * np.sin(2 * np.pi * n * s)
    return np.clip(0.7 + 0.25 * threads + 0.1 * _noise(rng, 1.0, 1.0), 0, 1)


def _plain(rng: np.random.Generator) -> np.ndarray:
    return np.clip(0.85 + 0.05 * _noise(rng, 3.0, 3.0), 0, 1)


_MAKERS: dict[str, Callable[[np.random.Generator], np.ndarray]] = {
    'plain': _plain, 'grain_h': _grain, 'grain_v': lambda rng: _grain(rng).T,
    'planks': _planks, 'tiles_large': _tiles(4), 'tiles_small': _tiles(8), 'checker': _checker,
    'stripes_h': _stripes(0), 'stripes_v': _stripes(1), 'dots': _dots, 'speckle': _speckle,
    'mottle': _mottle, 'brushed': _brushed, 'weave': _weave,
}
PATTERNS: tuple[str, ...] = tuple(_MAKERS)
TWO_TONE: frozenset[str] = frozenset({'planks', 'tiles_large', 'tiles_small', 'checker',
                                      'stripes_h', 'stripes_v', 'dots'})


def pattern_index(name: str) -> int:
    """Slot of a pattern in the atlas; raises KeyError naming the known patterns."""
    try:
        return PATTERNS.index(name)
    except ValueError:
        raise KeyError(f'unknown pattern {name!r}; known: {", ".join(PATTERNS)}') from None


@cache
def atlas() -> np.ndarray:
    """uint8 [len(PATTERNS) * TEXELS * TEXELS]: every pattern's levels, flattened row-major
    (slot, u, s), so that texel (u, s) of slot p is at ``(p * TEXELS + u) * TEXELS + s``."""
    rng = np.random.default_rng(_SEED)
    tiles = [np.rint(np.clip(_MAKERS[name](rng), 0, 1) * (LEVELS - 1)) for name in PATTERNS]
    out = np.stack(tiles).astype(np.uint8).ravel()
    out.setflags(write=False)
    return out
