"""The task reader's checkpoint: ``task_reader.pt`` (the goal model, float16) and
``task_reader.json`` (its sidecar).

The sidecar holds what rebuilds the reader besides the goal model's weights (its config, class
names and vocabulary, the template bank, the weights of the joint score, the search settings),
how it was made (command, git commit, torch version, data and its hash, seed, times), the
metrics on the held-out train floor plans, and a fixed sample of tasks with the readings the
checkpoint gave them, which its test reproduces. It names the per-instruction parsers it was
tuned with (SHA-256 of their weight files).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from ..parsers import checkpoint as parser_checkpoint
from ..parsers.hashing import file_sha256
from ..parsers.inference import InstructionParser, load_parsers
from ..parsers.tokenizer import Vocabulary
from .constraints import Constraints
from .goal_model import GoalConfig, GoalModel, GoalNet
from .reader import SceneAlternatives, TaskReader
from .search import SearchSettings, Weights
from .templates import TemplateBank

NAME = 'task_reader'
DEFAULT_DIR = parser_checkpoint.DEFAULT_DIR


class TaskReaderCheckpointError(RuntimeError):
    """The checkpoint is missing or inconsistent."""


def parser_hashes(directory: str | Path | None = None) -> dict[str, str]:
    """SHA-256 of the parsers' weight files (which parsers a reader was tuned with)."""
    root = Path(directory) if directory is not None else parser_checkpoint.DEFAULT_DIR
    return {name: file_sha256(root / f'{name}.pt')
            for name in (parser_checkpoint.SUBGOAL_NAME, parser_checkpoint.TARGET_NAME)}


def save(directory: Path, reader: TaskReader, sidecar: dict[str, Any]) -> tuple[Path, Path]:
    directory.mkdir(parents=True, exist_ok=True)
    net = reader.goal_model.net
    state = {k: (v.half() if v.is_floating_point() else v).clone()
             for k, v in net.state_dict().items()}
    weights = directory / f'{NAME}.pt'
    torch.save(state, weights)
    meta = {
        'name': NAME,
        **sidecar,
        'goal_model': {'config': net.config.to_dict(), 'classes': reader.goal_model.classes,
                       'tokenizer_scheme': reader.goal_model.vocab.scheme,
                       'vocab': reader.goal_model.vocab.tokens},
        'constraints': reader.constraints.to_constants(),
        'weights': reader.weights.to_dict(),
        'search': reader.settings.__dict__,
        **({'scene_alternatives': {**sidecar.get('scene_alternatives', {}),
                                   'floor': reader.scene.floor,
                                   'max_count': reader.scene.max_count}}
           if reader.scene is not None else {}),
        'templates': {'alpha': reader.bank.alpha, 'bank': reader.bank.to_list()},
    }
    side = directory / f'{NAME}.json'
    side.write_text(json.dumps(meta, indent=1) + '\n')
    return weights, side


def round_trip_float16(net: GoalNet) -> None:
    """The weights as shipped (float16 and back), in place."""
    with torch.no_grad():
        for tensor in net.state_dict().values():
            if tensor.is_floating_point():
                tensor.copy_(tensor.half().float())


def read_sidecar(directory: str | Path | None = None) -> dict[str, Any]:
    side = (Path(directory) if directory is not None else DEFAULT_DIR) / f'{NAME}.json'
    if not side.is_file():
        raise TaskReaderCheckpointError(
            f'missing {side}; train with python -m amslam_interaction.task_reader train')
    return json.loads(side.read_text())


def load_task_reader(directory: str | Path | None = None,
                     parser: InstructionParser | None = None) -> TaskReader:
    """The reader of a checkpoint directory (default: the shipped one), over ``parser`` (default:
    the shipped per-instruction parsers)."""
    root = Path(directory) if directory is not None else DEFAULT_DIR
    meta = read_sidecar(root)
    weights_file = root / f'{NAME}.pt'
    if not weights_file.is_file():
        raise TaskReaderCheckpointError(f'missing {weights_file}')
    gm = meta['goal_model']
    vocab = Vocabulary(gm['vocab'], gm.get('tokenizer_scheme', 'words'))
    config = GoalConfig(**gm['config'])
    if config.vocab_size != len(vocab):
        raise TaskReaderCheckpointError(f'vocab_size {config.vocab_size} != {len(vocab)} tokens')
    net = GoalNet(config)
    state = torch.load(weights_file, map_location='cpu', weights_only=True)
    net.load_state_dict({k: v.float() if v.is_floating_point() else v for k, v in state.items()})
    net.eval()
    bank = TemplateBank.from_list(meta['templates']['bank'], meta['templates']['alpha'])
    scene = meta.get('scene_alternatives')
    return TaskReader(parser or load_parsers(), GoalModel(net, vocab, gm['classes']), bank,
                      Constraints.from_constants(meta['constraints']),
                      Weights(**meta['weights']), SearchSettings(**meta['search']),
                      SceneAlternatives(scene['floor'], scene['max_count']) if scene else None)
