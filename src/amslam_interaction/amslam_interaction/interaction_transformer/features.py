"""Inputs and targets of the object interaction transformer, encoded the same way offline and
online.

- **Actions** (:data:`ACTIONS`): the seven interaction actions and :data:`END` (the subgoal is
  done). The past-action input at step ``t`` is the action of step ``t - 1`` of the same
  subgoal (:data:`START` at its first step), together with the object type it acted on.
- **Object types** (:data:`TYPES`): the vocabulary's types (``amslam_common.objects.TYPE_NAMES``),
  the type of the object the expert's mask points at (PutObject: the receptacle); :data:`NO_TYPE`
  for :data:`END` and :data:`START`.
- **Frames**: the egocentric RGB image before the step's action (after the last one at the
  :data:`END` step), area-resized to ``size`` x ``size`` (:func:`prepare_frame`),
  ``uint8 [S, S, 3]``.
- **Language**: ``<cls> instruction <sep>`` of the interaction subgoal with the parsers' shared
  tokenizer (:func:`encode_language`), at most :data:`MAX_LANGUAGE_TOKENS` tokens.
"""

from __future__ import annotations

import cv2
import numpy as np

from amslam_common.objects import TYPE_NAMES
from amslam_common.vocabulary import INTERACTION_ACTIONS
from amslam_interaction.parsers.tokenizer import Vocabulary

END = 'End'
ACTIONS: tuple[str, ...] = (*INTERACTION_ACTIONS, END)
"""Target classes of the action head, in index order."""
ACTION_INDEX = {name: k for k, name in enumerate(ACTIONS)}
END_INDEX = ACTION_INDEX[END]
START = len(ACTIONS)
"""Past-action token of a subgoal's first step."""
N_PREV_ACTIONS = START + 1
TYPES: tuple[str, ...] = TYPE_NAMES
TYPE_INDEX = {name: k for k, name in enumerate(TYPES)}
NO_TYPE = len(TYPES)
"""Type token of START / END (and the ignored target of END steps)."""
FRAME_SIZE = 64
MAX_LANGUAGE_TOKENS = 48
MAX_SUBGOAL_STEPS = 12
"""Steps a subgoal may take (the longest expert subgoal, HeatObject, has 8 actions + END)."""


def prepare_frame(rgb: np.ndarray, size: int = FRAME_SIZE) -> np.ndarray:
    """``uint8 [H, W, 3]`` -> ``uint8 [size, size, 3]`` by area averaging (no-op at that size)."""
    rgb = np.asarray(rgb, dtype=np.uint8)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f'expected an RGB image [H, W, 3], got {rgb.shape}')
    if rgb.shape[:2] == (size, size):
        return rgb
    return np.asarray(cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA))


def encode_language(vocab: Vocabulary, instruction: str,
                    max_len: int = MAX_LANGUAGE_TOKENS) -> list[int]:
    """Token ids of ``<cls> instruction <sep>`` (cut to ``max_len``)."""
    ids, _segments = vocab.encode_pair(instruction, None, max_len)
    return ids


def type_id(object_type: str) -> int:
    """Index of an object type in :data:`TYPES`; KeyError names the unknown type."""
    if object_type not in TYPE_INDEX:
        raise KeyError(f'unknown object type {object_type!r}')
    return TYPE_INDEX[object_type]
