"""Typed errors of the simulator (all ValueError subclasses, each with a message saying why)."""

from __future__ import annotations


class SimError(ValueError):
    """Bad request to the simulator (unknown split, index out of range, unknown object...)."""


class UnknownSplitError(SimError):
    """The split or room type name is not known."""


class SceneIndexError(SimError):
    """The scene index is out of range for its split."""


class LayoutError(SimError):
    """A procedural layout could not be generated."""
