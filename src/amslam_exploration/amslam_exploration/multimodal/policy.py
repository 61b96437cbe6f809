"""``policy: multimodal``: the multimodal exploration transformer as an exploration policy.

Per navigation subgoal (``start_subgoal``) the policy encodes that subgoal's language once and
keeps the per-step CNN features of its steps; at each of its steps it adds the frame at 30 deg of
the current pose (the phase supplies it: :attr:`frame_horizon_deg`), the egocentric explored
area, its previous action and whether it succeeded, runs the causal transformer over the
subgoal's steps and takes the most probable action of the last step (greedy: the same task gives
the same actions), except that it stops when p(Stop) reaches the checkpoint's ``stop_threshold``
(chosen on the held-out train floor plans; the expert stops once per subgoal, so Stop is rarely
the most probable action) and never stops below it. Two guards, not in the paper, keep it from
wasting the budget: a MoveAhead that already failed from this pose is not predicted again, and
after ``max_subgoal_steps`` policy steps the subgoal ends (Stop). The ablation switches
(``language``: full / partial / none, ``use_explored_area``) remove a branch's input as the
training's modality dropout did.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
import torch

from amslam_common.map_frame import MapPose
from amslam_interaction.parsers.tokenizer import Vocabulary

from ..policy import ExplorationObservation, ExplorationPolicy, ExplorationSubgoal, ExplorationTask
from . import checkpoint
from .features import (
    ACTION_INDEX,
    ACTIONS,
    FRAME_HORIZON_DEG,
    START,
    STOP_INDEX,
    encode_language,
    prepare_explored,
    prepare_frame,
)
from .model import Batch, ExplorationTransformer

LANGUAGE_MODES = ('full', 'partial', 'none')


class MultimodalExplorationPolicy(ExplorationPolicy):
    """See the module docstring.

    Args:
        model: the trained network (eval mode).
        vocab: its vocabulary.
        language: ``'full'`` (current and next instruction), ``'partial'`` (current only: the
            paper's "- lang. (partial)") or ``'none'`` ("- lang.").
        use_explored_area: False for "- explored area".
        max_subgoal_steps: policy steps per navigation subgoal before a forced Stop.
    """

    frame_horizon_deg = FRAME_HORIZON_DEG
    uses_subgoals = True

    def __init__(self, model: ExplorationTransformer, vocab: Vocabulary, language: str = 'full',
                 use_explored_area: bool = True, max_subgoal_steps: int = 40,
                 stop_threshold: float | None = None) -> None:
        if language not in LANGUAGE_MODES:
            raise ValueError(f'language must be one of {LANGUAGE_MODES}, got {language!r}')
        self.model = model
        self.vocab = vocab
        self.language = language
        self.use_explored_area = use_explored_area
        self.max_subgoal_steps = max_subgoal_steps
        self.stop_threshold = stop_threshold
        self.task = ExplorationTask()
        self.reset(self.task)

    def reset(self, task: ExplorationTask) -> None:
        self.task = task
        self.blocked: set[tuple[int, int, int]] = set()
        self.decisions: list[tuple[int, str, list[float]]] = []
        self.start_subgoal(0)

    def subgoal(self, index: int) -> ExplorationSubgoal:
        """The subgoal's language (the goal text when the task names no navigation subgoal)."""
        if index < len(self.task.subgoals):
            return self.task.subgoals[index]
        return ExplorationSubgoal(self.task.goal)

    def start_subgoal(self, index: int) -> None:
        self.index = index
        sg = self.subgoal(index)
        if self.language == 'none':
            ids, segs = [2, 3], [0, 0]  # <cls> <sep>
        else:
            ids, segs = encode_language(self.vocab, sg.instruction, sg.next_instruction,
                                        use_next=self.language == 'full')
        self._lang = (torch.tensor([ids]), torch.tensor([segs]))
        self._frames: list[torch.Tensor] = []
        self._explored: list[torch.Tensor] = []
        self._prev: list[int] = []
        self._success: list[bool] = []
        self._last: tuple[MapPose, int] | None = None

    @torch.no_grad()
    def act(self, observation: ExplorationObservation) -> str:
        pose = MapPose(*(int(v) for v in observation.map_pose))
        success = True
        prev = START
        if self._last is not None:
            last_pose, prev = self._last
            if ACTIONS[prev] == 'MoveAhead' and last_pose[:2] == pose[:2]:
                success = False
                self.blocked.add(tuple(last_pose))  # type: ignore[arg-type]
        if len(self._prev) >= self.max_subgoal_steps:
            return self._decide(pose, STOP_INDEX, [])
        frame = self._frame(observation)
        explored = observation.explored_area
        if explored is None:
            raise ValueError('MultimodalExplorationPolicy needs observation.explored_area')
        self._frames.append(self.model.encode_frames(torch.from_numpy(frame)[None])[0])
        ego = torch.from_numpy(prepare_explored(explored))[None]
        self._explored.append(self.model.encode_explored(ego)[0])
        self._prev.append(prev)
        self._success.append(success)
        logits = self._logits()
        if tuple(pose) in self.blocked:
            logits[ACTION_INDEX['MoveAhead']] = -float('inf')
        if self.stop_threshold is not None:
            p_stop = float(logits.softmax(-1)[STOP_INDEX])
            if p_stop >= self.stop_threshold:
                return self._decide(pose, STOP_INDEX, logits.tolist())
            logits[STOP_INDEX] = -float('inf')
        return self._decide(pose, int(logits.argmax()), logits.tolist())

    def executed(self, action: str) -> None:
        """The action that was executed after the last :meth:`act`, when it is not the one the
        policy chose (DAgger's mixture of policy and expert): the next step's previous action."""
        if self._last is not None:
            self._last = (self._last[0], ACTION_INDEX[action])

    def _decide(self, pose: MapPose, action: int, logits: list[float]) -> str:
        self._last = (pose, action)
        self.decisions.append((self.index, ACTIONS[action], logits))
        return ACTIONS[action]

    def _frame(self, observation: ExplorationObservation) -> np.ndarray:
        size = self.model.config.frame_size
        rgb = observation.frame.rgb if observation.frame is not None else None
        if rgb is None:
            return np.zeros((size, size, 3), dtype=np.uint8)
        return prepare_frame(rgb, size)

    def _logits(self) -> torch.Tensor:
        """Logits ``[n_actions]`` of the current (last) step of the subgoal."""
        t = len(self._prev)
        keep = min(t, self.model.config.max_steps)
        frames = torch.stack(self._frames[-keep:])[None]
        explored = torch.stack(self._explored[-keep:])[None]
        ids, segs = self._lang
        batch = Batch(ids, segs, torch.empty(0), torch.empty(0),
                      torch.tensor([self._prev[-keep:]]), torch.tensor([self._success[-keep:]]),
                      torch.ones(1, keep, dtype=torch.bool),
                      torch.tensor([self.use_explored_area]))
        return self.model(batch, frames, explored)[0, -1]


@lru_cache(maxsize=2)
def _load(path: str) -> tuple[ExplorationTransformer, Vocabulary, float | None]:
    model, vocab, meta = checkpoint.load(path or None)
    threshold = meta.get('stop_threshold')
    return model, vocab, None if threshold is None else float(threshold)


def from_parameters(settings: Any) -> ExplorationPolicy:
    """The registered ``multimodal`` policy from exploration_node's parameters."""
    torch.set_num_threads(1)
    model, vocab, threshold = _load(str(settings.multimodal_checkpoint))
    return MultimodalExplorationPolicy(model, vocab, str(settings.multimodal_language),
                                       bool(settings.multimodal_explored_area),
                                       int(settings.max_subgoal_steps), threshold)
