"""The object interaction transformer: one cross-modal encoder over the instruction, the frames
and the past actions of an interaction subgoal (E.T.-style, sized for a CPU).

Tokens: the instruction's words (learned word + position embeddings), then one token per step
``t``: the frame before the step's action (a 4-layer stride-2 CNN and a linear map), plus the
embeddings of the previous action and of the type it acted on (:data:`~.features.START` at the
first step), plus a step embedding. Words attend to words; step ``t`` attends to every word and
to steps ``0..t`` (causal). Two heads read each step token: the next action
(:data:`~.features.ACTIONS`, ``End`` included) and the object type its mask should cover, the
type head also given the action (the ground truth while training, the chosen one when acting:
the parsers' two-step decoding).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import torch
from torch import nn

from .features import (
    ACTIONS,
    FRAME_SIZE,
    MAX_LANGUAGE_TOKENS,
    MAX_SUBGOAL_STEPS,
    N_PREV_ACTIONS,
    TYPES,
)


@dataclass(frozen=True)
class TransformerConfig:
    """Sizes of :class:`InteractionTransformer`."""

    vocab_size: int = 2000
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 3
    d_ff: int = 256
    dropout: float = 0.1
    max_language: int = MAX_LANGUAGE_TOKENS
    max_steps: int = MAX_SUBGOAL_STEPS
    frame_size: int = FRAME_SIZE
    cnn_widths: tuple[int, ...] = (16, 32, 64, 128)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TransformerConfig:
        data = dict(data)
        data['cnn_widths'] = tuple(data.get('cnn_widths', cls.cnn_widths))
        return cls(**data)


class FrameEncoder(nn.Module):
    """``uint8 [N, S, S, 3]`` frames -> ``float [N, d_model]``: stride-2 convolutions with
    group norm and ReLU down to ``S / 16``, flattened, then one linear map."""

    def __init__(self, config: TransformerConfig) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width_in = 3
        for k, width in enumerate(config.cnn_widths):
            kernel = 5 if k == 0 else 3
            layers += [nn.Conv2d(width_in, width, kernel, stride=2, padding=kernel // 2),
                       nn.GroupNorm(8, width), nn.ReLU(inplace=True)]
            width_in = width
        self.cnn = nn.Sequential(*layers)
        side = config.frame_size // 2 ** len(config.cnn_widths)
        self.proj = nn.Linear(width_in * side * side, config.d_model)

    def forward(self, frames: torch.Tensor) -> torch.Tensor:
        x = frames.permute(0, 3, 1, 2).float().div(255.0).sub(0.5)
        return self.proj(self.cnn(x).flatten(1))


class InteractionTransformer(nn.Module):
    """See the module docstring; :meth:`forward` gives the logits of every step."""

    def __init__(self, config: TransformerConfig) -> None:
        super().__init__()
        self.config = c = config
        self.word = nn.Embedding(c.vocab_size, c.d_model, padding_idx=0)
        self.word_pos = nn.Embedding(c.max_language, c.d_model)
        self.frames = FrameEncoder(c)
        self.prev_action = nn.Embedding(N_PREV_ACTIONS, c.d_model)
        self.prev_type = nn.Embedding(len(TYPES) + 1, c.d_model)
        self.step_pos = nn.Embedding(c.max_steps, c.d_model)
        self.modality = nn.Embedding(2, c.d_model)
        layer = nn.TransformerEncoderLayer(c.d_model, c.n_heads, c.d_ff, c.dropout,
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, c.n_layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(c.d_model)
        self.action_head = nn.Sequential(nn.Linear(c.d_model, c.d_model), nn.ReLU(),
                                         nn.Linear(c.d_model, len(ACTIONS)))
        self.action_in = nn.Embedding(len(ACTIONS), c.d_model)
        self.type_head = nn.Sequential(nn.Linear(c.d_model, c.d_model), nn.ReLU(),
                                       nn.Linear(c.d_model, len(TYPES)))

    def encode(self, words: torch.Tensor, frames: torch.Tensor, prev_action: torch.Tensor,
               prev_type: torch.Tensor, steps: torch.Tensor) -> torch.Tensor:
        """The step tokens after the encoder.

        Args:
            words: ``int64 [B, L]`` token ids, 0 = padding.
            frames: ``uint8 [B, T, S, S, 3]``.
            prev_action: ``int64 [B, T]`` the previous action (START at step 0).
            prev_type: ``int64 [B, T]`` the type it acted on (NO_TYPE for START).
            steps: ``bool [B, T]`` True for real steps (False: padding).

        Returns:
            ``float [B, T, d_model]``.
        """
        b, n_words = words.shape
        n_steps = prev_action.shape[1]
        device = words.device
        lang = self.word(words) + self.word_pos(torch.arange(n_words, device=device))
        lang = lang + self.modality.weight[0]
        flat = frames.reshape(b * n_steps, *frames.shape[2:])
        real = steps.reshape(-1)
        if bool(real.all()) or not bool(real.any()):
            pix = self.frames(flat)
        else:  # the CNN sees the real steps only (padding is most frames of a mixed batch)
            seen = self.frames(flat[real])
            pix = seen.new_zeros(b * n_steps, seen.shape[-1])
            pix[real] = seen
        step = (pix.reshape(b, n_steps, -1) + self.prev_action(prev_action)
                + self.prev_type(prev_type)
                + self.step_pos(torch.arange(n_steps, device=device)) + self.modality.weight[1])
        x = torch.cat([lang, step], dim=1)
        total = n_words + n_steps
        blocked = torch.zeros(total, total, dtype=torch.bool, device=device)
        blocked[:n_words, n_words:] = True  # words see words only
        blocked[n_words:, n_words:] = torch.triu(
            torch.ones(n_steps, n_steps, dtype=torch.bool, device=device), diagonal=1)
        pad = torch.cat([words == 0, ~steps], dim=1)
        pad[:, 0] = False  # <cls> is always there: no row attends to nothing
        out = self.encoder(x, mask=blocked, src_key_padding_mask=pad)
        return self.norm(out[:, n_words:])

    def type_logits(self, hidden: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """``float [B, T, d]`` step tokens and ``int64 [B, T]`` actions -> ``[B, T, n_types]``."""
        return self.type_head(hidden + self.action_in(action))

    def forward(self, words: torch.Tensor, frames: torch.Tensor, prev_action: torch.Tensor,
                prev_type: torch.Tensor, steps: torch.Tensor,
                action: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Action logits ``[B, T, n_actions]`` and type logits ``[B, T, n_types]``; the type head
        is given ``action`` ``int64 [B, T]`` (teacher forcing), else the arg-max action."""
        hidden = self.encode(words, frames, prev_action, prev_type, steps)
        actions = self.action_head(hidden)
        chosen = actions.argmax(-1) if action is None else action
        return actions, self.type_logits(hidden, chosen)
