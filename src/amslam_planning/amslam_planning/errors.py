"""Typed errors of waypoint generation and path planning.

``UnknownClassError`` and ``NotObservedError`` come from :mod:`amslam_mapping.errors` (the map
raises them too); all derive from :class:`amslam_mapping.errors.MappingError`.
"""

from __future__ import annotations

from amslam_mapping.errors import MappingError, NotObservedError, UnknownClassError


class NoPathError(MappingError, RuntimeError):
    """No action sequence over the navigable grid reaches the goal from the agent's pose."""


__all__ = ['MappingError', 'NoPathError', 'NotObservedError', 'UnknownClassError']
