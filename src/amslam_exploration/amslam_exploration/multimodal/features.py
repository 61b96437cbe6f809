"""Inputs of the multimodal exploration transformer, encoded the same way offline and online.

- **Actions**: the targets are :data:`ACTIONS` (``MoveAhead``, ``RotateLeft``, ``RotateRight``,
  ``Stop``: the end of the navigation subgoal's exploration); the past-action input at step ``t``
  is the policy action of step ``t - 1`` of the same subgoal, :data:`START` at its first step.
- **Frames**: the egocentric RGB image at the paper's horizon (30 deg, ALFRED's start horizon),
  area-resized to ``size`` x ``size`` (:func:`prepare_frame`), ``uint8 [S, S, 3]``.
- **Explored area**: the egocentric explored-area map ``[G, G]`` with values 0, 1 and 2 (agent),
  stored as ``uint8``.
- **Language**: ``<cls> instruction <sep> next instruction <sep>`` with the parsers' shared
  tokenizer (:func:`encode_language`).
"""

from __future__ import annotations

import cv2
import numpy as np

from amslam_interaction.parsers.tokenizer import Vocabulary

ACTIONS: tuple[str, ...] = ('MoveAhead', 'RotateLeft', 'RotateRight', 'Stop')
"""Target classes, in index order."""
ACTION_INDEX = {name: k for k, name in enumerate(ACTIONS)}
STOP_INDEX = ACTION_INDEX['Stop']
START = len(ACTIONS)
"""Past-action token of a subgoal's first step."""
N_PREV_ACTIONS = START + 1
FRAME_HORIZON_DEG = 30
"""The horizon of the policy's images (the paper trains on ALFRED's 30 deg)."""
FRAME_SIZE = 64
MAX_LANGUAGE_TOKENS = 64


def prepare_frame(rgb: np.ndarray, size: int = FRAME_SIZE) -> np.ndarray:
    """``uint8 [H, W, 3]`` -> ``uint8 [size, size, 3]`` by area averaging (no-op at that size)."""
    rgb = np.asarray(rgb, dtype=np.uint8)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f'expected an RGB image [H, W, 3], got {rgb.shape}')
    if rgb.shape[:2] == (size, size):
        return rgb
    return cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA)


def prepare_explored(explored: np.ndarray) -> np.ndarray:
    """Egocentric explored area ``[G, G]`` (0 / 1 / 2) -> ``uint8 [G, G]``."""
    return np.clip(np.rint(np.asarray(explored, dtype=np.float32)), 0, 2).astype(np.uint8)


def encode_language(vocab: Vocabulary, instruction: str, next_instruction: str | None,
                    use_next: bool = True, max_len: int = MAX_LANGUAGE_TOKENS
                    ) -> tuple[list[int], list[int]]:
    """Token ids and segment ids (0 current, 1 next) of the subgoal's language.

    ``use_next=False`` (the paper's "- lang. (partial)") leaves the next instruction out.
    """
    following = next_instruction if use_next and next_instruction else None
    return vocab.encode_pair(instruction, following, max_len)
