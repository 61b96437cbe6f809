"""Checkpoint files: ``<name>.pt`` (float16 state dict) and ``<name>.json`` (the sidecar).

The sidecar rebuilds and audits the model: its config, the vocabulary, the command, the data
(dataset config and index hash), the seed, per-epoch history, the time it took and the metrics
measured with the weights as saved (rounded to float16 and back).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from amslam_interaction.parsers.tokenizer import Vocabulary

from .model import ExplorationTransformer, ModelConfig

DEFAULT_DIR = Path(__file__).resolve().parent.parent / 'checkpoints'
NAME = 'multimodal_exploration'


class CheckpointError(RuntimeError):
    """A checkpoint is missing or does not match its sidecar."""


def round_trip_float16(model: torch.nn.Module) -> None:
    """Round the floating-point weights to float16 in place (what is shipped)."""
    with torch.no_grad():
        for tensor in model.state_dict().values():
            if tensor.is_floating_point():
                tensor.copy_(tensor.half().float())


def save(directory: Path, model: ExplorationTransformer, vocab: Vocabulary,
         sidecar: dict[str, Any], name: str = NAME) -> tuple[Path, Path]:
    """Write ``name.pt`` and ``name.json`` under ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    state = {k: (v.half() if v.is_floating_point() else v).clone()
             for k, v in model.state_dict().items()}
    weights = directory / f'{name}.pt'
    torch.save(state, weights)
    meta = {'name': name, 'config': model.config.to_dict(), **sidecar,
            'tokenizer_scheme': vocab.scheme, 'vocab': vocab.tokens}
    side = directory / f'{name}.json'
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return weights, side


def paths(path: str | Path | None) -> tuple[Path, Path]:
    """(weights, sidecar) of a checkpoint given as its ``.pt`` file, a folder, or None (shipped)."""
    p = Path(path) if path else DEFAULT_DIR / f'{NAME}.pt'
    if p.is_dir():
        p = p / f'{NAME}.pt'
    return p, p.with_suffix('.json')


def load(path: str | Path | None = None
         ) -> tuple[ExplorationTransformer, Vocabulary, dict[str, Any]]:
    """(model in eval mode, vocabulary, sidecar) of a saved checkpoint (None: the shipped one)."""
    weights, side = paths(path)
    for p in (weights, side):
        if not p.is_file():
            raise CheckpointError(f'missing {p}; train with python -m '
                                  'amslam_exploration.learning train --out DIR')
    meta = json.loads(side.read_text())
    vocab = Vocabulary(meta['vocab'], meta.get('tokenizer_scheme', 'words'))
    config = ModelConfig.from_dict(meta['config'])
    if config.vocab_size != len(vocab):
        raise CheckpointError(f'{side}: vocab_size {config.vocab_size} != {len(vocab)} tokens')
    model = ExplorationTransformer(config)
    state = torch.load(weights, map_location='cpu', weights_only=True)
    model.load_state_dict({k: v.float() if v.is_floating_point() else v
                           for k, v in state.items()})
    model.eval()
    return model, vocab, meta
