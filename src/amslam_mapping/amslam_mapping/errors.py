"""Typed errors of the mapping cores (re-exported and extended by amslam_planning.errors)."""

from __future__ import annotations


class MappingError(Exception):
    """Base class of the mapping / waypoint errors."""


class UnknownClassError(MappingError, ValueError):
    """An object class the vocabulary (or the caller's list of known types) does not have."""


class NotObservedError(MappingError, LookupError):
    """A valid class that the map / the observation store has no evidence of."""
