"""The segmenter's classes: every object type of the vocabulary, in its order.

Class ``k`` is ``amslam_common.objects.TYPE_NAMES[k]``: the structure types (Floor, Wall, Ceiling,
Window, Door), the paper's large types with the basins that stand for Sink and Bathtub, and every
small type (what the agent picks up, and the appliances and fixtures it uses). Structure types are
predicted per pixel (they are most of every frame) but never reported as instances.
"""

from __future__ import annotations

from amslam_common.objects import SMALL_TYPES, TYPE_NAMES
from amslam_common.vocabulary import STRUCTURE_TYPES, is_large

CLASS_NAMES: tuple[str, ...] = TYPE_NAMES
CLASS_INDEX: dict[str, int] = {name: k for k, name in enumerate(CLASS_NAMES)}
N_CLASSES = len(CLASS_NAMES)
INSTANCE_CLASSES: tuple[int, ...] = tuple(
    k for k, name in enumerate(CLASS_NAMES) if name not in STRUCTURE_TYPES)
LARGE_CLASSES: frozenset[int] = frozenset(k for k in INSTANCE_CLASSES if is_large(CLASS_NAMES[k]))
SMALL_CLASSES: frozenset[int] = frozenset(CLASS_INDEX[t] for t in SMALL_TYPES)
BOUNDARY_BIT = 0x80
"""Packed targets: ``uint8`` class index in the low 7 bits, the boundary flag in bit 7."""

assert N_CLASSES < BOUNDARY_BIT, 'packed targets hold at most 127 classes'


def group_of(class_index: int) -> str:
    """'large', 'small' or 'structure'."""
    if class_index in LARGE_CLASSES:
        return 'large'
    if class_index in SMALL_CLASSES:
        return 'small'
    return 'structure'
