"""Checkpoint files: ``<name>.pt`` (state dict, float16) and ``<name>.json`` (the sidecar).

The sidecar holds everything needed to rebuild and audit the model: its config, the vocabulary,
the class names of every decoding step, the training data hash, the command, timings and the
metrics measured with the weights exactly as saved (rounded to float16 and back).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from .model import ParserConfig, ParserNet
from .tokenizer import Vocabulary

DEFAULT_DIR = Path(__file__).resolve().parent.parent / 'checkpoints'
SUBGOAL_NAME = 'subgoal_parser'
TARGET_NAME = 'target_parser'


class CheckpointError(RuntimeError):
    """A checkpoint is missing or does not match its sidecar."""


def round_trip_float16(model: ParserNet) -> None:
    """Round the model's floating-point weights to float16 in place (what is shipped)."""
    with torch.no_grad():
        for tensor in model.state_dict().values():
            if tensor.is_floating_point():
                tensor.copy_(tensor.half().float())


def save(directory: Path, name: str, model: ParserNet, vocab: Vocabulary,
         step_names: list[list[str]], sidecar: dict[str, Any]) -> tuple[Path, Path]:
    """Write ``name.pt`` and ``name.json`` under ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    state = {k: (v.half() if v.is_floating_point() else v).clone()
             for k, v in model.state_dict().items()}
    weights = directory / f'{name}.pt'
    torch.save(state, weights)
    meta = {
        'name': name,
        'config': model.config.to_dict(),
        'step_names': step_names,
        **sidecar,
        'tokenizer_scheme': vocab.scheme,
        'vocab': vocab.tokens,
    }
    side = directory / f'{name}.json'
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return weights, side


def load(directory: str | Path | None, name: str
         ) -> tuple[ParserNet, Vocabulary, list[list[str]], dict[str, Any]]:
    """(model in eval mode, vocabulary, class names per step, sidecar) of a saved parser."""
    directory = Path(directory) if directory is not None else DEFAULT_DIR
    weights, side = directory / f'{name}.pt', directory / f'{name}.json'
    for path in (weights, side):
        if not path.is_file():
            raise CheckpointError(
                f'missing {path}; train with python -m amslam_interaction.parsers train '
                f'--out {directory}')
    meta = json.loads(side.read_text())
    vocab = Vocabulary(meta['vocab'], meta.get('tokenizer_scheme', 'words'))
    config = ParserConfig(**meta['config'])
    if config.vocab_size != len(vocab):
        raise CheckpointError(f'{side}: vocab_size {config.vocab_size} != {len(vocab)} tokens')
    model = ParserNet(config)
    state = torch.load(weights, map_location='cpu', weights_only=True)
    model.load_state_dict({k: v.float() if v.is_floating_point() else v
                           for k, v in state.items()})
    model.eval()
    return model, vocab, meta['step_names'], meta
