"""The per-instruction parsers' readings as evidence for the task reader.

For every instruction of a task (with the one after it), the evidence is:

- ``step_logp[k]``: log p(subgoal type k) from the subgoal parser,
  ``log p(is-navigation) + log p(type | is-navigation)``, for each of the 8 types;
- the target parser's log-probabilities of (target, container) pairs: ``container_logp`` over
  every container class, and for the ``top_containers`` most probable containers (``None``
  always among them) the full ``log p(target | container)``. A pair whose container is not among
  them gets ``log p(container) + UNSEEN_TARGET_LOGP``.

Computing it costs one encoder pass and three decoder passes per instruction for the subgoal
parser, and one encoder pass and ``1 + K`` decoder passes for the target parser.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import torch

from ..parsers.inference import InstructionParser, LoadedParser, batch_inputs
from ..parsers.labels import NAVIGATION, NO_CONTAINER, SUBGOAL_TYPES

TOP_CONTAINERS = 8
UNSEEN_TARGET_LOGP = float(np.log(1e-3))
BATCH = 256


class Names:
    """Class names of the target parser's two steps, with their indices."""

    def __init__(self, containers: Sequence[str], targets: Sequence[str]) -> None:
        self.containers, self.targets = tuple(containers), tuple(targets)
        self._c = {n: i for i, n in enumerate(self.containers)}
        self._t = {n: i for i, n in enumerate(self.targets)}

    def container_index(self, name: str) -> int:
        return self._c.get(name, -1)

    def target_index(self, name: str) -> int:
        return self._t.get(name, -1)


@dataclass(frozen=True)
class InstructionEvidence:
    """What the parsers say about one instruction (see the module docstring).

    Arrays: ``step_logp [8]`` (SUBGOAL_TYPES order), ``container_logp [C]``,
    ``top_containers [K]`` (container indices), ``target_logp [K, T]``.
    """

    names: Names
    step_logp: np.ndarray
    container_logp: np.ndarray
    top_containers: np.ndarray
    target_logp: np.ndarray

    def type_logp(self, subgoal_type: str) -> float:
        return float(self.step_logp[SUBGOAL_TYPES.index(subgoal_type)])

    @cached_property
    def joint(self) -> np.ndarray:
        """[C, T] log p(target, container) of every pair (see the module docstring)."""
        table = np.repeat(self.container_logp[:, None] + UNSEEN_TARGET_LOGP,
                          len(self.names.targets), axis=1)
        table[self.top_containers] = (self.container_logp[self.top_containers][:, None]
                                      + self.target_logp)
        return table

    def pair_logp(self, target: str, container: str) -> float:
        """log p(target, container); -inf for a name the target parser does not know."""
        c = self.names.container_index(container or NO_CONTAINER)
        t = self.names.target_index(target)
        if c < 0 or t < 0:
            return float('-inf')
        return float(self.joint[c, t])

    def target_logp_best(self, target: str) -> float:
        """max over the top containers of log p(target, container); -inf for an unknown name."""
        t = self.names.target_index(target)
        if t < 0:
            return float('-inf')
        return float((self.container_logp[self.top_containers] + self.target_logp[:, t]).max())

    def best_targets(self, count: int, container: str | None = None) -> list[tuple[str, float]]:
        """The ``count`` most probable targets with their best pair log-probability (over the
        top containers, or with ``container`` fixed)."""
        if container is not None:
            c = self.names.container_index(container or NO_CONTAINER)
            rows = np.flatnonzero(self.top_containers == c)
            if not rows.size:
                return []
            scores = self.container_logp[c] + self.target_logp[rows[0]]
        else:
            scores = (self.container_logp[self.top_containers][:, None]
                      + self.target_logp).max(axis=0)
        order = np.argsort(-scores)[:count]
        return [(self.names.targets[i], float(scores[i])) for i in order]

    def best_containers(self, count: int) -> list[tuple[str, float]]:
        order = np.argsort(-self.container_logp)[:count]
        return [(self.names.containers[i], float(self.container_logp[i])) for i in order]


def _log_softmax(logits: torch.Tensor) -> torch.Tensor:
    return torch.log_softmax(logits.float(), dim=-1)


@torch.no_grad()
def _subgoal_logp(parser: LoadedParser, texts: Sequence[str]) -> np.ndarray:
    """[N, 8] log p(type) of the subgoal parser."""
    model = parser.model
    model.eval()
    nav_names, type_names = parser.step_names
    is_nav = torch.tensor([t == NAVIGATION for t in type_names])
    order = [type_names.index(t) for t in SUBGOAL_TYPES]
    nav_index = nav_names.index(NAVIGATION)
    out = []
    for start in range(0, len(texts), BATCH):
        ids, segs = batch_inputs(parser.vocab, texts[start:start + BATCH], None,
                                 model.config.max_len)
        memory, pad = model.encode(ids, segs)
        batch = ids.shape[0]
        nav = _log_softmax(model.decode(memory, pad, torch.zeros(batch, 0, dtype=torch.long))[0])
        per = []
        for label in range(len(nav_names)):
            prev = torch.full((batch, 1), label, dtype=torch.long)
            per.append(_log_softmax(model.decode(memory, pad, prev)[1]))
        chosen = torch.where(is_nav[None], nav[:, nav_index:nav_index + 1] + per[nav_index],
                             nav[:, 1 - nav_index:2 - nav_index] + per[1 - nav_index])
        out.append(chosen[:, order])
    return torch.cat(out).numpy() if out else np.zeros((0, len(SUBGOAL_TYPES)))


@torch.no_grad()
def _target_logp(parser: LoadedParser, texts: Sequence[str], next_texts: Sequence[str],
                 top: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per input: container log-probs [C], top containers [K], target log-probs [K, T]."""
    model = parser.model
    model.eval()
    none_index = parser.step_names[0].index(NO_CONTAINER)
    out = []
    for start in range(0, len(texts), BATCH):
        ids, segs = batch_inputs(parser.vocab, texts[start:start + BATCH],
                                 next_texts[start:start + BATCH], model.config.max_len)
        memory, pad = model.encode(ids, segs)
        batch = ids.shape[0]
        cont = _log_softmax(model.decode(memory, pad, torch.zeros(batch, 0, dtype=torch.long))[0])
        ranked = cont.argsort(dim=-1, descending=True)[:, :top]
        has_none = (ranked == none_index).any(dim=1)
        ranked[~has_none, -1] = none_index
        mem = memory.repeat_interleave(top, dim=0)
        msk = pad.repeat_interleave(top, dim=0)
        tgt = _log_softmax(model.decode(mem, msk, ranked.reshape(-1, 1))[1])
        tgt = tgt.reshape(batch, top, -1)
        for k in range(batch):
            out.append((cont[k].numpy(), ranked[k].numpy(), tgt[k].numpy()))
    return out


def task_evidence(parser: InstructionParser, tasks: Sequence[Sequence[str]],
                  top: int = TOP_CONTAINERS) -> list[list[InstructionEvidence]]:
    """Evidence for every instruction of every task (instructions in order), batched."""
    names = Names(parser.target.step_names[0], parser.target.step_names[1])
    texts = [t for task in tasks for t in task]
    following = [task[i + 1] if i + 1 < len(task) else '' for task in tasks
                 for i in range(len(task))]
    steps = _subgoal_logp(parser.subgoal, texts)
    pairs = _target_logp(parser.target, texts, following, top)
    out: list[list[InstructionEvidence]] = []
    k = 0
    for task in tasks:
        row = []
        for _ in task:
            cont, ranked, tgt = pairs[k]
            row.append(InstructionEvidence(names, steps[k], cont, ranked, tgt))
            k += 1
        out.append(row)
    return out
