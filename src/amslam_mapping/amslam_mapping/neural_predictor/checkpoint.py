"""Checkpoint files: ``NAME.pt`` (model config and weights) with its sidecar ``NAME.json``.

The sidecar names what produced the weights: the command, the data (split folder, shards,
groups, the held-out floor plans), the seed and settings, the validation metrics of the kept
state, the time taken, and the machine (device, torch threads).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from .model import LocalMapNet, ModelConfig

FORMAT_VERSION = 1
CHECKPOINT_DIR = Path(__file__).resolve().parent / 'checkpoints'
DEFAULT_CHECKPOINT = CHECKPOINT_DIR / 'local_map_cnn.pt'
"""The shipped checkpoint (``local_predictor_checkpoint: ''``)."""


def sidecar_path(path: Path) -> Path:
    return path.with_suffix('.json')


def save(path: Path, model: LocalMapNet, state_dict: dict[str, torch.Tensor],
         sidecar: dict[str, Any]) -> None:
    """Write the weights and the sidecar (both replaced atomically)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix('.pt.tmp')
    torch.save({'format_version': FORMAT_VERSION, 'config': model.config.to_dict(),
                'state_dict': state_dict}, tmp)
    tmp.replace(path)
    side = sidecar_path(path)
    tmp_side = side.with_suffix('.json.tmp')
    tmp_side.write_text(json.dumps(sidecar, indent=1) + '\n')
    tmp_side.replace(side)


def resolve(path: str | Path | None) -> Path:
    """The checkpoint a parameter names ('' or None: the shipped one)."""
    return DEFAULT_CHECKPOINT if not path else Path(path).expanduser()


def load(path: str | Path | None = None, device: str | torch.device = 'cpu') -> LocalMapNet:
    """The model of a checkpoint in eval mode (FileNotFoundError names the path)."""
    file = resolve(path)
    if not file.is_file():
        raise FileNotFoundError(f'local-map CNN checkpoint not found: {file}')
    blob = torch.load(file, map_location=device, weights_only=True)
    if blob.get('format_version') != FORMAT_VERSION:
        raise ValueError(f'{file}: checkpoint format {blob.get("format_version")}, '
                         f'expected {FORMAT_VERSION}')
    model = LocalMapNet(ModelConfig.from_dict(blob['config']))
    model.load_state_dict(blob['state_dict'])
    return model.to(device).eval()


def read_sidecar(path: str | Path | None = None) -> dict[str, Any]:
    result: dict[str, Any] = json.loads(sidecar_path(resolve(path)).read_text())
    return result
