"""Checkpoint files: ``interaction_transformer.pt`` (float16 state dict) and
``interaction_transformer.json`` (the sidecar: config, vocabulary, command, data, settings,
history, times and the metrics measured with the weights as shipped)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from amslam_interaction.parsers.tokenizer import Vocabulary

from .model import InteractionTransformer, TransformerConfig

DEFAULT_DIR = Path(__file__).resolve().parent.parent / 'checkpoints'
NAME = 'interaction_transformer'


class CheckpointError(RuntimeError):
    """A checkpoint is missing or does not match its sidecar."""


def round_trip_float16(model: torch.nn.Module) -> None:
    """Round the floating-point weights to float16 in place (what is shipped)."""
    with torch.no_grad():
        for tensor in model.state_dict().values():
            if tensor.is_floating_point():
                tensor.copy_(tensor.half().float())


def paths(path: str | Path | None) -> tuple[Path, Path]:
    """(weights, sidecar) of a checkpoint given as its ``.pt`` file, a folder (any other path),
    or None / '' (the shipped one)."""
    p = Path(path) if path else DEFAULT_DIR / f'{NAME}.pt'
    if p.is_dir() or p.suffix != '.pt':  # a folder, made by save() if need be
        p = p / f'{NAME}.pt'
    return p, p.with_suffix('.json')


def save(path: str | Path, model: InteractionTransformer, vocab: Vocabulary,
         sidecar: dict[str, Any]) -> tuple[Path, Path]:
    """Write the weights (float16) and the sidecar at ``path`` (a folder or a ``.pt`` file)."""
    weights, side = paths(path)
    weights.parent.mkdir(parents=True, exist_ok=True)
    state = {k: (v.half() if v.is_floating_point() else v).detach().cpu().clone()
             for k, v in model.state_dict().items()}
    torch.save(state, weights)
    meta = {'name': NAME, 'config': model.config.to_dict(), **sidecar,
            'tokenizer_scheme': vocab.scheme, 'vocab': vocab.tokens}
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return weights, side


def load(path: str | Path | None = None, device: str = 'cpu'
         ) -> tuple[InteractionTransformer, Vocabulary, dict[str, Any]]:
    """(model in eval mode, vocabulary, sidecar) of a saved checkpoint (None: the shipped one)."""
    weights, side = paths(path)
    for p in (weights, side):
        if not p.is_file():
            raise CheckpointError(f'missing {p}; train one with python -m '
                                  'amslam_interaction.interaction_transformer train')
    meta = json.loads(side.read_text())
    vocab = Vocabulary(meta['vocab'], meta.get('tokenizer_scheme', 'words'))
    config = TransformerConfig.from_dict(meta['config'])
    if config.vocab_size != len(vocab):
        raise CheckpointError(f'{side}: vocab_size {config.vocab_size} != {len(vocab)} tokens')
    model = InteractionTransformer(config)
    state = torch.load(weights, map_location='cpu', weights_only=True)
    model.load_state_dict({k: v.float() if v.is_floating_point() else v
                           for k, v in state.items()})
    return model.to(device).eval(), vocab, meta
