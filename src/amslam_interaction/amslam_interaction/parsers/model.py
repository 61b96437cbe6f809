"""The parsers' network: a word-token Transformer encoder and a short auto-regressive decoder.

This is the uni-modal (language-only) form of the paper's cross-modal transformer. The encoder
reads ``<cls> instruction <sep> [next instruction <sep>]`` (learned token, position and segment
embeddings). A decoder then predicts a short sequence of labels, one class set per step, each step
attending over the encoded words and conditioned on the labels before it:

- subgoal parser: step 0 is-navigation (2 classes), step 1 the subgoal type (8);
- target object parser: step 0 the container, step 1 the target given the container.

Both parsers are this class with different ``step_classes``; they share no weights.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import torch
from torch import Tensor, nn

from .tokenizer import PAD_ID


@dataclass
class ParserConfig:
    """Sizes of a ParserNet (all small: the models train on two CPU cores)."""

    vocab_size: int
    step_classes: list[int] = field(default_factory=lambda: [2])
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 2
    n_decoder_layers: int = 1
    d_ff: int = 256
    dropout: float = 0.1
    max_len: int = 96

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


class ParserNet(nn.Module):
    """Encoder over word ids [B, L] and a decoder over S label steps -> S logits [B, C_s]."""

    def __init__(self, config: ParserConfig) -> None:
        super().__init__()
        self.config = config
        d = config.d_model
        self.tokens = nn.Embedding(config.vocab_size, d, padding_idx=PAD_ID)
        self.positions = nn.Embedding(config.max_len, d)
        self.segments = nn.Embedding(2, d)
        self.embed_norm = nn.LayerNorm(d)
        self.dropout = nn.Dropout(config.dropout)
        enc_layer = nn.TransformerEncoderLayer(d, config.n_heads, config.d_ff, config.dropout,
                                               batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(enc_layer, config.n_layers,
                                             enable_nested_tensor=False)
        self.encoder_norm = nn.LayerNorm(d)
        n_steps = len(config.step_classes)
        self.start = nn.Parameter(torch.zeros(d))
        self.step_positions = nn.Embedding(n_steps, d)
        # Step s > 0 is fed the label of step s - 1.
        self.label_embeddings = nn.ModuleList(
            nn.Embedding(c, d) for c in config.step_classes[:-1])
        dec_layer = nn.TransformerDecoderLayer(d, config.n_heads, config.d_ff, config.dropout,
                                               batch_first=True, norm_first=True)
        self.decoder = nn.TransformerDecoder(dec_layer, config.n_decoder_layers)
        self.decoder_norm = nn.LayerNorm(d)
        self.heads = nn.ModuleList(nn.Linear(d, c) for c in config.step_classes)
        nn.init.normal_(self.start, std=0.02)

    @property
    def n_steps(self) -> int:
        return len(self.config.step_classes)

    def encode(self, ids: Tensor, segments: Tensor) -> tuple[Tensor, Tensor]:
        """Encoded words [B, L, d] and the padding mask [B, L] (True = padding)."""
        length = ids.shape[1]
        if length > self.config.max_len:
            raise ValueError(f'sequence of {length} tokens exceeds max_len {self.config.max_len}')
        pos = torch.arange(length, device=ids.device)
        x = self.tokens(ids) + self.positions(pos)[None] + self.segments(segments)
        x = self.dropout(self.embed_norm(x))
        pad = ids == PAD_ID
        return self.encoder_norm(self.encoder(x, src_key_padding_mask=pad)), pad

    def decode(self, memory: Tensor, pad: Tensor, previous: Tensor) -> list[Tensor]:
        """Logits of steps 0..k for the labels ``previous`` [B, k] of steps 0..k-1."""
        batch, k = previous.shape[0], previous.shape[1]
        inputs = [self.start.expand(batch, -1)]
        inputs += [self.label_embeddings[s](previous[:, s]) for s in range(k)]
        steps = torch.arange(k + 1, device=memory.device)
        tgt = torch.stack(inputs, dim=1) + self.step_positions(steps)[None]
        causal = nn.Transformer.generate_square_subsequent_mask(k + 1, device=memory.device)
        out = self.decoder(tgt, memory, tgt_mask=causal, tgt_is_causal=True,
                           memory_key_padding_mask=pad)
        out = self.decoder_norm(out)
        return [self.heads[s](out[:, s]) for s in range(k + 1)]

    def forward(self, ids: Tensor, segments: Tensor, labels: Tensor) -> list[Tensor]:
        """Teacher-forced logits of every step; ``labels`` [B, S] (the last column is unused)."""
        memory, pad = self.encode(ids, segments)
        return self.decode(memory, pad, labels[:, :self.n_steps - 1])

    @torch.no_grad()
    def predict(self, ids: Tensor, segments: Tensor, beam: int = 3
                ) -> tuple[Tensor, Tensor]:
        """Most probable label sequence [B, S] by beam search, and each step's probability [B, S].

        The probability of step s is that of its label given the labels chosen before it.
        """
        labels, probs = self.beam_search(ids, segments, beam, keep=1)
        return labels[:, 0], probs[:, 0]

    @torch.no_grad()
    def beam_search(self, ids: Tensor, segments: Tensor, beam: int = 3, keep: int = 1
                    ) -> tuple[Tensor, Tensor]:
        """The ``keep`` most probable label sequences [B, K, S] found by a beam of width ``beam``
        (at least ``keep``), best first, with each step's conditional probability [B, K, S].

        ``keep`` may exceed the number of distinct sequences only when the last step has fewer
        classes than asked for; it is clipped to what exists.
        """
        beam = max(beam, keep)
        memory, pad = self.encode(ids, segments)
        batch = ids.shape[0]
        # Beams: labels [B, K, s], log-probability [B, K], step probabilities [B, K, s].
        labels = torch.zeros(batch, 1, 0, dtype=torch.long, device=ids.device)
        score = torch.zeros(batch, 1, device=ids.device)
        probs = torch.zeros(batch, 1, 0, device=ids.device)
        for s in range(self.n_steps):
            k = labels.shape[1]
            mem = memory.repeat_interleave(k, dim=0)
            msk = pad.repeat_interleave(k, dim=0)
            logits = self.decode(mem, msk, labels.reshape(batch * k, s))[s]
            p = logits.softmax(-1).reshape(batch, k, -1)
            total = score[:, :, None] + p.clamp_min(1e-12).log()
            width = beam if s < self.n_steps - 1 else keep
            width = min(width, total.shape[1] * total.shape[2])
            score, flat = total.reshape(batch, -1).topk(width, dim=-1)
            parent, label = flat // p.shape[2], flat % p.shape[2]
            take = parent[:, :, None].expand(-1, -1, s)
            labels = torch.cat([labels.gather(1, take), label[:, :, None]], dim=2)
            step_p = p.reshape(batch, -1).gather(1, flat)
            probs = torch.cat([probs.gather(1, take), step_p[:, :, None]], dim=2)
        return labels, probs


def count_parameters(model: nn.Module) -> int:
    return sum(p.numel() for p in model.parameters())
