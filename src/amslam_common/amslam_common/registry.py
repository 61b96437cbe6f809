"""Registries of implementations: each pluggable part of a node is chosen by name.

    LOCAL_PREDICTORS = Registry[LocalPredictor]('local_predictor')

    @LOCAL_PREDICTORS.register('oracle')
    class OracleLocalPredictor(LocalPredictor): ...

    predictor = LOCAL_PREDICTORS.create('oracle', fill_blind_rows=1)

A miss names the role and lists the known names. Adding a learned part is one class and one
``register`` line; the node's parameter takes its choices from :meth:`Registry.names`. An entry
may be a factory function instead of a class (for parts whose construction needs more than the
class, e.g. loading a checkpoint), and may be registered lazily by its import path so that a
heavy dependency (torch) is only imported when the part is chosen.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any, Generic, TypeVar

T = TypeVar('T')


class UnknownImplementationError(KeyError):
    """No implementation of this name is registered for the role."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly
        return str(self.args[0])


class Registry(Generic[T]):
    """Named factories of one role (``local_predictor``, ``detector``, ``policy``, ...)."""

    def __init__(self, role: str) -> None:
        self.role = role
        self._factories: dict[str, Callable[..., T]] = {}
        self._lazy: dict[str, str] = {}
        self._notes: dict[str, str] = {}
        self._meta: dict[str, dict[str, Any]] = {}

    def register(self, name: str, note: str = '',
                 **meta: Any) -> Callable[[Callable[..., T]], Callable[..., T]]:
        """Decorator: register a class or factory under ``name`` (``note`` shown in listings;
        ``meta``: what the role's owner needs to know before building it, e.g. the services
        it calls)."""
        def add(factory: Callable[..., T]) -> Callable[..., T]:
            if name in self._factories and self._factories[name] is not factory:
                raise ValueError(f'{self.role}: {name!r} is registered twice')
            self._factories[name] = factory
            self._lazy.pop(name, None)
            self._describe(name, note, meta)
            return factory
        return add

    def register_lazy(self, name: str, target: str, note: str = '', **meta: Any) -> None:
        """Register ``module:attribute``, imported only when ``name`` is created."""
        if ':' not in target:
            raise ValueError(f"{self.role}: lazy target {target!r} is not 'module:attribute'")
        self._lazy[name] = target
        self._describe(name, note, meta)

    def _describe(self, name: str, note: str, meta: dict[str, Any]) -> None:
        if note:
            self._notes[name] = note
        self._meta[name] = dict(meta)

    def meta(self, name: str) -> dict[str, Any]:
        """The metadata registered with ``name`` (UnknownImplementationError on a miss)."""
        self.factory(name) if name not in self._meta else None
        return dict(self._meta.get(name, {}))

    def names(self) -> tuple[str, ...]:
        """The registered names, sorted."""
        return tuple(sorted({*self._factories, *self._lazy}))

    def note(self, name: str) -> str:
        return self._notes.get(name, '')

    def factory(self, name: str) -> Callable[..., T]:
        """The factory of ``name``; UnknownImplementationError lists the known names."""
        if name in self._factories:
            return self._factories[name]
        if name in self._lazy:
            module, attribute = self._lazy[name].split(':', 1)
            factory = getattr(importlib.import_module(module), attribute)
            self._factories[name] = factory
            return factory
        raise UnknownImplementationError(
            f"unknown {self.role} {name!r} (known: {', '.join(self.names()) or 'none'})")

    def create(self, name: str, *args: Any, **kwargs: Any) -> T:
        """Build the implementation registered as ``name``."""
        return self.factory(name)(*args, **kwargs)

    def __contains__(self, name: object) -> bool:
        return name in self._factories or name in self._lazy
