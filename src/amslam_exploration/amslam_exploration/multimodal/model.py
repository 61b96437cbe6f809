"""The multimodal exploration transformer (paper appendix "Multimodal Exploration"), CPU-sized.

Four branches, as in the paper:

1. language: ``<cls> instruction <sep> next instruction <sep>`` (token, position and segment
   embeddings);
2. egocentric frames: a 4-layer stride-2 CNN per frame -> one token per step;
3. past actions: the previous policy action of the subgoal (``START`` first) and whether it
   succeeded -> one token per step;
4. the explored area ``[G, G]``: a 4-layer stride-2 CNN and a 2-layer FC network -> ``f4``.

Branches 1-3 go through one cross-modal transformer encoder (E.T.-style): language tokens attend to
language; the frame and action tokens of step ``t`` attend to the language and to the frame and
action tokens of steps ``<= t`` (causal), so one forward pass scores every step of a subgoal with
teacher forcing. The frame token's output at step ``t`` (``f123``) and ``f4`` of step ``t`` go
through the head MLP (256, 128) to the logits of :data:`~.features.ACTIONS`.

The shape is the paper's; the widths are scaled for a shared 2-core CPU (docs/exploration.md):
explored-area CNN 32, 32, 16, 8 channels (paper 128, 128, 64, 32), frames of 64 px.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import torch
from torch import nn

from .features import ACTIONS, FRAME_SIZE, MAX_LANGUAGE_TOKENS, N_PREV_ACTIONS


@dataclass(frozen=True)
class ModelConfig:
    """Sizes of :class:`ExplorationTransformer` (recorded in the checkpoint's sidecar)."""

    vocab_size: int = 1000
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 2
    d_ff: int = 256
    dropout: float = 0.1
    max_steps: int = 64
    max_tokens: int = MAX_LANGUAGE_TOKENS
    frame_size: int = FRAME_SIZE
    frame_pool: int = 1
    frame_channels: tuple[int, ...] = (16, 32, 32, 32)
    explored_size: int = 37
    explored_channels: tuple[int, ...] = (32, 32, 16, 8)
    explored_fc: tuple[int, ...] = (128, 32)
    head: tuple[int, ...] = (256, 128)
    n_actions: int = len(ACTIONS)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> ModelConfig:
        known = set(cls.__dataclass_fields__)
        kwargs: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v
                                  for k, v in d.items() if k in known}
        return cls(**kwargs)


def conv_stack(in_channels: int, channels: tuple[int, ...]) -> nn.Sequential:
    """3x3 convolutions of stride 2 with ReLU (the paper's explored-area CNN shape)."""
    layers: list[nn.Module] = []
    for c in channels:
        layers += [nn.Conv2d(in_channels, c, 3, stride=2, padding=1), nn.ReLU()]
        in_channels = c
    return nn.Sequential(*layers)


def conv_out(size: int, n: int) -> int:
    for _ in range(n):
        size = (size + 1) // 2
    return size


def mlp(sizes: list[int], dropout: float = 0.0) -> nn.Sequential:
    layers: list[nn.Module] = []
    for k in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[k], sizes[k + 1]))
        if k < len(sizes) - 2:
            layers.append(nn.ReLU())
            if dropout:
                layers.append(nn.Dropout(dropout))
    return nn.Sequential(*layers)


@dataclass
class Batch:
    """Inputs of a batch of subgoal segments (B segments, T steps, L language tokens).

    Attributes:
        lang_ids: ``long [B, L]`` token ids (0 = padding).
        lang_segments: ``long [B, L]`` 0 current instruction, 1 next instruction.
        frames: ``uint8 [B, T, S, S, 3]`` frames at 30 deg.
        explored: ``uint8 [B, T, G, G]`` egocentric explored area (0 / 1 / 2).
        prev_actions: ``long [B, T]`` previous policy action (``START`` at t = 0).
        last_success: ``bool [B, T]`` whether that action succeeded.
        step_mask: ``bool [B, T]`` True for real steps (False: padding).
        use_explored: ``bool [B]`` False where the explored area is switched off.
        actions: ``long [B, T]`` targets (-100 where there is none), for training.
    """

    lang_ids: torch.Tensor
    lang_segments: torch.Tensor
    frames: torch.Tensor
    explored: torch.Tensor
    prev_actions: torch.Tensor
    last_success: torch.Tensor
    step_mask: torch.Tensor
    use_explored: torch.Tensor
    actions: torch.Tensor | None = field(default=None)

    def to(self, device: str | torch.device) -> Batch:
        """The batch on ``device`` (a no-op on the CPU)."""
        if str(device) == 'cpu':
            return self
        moved = {k: (v.to(device) if isinstance(v, torch.Tensor) else v)
                 for k, v in self.__dict__.items()}
        return Batch(**moved)


class ExplorationTransformer(nn.Module):
    """See the module docstring; :meth:`forward` returns logits ``[B, T, n_actions]``."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        self.config = c = config
        d = c.d_model
        self.word = nn.Embedding(c.vocab_size, d, padding_idx=0)
        self.word_pos = nn.Embedding(c.max_tokens, d)
        self.segment = nn.Embedding(2, d)
        self.step_pos = nn.Embedding(c.max_steps, d)
        self.modality = nn.Embedding(3, d)  # language, frame, action
        self.frame_cnn = conv_stack(3, c.frame_channels)
        side = conv_out(c.frame_size // c.frame_pool, len(c.frame_channels))
        self.frame_fc = nn.Linear(c.frame_channels[-1] * side * side, d)
        self.prev_action = nn.Embedding(N_PREV_ACTIONS, d)
        self.success = nn.Embedding(2, d)
        self.norm_in = nn.LayerNorm(d)
        layer = nn.TransformerEncoderLayer(d, c.n_heads, c.d_ff, c.dropout, batch_first=True,
                                           norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, c.n_layers, enable_nested_tensor=False)
        self.norm_out = nn.LayerNorm(d)
        self.explored_cnn = conv_stack(1, c.explored_channels)
        eside = conv_out(c.explored_size, len(c.explored_channels))
        self.explored_fc = mlp([c.explored_channels[-1] * eside * eside, *c.explored_fc])
        self.explored_absent = nn.Parameter(torch.zeros(c.explored_fc[-1]))
        self.head = mlp([d + c.explored_fc[-1], *c.head, c.n_actions], c.dropout)

    # -- branches -------------------------------------------------------------------------------
    def encode_frames(self, frames: torch.Tensor) -> torch.Tensor:
        """``uint8 [N, S, S, 3]`` -> ``float [N, d]`` (average-pooled by ``frame_pool`` first)."""
        x = frames.permute(0, 3, 1, 2).float() / 255.0 - 0.5
        if self.config.frame_pool > 1:
            x = nn.functional.avg_pool2d(x, self.config.frame_pool)
        return self.frame_fc(self.frame_cnn(x).flatten(1))

    def encode_explored(self, explored: torch.Tensor) -> torch.Tensor:
        """``uint8 [N, G, G]`` (0 / 1 / 2) -> ``f4`` ``float [N, 32]``."""
        x = explored.float().unsqueeze(1) / 2.0
        return self.explored_fc(self.explored_cnn(x).flatten(1))

    def step_features(self, frames: torch.Tensor, explored: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """Per-step CNN features of ``[B, T, ...]`` inputs: ``[B, T, d]`` and ``[B, T, 32]``."""
        b, t = frames.shape[:2]
        f = self.encode_frames(frames.reshape(b * t, *frames.shape[2:])).reshape(b, t, -1)
        e = self.encode_explored(explored.reshape(b * t, *explored.shape[2:])).reshape(b, t, -1)
        return f, e

    # -- the cross-modal transformer ------------------------------------------------------------
    def attention_mask(self, n_lang: int, n_steps: int, device: torch.device) -> torch.Tensor:
        """``bool [L + 2T, L + 2T]``, True where attention is *not* allowed."""
        n = n_lang + 2 * n_steps
        block = torch.zeros(n, n, dtype=torch.bool, device=device)
        block[:n_lang, n_lang:] = True  # language sees only language
        step = torch.arange(n_steps, device=device)
        later = step[None, :] > step[:, None]  # [T, T]: key step after query step
        causal = later.repeat(2, 2)
        block[n_lang:, n_lang:] = causal
        return block

    def forward(self, batch: Batch, frame_features: torch.Tensor | None = None,
                explored_features: torch.Tensor | None = None) -> torch.Tensor:
        """Logits ``[B, T, n_actions]``; precomputed step features may be passed in."""
        c = self.config
        n_lang = batch.lang_ids.shape[1]
        n_steps = batch.prev_actions.shape[1]
        if frame_features is None or explored_features is None:
            frame_features, explored_features = self.step_features(batch.frames, batch.explored)
        dev = batch.lang_ids.device
        words = (self.word(batch.lang_ids) + self.segment(batch.lang_segments)
                 + self.word_pos(torch.arange(n_lang, device=dev).clamp(max=c.max_tokens - 1))
                 + self.modality.weight[0])
        pos = self.step_pos(torch.arange(n_steps, device=dev).clamp(max=c.max_steps - 1))
        frames = frame_features + pos + self.modality.weight[1]
        actions = (self.prev_action(batch.prev_actions)
                   + self.success(batch.last_success.long()) + pos + self.modality.weight[2])
        x = self.norm_in(torch.cat([words, frames, actions], dim=1))
        pad = torch.cat([batch.lang_ids == 0, ~batch.step_mask, ~batch.step_mask], dim=1)
        pad[:, 0] = False  # <cls> is always there, so no query row is fully masked
        mask = self.attention_mask(n_lang, n_steps, dev)
        h = self.norm_out(self.encoder(x, mask=mask, src_key_padding_mask=pad))
        f123 = h[:, n_lang:n_lang + n_steps]
        absent = self.explored_absent.expand_as(explored_features)
        f4 = torch.where(batch.use_explored[:, None, None], explored_features, absent)
        return self.head(torch.cat([f123, f4], dim=-1))


def parameter_count(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
