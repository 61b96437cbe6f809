"""The goal-text model: what the high-level goal says about the task's structure.

From ALFRED's goal description (``task_desc``, e.g. "Put a heated apple slice on the table") a
small Transformer encoder predicts, with one independent head each (:data:`HEADS`): the task type
(7), whether the object is sliced, and the type of each object role of the task's PDDL
parameters: the object, the parent receptacle, the movable receptacle and the lamp (``None``
where the task has none). The task reader uses its log-probabilities as the goal-text term of a
joint reading; its task-type head is the task-type classifier.

Input: ``<cls> goal <sep>`` (the parsers' tokenizer and vocabulary format). Heads read the
encoder's ``<cls>`` position. Labels come from ``task_type`` and ``pddl_params``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import Tensor, nn

from amslam_common.vocabulary import TASK_TYPES

from ..parsers.labels import NO_CONTAINER
from ..parsers.tokenizer import PAD_ID, Vocabulary

TASK_TYPE, SLICED = 'task_type', 'sliced'
ROLE_HEADS: dict[str, str] = {  # head -> pddl_params key
    'object': 'object_target', 'parent': 'parent_target', 'mrecep': 'mrecep_target',
    'lamp': 'toggle_target',
}
HEADS: tuple[str, ...] = (TASK_TYPE, SLICED, *ROLE_HEADS)
SLICED_CLASSES: tuple[str, ...] = ('False', 'True')


def head_classes(objects: Sequence[str]) -> dict[str, list[str]]:
    """Class names of every head (roles: ``None`` and ALFRED's object types)."""
    roles = [NO_CONTAINER, *objects]
    return {TASK_TYPE: list(TASK_TYPES), SLICED: list(SLICED_CLASSES),
            **{h: list(roles) for h in ROLE_HEADS}}


def goal_labels(traj: Mapping[str, Any]) -> dict[str, str]:
    """The class of every head for a trajectory (from its task type and PDDL parameters)."""
    p = traj['pddl_params']
    out = {TASK_TYPE: str(traj['task_type']), SLICED: str(bool(p.get('object_sliced')))}
    for head, key in ROLE_HEADS.items():
        out[head] = str(p.get(key) or NO_CONTAINER)
    return out


@dataclass
class GoalConfig:
    """Sizes of a GoalNet."""

    vocab_size: int
    head_sizes: list[int]
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 2
    d_ff: int = 256
    dropout: float = 0.1
    max_len: int = 64

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class GoalNet(nn.Module):
    """Encoder over word ids [B, L] -> one logit vector [B, C_h] per head."""

    def __init__(self, config: GoalConfig) -> None:
        super().__init__()
        self.config = config
        d = config.d_model
        self.tokens = nn.Embedding(config.vocab_size, d, padding_idx=PAD_ID)
        self.positions = nn.Embedding(config.max_len, d)
        self.embed_norm = nn.LayerNorm(d)
        self.dropout = nn.Dropout(config.dropout)
        layer = nn.TransformerEncoderLayer(d, config.n_heads, config.d_ff, config.dropout,
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, config.n_layers, enable_nested_tensor=False)
        self.encoder_norm = nn.LayerNorm(d)
        self.heads = nn.ModuleList(nn.Linear(d, c) for c in config.head_sizes)

    def forward(self, ids: Tensor) -> list[Tensor]:
        length = ids.shape[1]
        if length > self.config.max_len:
            raise ValueError(f'{length} tokens exceed max_len {self.config.max_len}')
        pos = torch.arange(length, device=ids.device)
        x = self.dropout(self.embed_norm(self.tokens(ids) + self.positions(pos)[None]))
        x = self.encoder_norm(self.encoder(x, src_key_padding_mask=ids == PAD_ID))
        return [head(x[:, 0]) for head in self.heads]


def encode_goals(vocab: Vocabulary, goals: Sequence[str], max_len: int) -> Tensor:
    """Padded ids [B, L] of ``<cls> goal <sep>``."""
    rows = [vocab.encode_pair(g, None, max_len)[0] for g in goals]
    ids = torch.full((len(rows), max(len(r) for r in rows)), PAD_ID, dtype=torch.long)
    for k, row in enumerate(rows):
        ids[k, :len(row)] = torch.tensor(row)
    return ids


class GoalModel:
    """A trained GoalNet with its vocabulary and class names."""

    def __init__(self, net: GoalNet, vocab: Vocabulary, classes: Mapping[str, list[str]]) -> None:
        self.net, self.vocab = net, vocab
        self.classes = {h: list(classes[h]) for h in HEADS}
        self.index = {h: {n: i for i, n in enumerate(c)} for h, c in self.classes.items()}

    @torch.no_grad()
    def log_probs(self, goals: Sequence[str], batch_size: int = 256
                  ) -> list[dict[str, dict[str, float]]]:
        """Per goal text, per head, log p(class) of every class."""
        self.net.eval()
        out: list[dict[str, dict[str, float]]] = []
        for start in range(0, len(goals), batch_size):
            chunk = list(goals[start:start + batch_size])
            logits = self.net(encode_goals(self.vocab, chunk, self.net.config.max_len))
            per_head = [torch.log_softmax(lg.float(), -1).tolist() for lg in logits]
            for k in range(len(chunk)):
                out.append({h: dict(zip(self.classes[h], per_head[j][k], strict=True))
                            for j, h in enumerate(HEADS)})
        return out
