"""The benchmark: which splits exist, and the scene + task of (split, index, seed).

A :class:`TaskProvider` serves some splits (the procedural benchmark: ``train``, ``valid_seen``,
``valid_unseen``, ``test_unseen``; the ALFRED replica: ``alfred_*``). Providers register once;
:func:`episode` finds the one that owns a split, so ``sim_node``, the expert CLI and the
dataset export all accept every split the same way. Unknown names fail loudly with the list of
known ones (like a registry should).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

from amslam_sim.errors import SimError
from amslam_sim.world.scene import Scene


class UnknownBenchmarkSplitError(SimError):
    """No provider serves this split."""


class TaskIndexError(SimError):
    """The index is outside the split."""


@dataclass(frozen=True)
class PddlParams:
    """ALFRED's task parameters (object types; empty string when unused)."""

    object_target: str
    parent_target: str = ''
    mrecep_target: str = ''
    toggle_target: str = ''
    object_sliced: bool = False


@dataclass(frozen=True)
class SubgoalSpec:
    """One high-level subgoal (ALFRED's high_pddl entry) with its instruction.

    ``target`` is the object type the subgoal goes to / acts on; ``container`` the type of the
    receptacle the target stands in (for navigation subgoals, per the target object parser's
    labels); ``receptacle`` where PutObject puts the held object; ``object_ids`` the instances
    involved, as the expert plans them.
    """

    index: int
    type: str
    target: str
    container: str = ''
    receptacle: str = ''
    object_ids: tuple[str, ...] = ()
    instruction: str = ''


@dataclass(frozen=True)
class ExpertAction:
    """One low-level expert action: action name, target objectId (interactions), subgoal."""

    action: str
    object_id: str = ''
    subgoal_index: int = 0


@dataclass(frozen=True)
class TaskSpec:
    """A task: what the agent is told, what counts as done, and the expert's demonstration."""

    task_id: str
    task_type: str
    pddl: PddlParams
    goal_text: str
    instructions: tuple[str, ...]
    subgoals: tuple[SubgoalSpec, ...]
    expert_actions: tuple[ExpertAction, ...]
    scene_id: str
    split: str
    index: int
    seed: int

    @property
    def expert_steps(self) -> int:
        """L*: the expert's number of low-level actions (for path-length weighting)."""
        return len(self.expert_actions)


@dataclass
class EpisodeSpec:
    """A fresh scene and the task to do in it (the scene is the caller's to mutate).

    ``extras`` are provider-specific; the procedural provider (:mod:`amslam_sim.tasks.provider`)
    gives
    ``plan`` (the expert's :class:`~amslam_sim.benchmark.subgoals.PlanStep` list, to re-run it),
    ``arrangement_seed``, ``scene_index`` and ``room_type``.
    """

    scene: Scene
    task: TaskSpec
    extras: dict[str, object] = field(default_factory=dict)


class TaskProvider(Protocol):
    """Serves the episodes of some splits."""

    def splits(self) -> list[str]:
        """The split names this provider serves."""
        ...

    def size(self, split: str) -> int:
        """Number of tasks in a split."""
        ...

    def episode(self, split: str, index: int, seed: int = 0) -> EpisodeSpec:
        """Scene and task of (split, index, seed); TaskIndexError when out of range."""
        ...


_FACTORIES: list[Callable[[], TaskProvider]] = []
_PROVIDERS: list[TaskProvider] | None = None


def register(factory: Callable[[], TaskProvider]) -> Callable[[], TaskProvider]:
    """Register a provider factory (called lazily, once). Usable as a decorator."""
    global _PROVIDERS
    _FACTORIES.append(factory)
    _PROVIDERS = None
    return factory


def providers() -> list[TaskProvider]:
    global _PROVIDERS
    if _PROVIDERS is None:
        _load_builtin_providers()
        _PROVIDERS = [factory() for factory in _FACTORIES]
    return _PROVIDERS


def _load_builtin_providers() -> None:
    """Import the modules that register the built-in providers (procedural, ALFRED)."""
    import importlib

    for module in ('amslam_sim.tasks.provider', 'amslam_sim.alfred.replica'):
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as error:
            if error.name != module:
                raise


def all_splits() -> list[str]:
    return sorted(s for p in providers() for s in p.splits())


def provider_for(split: str) -> TaskProvider:
    for provider in providers():
        if split in provider.splits():
            return provider
    raise UnknownBenchmarkSplitError(
        f"unknown split '{split}' (known: {', '.join(all_splits()) or 'none'})")


def episode(split: str, index: int, seed: int = 0) -> EpisodeSpec:
    """The scene and task of (split, index, seed), from whichever provider serves the split."""
    provider = provider_for(split)
    size = provider.size(split)
    if not 0 <= index < size:
        raise TaskIndexError(f"index {index} is out of range for split '{split}' (0..{size - 1})")
    return provider.episode(split, index, seed)
