"""Action augmentation during exploration (paper Sec. "Task-driven Multimodal Exploration" and
appendix "Action Augmentation during Exploration"), shared by every exploration policy.

Two injections around the actions a policy predicts:

1. **Spins**: 4 ``RotateRight`` after every 2nd ``MoveAhead`` the policy predicts, for 360 deg
   views. The count is over the policy's MoveAhead predictions in the whole exploration phase
   (not consecutive ones, not reset by rotations, failed moves included since the paper counts
   *predicted* moves); injected rotations never count. The appendix example fixes this: its
   first line ``Move, Right, Move, Right, Right, Right, Right, Move, Left`` is the injection
   of the policy sequence ``Move, Right, Move, Move, Left`` (4 rotations after the 2nd Move; the
   1st Right is the policy's). A policy sequence ``Move, Move, Move, Left`` would instead give
   ``Move, Move, Right x4, Move, Left``.
2. **Zigzag**: after every exploration action (policy or injected rotation) two ``LookUp`` or
   two ``LookDown``, alternately, so each visited ``(x, y, r)`` is seen at 3 horizons; at the very
   beginning one ``LookDown`` and then the first pair (``Up, Up``). From ALFRED's start horizon
   30 the agent thus moves at 15 or 45 and sweeps 15/30/45 at every pose.

Every emitted action is marked policy or injected (the exploration model masks injected steps).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

EXPLORATION_ACTIONS: tuple[str, ...] = ('MoveAhead', 'RotateLeft', 'RotateRight')
STOP = 'Stop'

POLICY = 'policy'
SPIN = 'spin'
ZIGZAG = 'zigzag'
INITIAL = 'initial'

SHORT_NAMES = {'Move': 'MoveAhead', 'Right': 'RotateRight', 'Left': 'RotateLeft',
               'Up': 'LookUp', 'Down': 'LookDown', 'Stop': STOP}
"""The paper's abbreviations -> action names."""


@dataclass(frozen=True)
class AugmentedAction:
    """One action of the augmented exploration stream.

    Attributes:
        action: the action name.
        kind: ``'policy'`` (predicted by the policy), ``'spin'`` (injected RotateRight),
            ``'zigzag'`` (injected LookUp/LookDown pair) or ``'initial'`` (the first LookDown).
    """

    action: str
    kind: str = POLICY

    @property
    def injected(self) -> bool:
        """True for actions the augmentation added (masked out for the exploration model)."""
        return self.kind != POLICY


def _as_augmented(actions: Iterable[AugmentedAction | str]) -> list[AugmentedAction]:
    return [a if isinstance(a, AugmentedAction) else AugmentedAction(a) for a in actions]


def inject_rotations(policy_actions: Iterable[AugmentedAction | str], moves_per_spin: int = 2,
                     spin_rotations: int = 4, spin_action: str = 'RotateRight'
                     ) -> list[AugmentedAction]:
    """Insert ``spin_rotations`` x ``spin_action`` after every ``moves_per_spin``-th MoveAhead."""
    out: list[AugmentedAction] = []
    moves = 0
    for a in _as_augmented(policy_actions):
        out.append(a)
        if a.action == 'MoveAhead' and not a.injected:
            moves += 1
            if moves % moves_per_spin == 0:
                out.extend(AugmentedAction(spin_action, SPIN) for _ in range(spin_rotations))
    return out


def zigzag(actions: Iterable[AugmentedAction | str], start: bool = True
           ) -> list[AugmentedAction]:
    """Insert the LookDown + (LookUp, LookUp) start and a pair after every action, alternating.

    ``Stop`` gets no pair. ``start=False`` omits the beginning (for a continued stream whose
    next pair is Up).
    """
    out: list[AugmentedAction] = []
    zz = Zigzagger()
    if start:
        out.extend(zz.start())
    for a in _as_augmented(actions):
        out.append(a)
        out.extend(zz.after(a))
    return out


def augment(policy_actions: Iterable[AugmentedAction | str]) -> list[AugmentedAction]:
    """Both injections: :func:`zigzag` of :func:`inject_rotations` (offline form)."""
    return zigzag(inject_rotations(policy_actions))


def policy_mask(actions: Sequence[AugmentedAction]) -> list[bool]:
    """True where the step is the policy's own (the exploration model attends to these only)."""
    return [not a.injected for a in actions]


def action_names(actions: Iterable[AugmentedAction]) -> list[str]:
    """Plain action names of an augmented sequence."""
    return [a.action for a in actions]


class Zigzagger:
    """The alternating LookUp/LookDown pairs, one call at a time."""

    def __init__(self) -> None:
        self._next_up = True  # the first pair (right after the initial LookDown) goes up

    def start(self) -> list[AugmentedAction]:
        """The beginning: one LookDown, then the first pair."""
        return [AugmentedAction('LookDown', INITIAL), *self._pair()]

    def after(self, action: AugmentedAction) -> list[AugmentedAction]:
        """The pair that follows ``action`` (none after Stop or after injected look actions)."""
        if action.action == STOP or action.kind == ZIGZAG or action.kind == INITIAL:
            return []
        return self._pair()

    def _pair(self) -> list[AugmentedAction]:
        name = 'LookUp' if self._next_up else 'LookDown'
        self._next_up = not self._next_up
        return [AugmentedAction(name, ZIGZAG), AugmentedAction(name, ZIGZAG)]


class ActionAugmenter:
    """Streaming augmentation: expands each policy action into the actions to execute.

    ``start()`` once at the beginning of the exploration phase, then ``expand(a)`` for each
    policy action ``a``; the concatenation equals :func:`augment` of the policy actions.

    Args:
        moves_per_spin: policy MoveAheads between spins (2).
        spin_rotations: RotateRights per spin (4); 0 disables spins.
        use_zigzag: inject the horizon zigzag.
    """

    def __init__(self, moves_per_spin: int = 2, spin_rotations: int = 4,
                 use_zigzag: bool = True) -> None:
        self.moves_per_spin = moves_per_spin
        self.spin_rotations = spin_rotations
        self.use_zigzag = use_zigzag
        self.reset()

    def reset(self) -> None:
        """Forget the move count and the zigzag phase (new exploration phase)."""
        self._moves = 0
        self._zz = Zigzagger()

    def start(self) -> list[AugmentedAction]:
        """Actions before the first policy action (the initial LookDown and first pair)."""
        return self._zz.start() if self.use_zigzag else []

    def expand(self, policy_action: str) -> list[AugmentedAction]:
        """The policy action followed by its injected actions."""
        if policy_action not in (*EXPLORATION_ACTIONS, STOP):
            raise ValueError(f'not an exploration action: {policy_action!r}')
        chunk = [AugmentedAction(policy_action, POLICY)]
        if policy_action == 'MoveAhead':
            self._moves += 1
            if self.spin_rotations and self._moves % self.moves_per_spin == 0:
                chunk.extend(AugmentedAction('RotateRight', SPIN)
                             for _ in range(self.spin_rotations))
        if not self.use_zigzag:
            return chunk
        out: list[AugmentedAction] = []
        for a in chunk:
            out.append(a)
            out.extend(self._zz.after(a))
        return out
