"""``interaction_policy: transformer``: the object interaction transformer as a closed-loop
interaction policy.

At each step of an interaction subgoal the policy reads the current camera frame, runs the
transformer over the subgoal's instruction, the frames of its steps so far and its past actions,
and answers the arg-max next action (``End``: the subgoal is done, ``None`` to the phase) with the
object type its mask should cover: the type head's arg-max among the types that afford the action
(``amslam_common.objects``: a Pickup needs a pickupable type, a Put a receptacle, ...), and the
next most probable ones (at least :data:`ALTERNATIVE_RATIO` of the best's probability, at most
:data:`MAX_ALTERNATIVES`) as ``alternatives`` for the mask source to fall back on. Only actions
that succeeded become past actions; a failed one is asked for again on the next view. Nothing
but the instruction and the camera is read (no ground truth).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from amslam_common.objects import KINDS
from amslam_interaction.interaction_policy import (
    ClosedLoopPolicy,
    InteractionContext,
    InteractionPlanError,
    InteractionStep,
)
from amslam_interaction.parsers.tokenizer import Vocabulary
from amslam_interaction.subgoal_source import Subgoal

from . import checkpoint
from .features import (
    ACTION_INDEX,
    ACTIONS,
    END_INDEX,
    MAX_SUBGOAL_STEPS,
    NO_TYPE,
    START,
    TYPE_INDEX,
    TYPES,
    encode_language,
    prepare_frame,
)
from .model import InteractionTransformer

ALTERNATIVE_RATIO = 0.1
MAX_ALTERNATIVES = 2
FrameFetch = Callable[[], np.ndarray | None]

_AFFORDS: dict[str, str] = {
    'PickupObject': 'pickupable', 'PutObject': 'receptacle', 'OpenObject': 'openable',
    'CloseObject': 'openable', 'ToggleObjectOn': 'toggleable', 'ToggleObjectOff': 'toggleable',
    'SliceObject': 'sliceable',
}


def affordance_mask(action: str) -> np.ndarray:
    """``bool [n_types]``: the types an ``action`` can act on (all for End)."""
    flag = _AFFORDS.get(action)
    if flag is None:
        return np.ones(len(TYPES), dtype=bool)
    return np.array([bool(getattr(KINDS[t], flag)) for t in TYPES])


AFFORDANCE = {a: affordance_mask(a) for a in ACTIONS}


def ranked_types(probabilities: np.ndarray, action: str, ratio: float = ALTERNATIVE_RATIO,
                 limit: int = MAX_ALTERNATIVES) -> list[str]:
    """The type arg-max among those affording ``action``, then up to ``limit`` others of at
    least ``ratio`` times its probability (``probabilities`` ``float [n_types]``)."""
    p = np.where(AFFORDANCE[action], probabilities, 0.0)
    if not p.any():
        p = probabilities
    order = np.argsort(-p, kind='stable')
    best = p[order[0]]
    out = [TYPES[order[0]]]
    for k in order[1:limit + 1]:
        if p[k] >= ratio * best and p[k] > 0:
            out.append(TYPES[k])
    return out


class TransformerInteractionPolicy(ClosedLoopPolicy):
    """See the module docstring.

    Args:
        model: the transformer (eval mode); ``vocab`` its vocabulary.
        frame: ``frame() -> uint8 [H, W, 3]`` the current camera image (None: none yet).
    """

    name = 'transformer'

    def __init__(self, model: InteractionTransformer, vocab: Vocabulary, frame: FrameFetch,
                 device: str = 'cpu') -> None:
        self.model = model.eval()
        self.vocab = vocab
        self.frame = frame
        self.device = torch.device(device)
        self.size = model.config.frame_size
        self._words: list[int] = []
        self._frames: list[np.ndarray] = []
        self._pending: np.ndarray | None = None
        self._actions: list[int] = []
        self._types: list[int] = []
        self.last_probabilities: tuple[np.ndarray, np.ndarray] | None = None

    def start(self, subgoal: Subgoal, context: InteractionContext) -> None:
        if not subgoal.instruction.strip():
            raise InteractionPlanError(f'{subgoal.type} (subgoal {subgoal.index}): no '
                                       'instruction to read')
        self._words = encode_language(self.vocab, subgoal.instruction)
        self._frames, self._actions, self._types = [], [], []
        self._pending = None

    def next_step(self) -> InteractionStep | None:
        if len(self._actions) >= MAX_SUBGOAL_STEPS - 1:
            return None
        rgb = self.frame()
        if rgb is None:
            raise InteractionPlanError('no camera image for the transformer')
        self._pending = prepare_frame(rgb, self.size)
        action_p, type_p = self._predict([*self._frames, self._pending])
        action = ACTIONS[int(np.argmax(action_p))]
        if action == ACTIONS[END_INDEX]:
            return None
        types = ranked_types(type_p, action)
        return InteractionStep(action, types[0], alternatives=tuple(types[1:]))

    def done(self, step: InteractionStep) -> None:
        if self._pending is None:
            raise RuntimeError('done() without a next_step() before it')
        self._frames.append(self._pending)
        self._pending = None
        self._actions.append(ACTION_INDEX[step.action])
        self._types.append(TYPE_INDEX.get(step.object_type, NO_TYPE))

    @torch.inference_mode()
    def _predict(self, frames: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Probabilities of the last step's action ``[n_actions]`` and, given its arg-max, of
        the type ``[n_types]``."""
        n = len(frames)
        words = torch.tensor([self._words], dtype=torch.int64, device=self.device)
        pixels = torch.from_numpy(np.stack(frames)[None]).to(self.device)
        prev_a = torch.tensor([[START, *self._actions]], dtype=torch.int64, device=self.device)
        prev_t = torch.tensor([[NO_TYPE, *self._types]], dtype=torch.int64, device=self.device)
        steps = torch.ones(1, n, dtype=torch.bool, device=self.device)
        hidden = self.model.encode(words, pixels, prev_a, prev_t, steps)
        action_logits = self.model.action_head(hidden[:, -1:])
        chosen = action_logits.argmax(-1)
        type_logits = self.model.type_logits(hidden[:, -1:], chosen)
        action_p = torch.softmax(action_logits[0, 0], -1).cpu().numpy()
        type_p = torch.softmax(type_logits[0, 0], -1).cpu().numpy()
        self.last_probabilities = (action_p, type_p)
        return action_p, type_p


def load_policy(path: str | None, frame: FrameFetch, device: str = 'cpu'
                ) -> TransformerInteractionPolicy:
    """The policy of a checkpoint ('' or None: the shipped one) on ``frame``."""
    model, vocab, _meta = checkpoint.load(path or None, device)
    return TransformerInteractionPolicy(model, vocab, frame, device)


def from_wiring(wiring: Any) -> ClosedLoopPolicy:
    """The factory of ``interaction_policy: transformer`` (``wiring``:
    :class:`~amslam_interaction.parts.ExecutionWiring`): the checkpoint of
    ``wiring.interaction_checkpoint()`` ('' = shipped) on ``wiring.latest_image()``."""
    def frame() -> np.ndarray | None:
        latest = wiring.latest_image()
        return None if latest is None else latest[1]

    return load_policy(wiring.interaction_checkpoint(), frame)
