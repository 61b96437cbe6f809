"""ALFRED's objectIds: ``Type|x|y|z`` (AI2-THOR position, metres), and a fifth field for a part of
an object (``Sink|x|y|z|SinkBasin`` is a SinkBasin, ``Apple|x|y|z|AppleSliced_2`` a slice).

Plain string handling, shared by the simulator's replica (:mod:`amslam_sim.alfred.coords`) and the
learners that read ALFRED's plans (the task reader's templates), which import no simulator.
"""

from __future__ import annotations

import re

_PIECE = re.compile(r'^(?P<type>[A-Za-z]+?)(_\d+)?$')


def object_type(object_id: str) -> str:
    """The object type named by an objectId (``Apple|+1.0|...`` -> ``Apple``,
    ``Sink|..|SinkBasin`` -> ``SinkBasin``, ``Apple|..|AppleSliced_2`` -> ``AppleSliced``)."""
    parts = object_id.split('|')
    if len(parts) > 4:
        match = _PIECE.match(parts[4])
        if match:
            return match.group('type')
    return parts[0]


__all__ = ['object_type']
