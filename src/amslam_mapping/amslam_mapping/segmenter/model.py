"""The segmenter network: a small U-Net with a per-pixel type head and an instance-boundary head.

The paper runs a pre-trained Mask R-CNN. No pretrained weights can be had here and torchvision
does not import beside the project's torch, so the network is a plain-torch encoder-decoder
sized for one CPU core: a stride-2 stem (S/2), four stride-2 stages (S/4 to S/32), additive
skips back up to S/2, a 1x1 head there, and the logits upsampled bilinearly to the input
size. The output ``logits [B, C + 1, S, S]`` holds

- ``logits[:, :C]``: the type of every pixel (:data:`amslam_mapping.segmenter.classes.
  CLASS_NAMES`, structure types included);
- ``logits[:, C]``: an instance-boundary logit: the pixel touches another instance of its own
  type (where two Cabinets meet), so that connected components of one type can be cut apart.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn.functional as F
from torch import nn


@dataclass(frozen=True)
class SegmenterConfig:
    """Network sizes. ``widths[k]``: channels at ``S / 2**(k + 1)`` (the stem is ``widths[0]``
    at S/2); ``size``: the input size S (divisible by ``2**len(widths)``)."""

    n_classes: int
    widths: tuple[int, ...] = (24, 32, 64, 96, 128)
    size: int = 128

    def to_dict(self) -> dict[str, object]:
        out = asdict(self)
        out['widths'] = list(self.widths)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, object]) -> SegmenterConfig:
        widths = data.get('widths', cls.widths)
        n_classes = data['n_classes']
        size = data.get('size', 128)
        assert isinstance(widths, list | tuple) and isinstance(n_classes, int)
        assert isinstance(size, int)
        return cls(n_classes, tuple(int(w) for w in widths), size)


def _conv(c_in: int, c_out: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    """3x3 convolution, batch norm, ReLU: ``[B, c_in, H, W] -> [B, c_out, H/stride, W/stride]``."""
    return nn.Sequential(
        nn.Conv2d(c_in, c_out, 3, stride, padding=dilation, dilation=dilation, bias=False),
        nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


class SegmenterNet(nn.Module):
    """``rgb float32 [B, 3, S, S]`` (0-1) -> ``logits float32 [B, C + 1, S, S]``.

    Stem: two 3x3 convolutions, the first of stride 2 (``[B, w0, S/2, S/2]``). Stage k: a stride-2
    and a plain 3x3 convolution (``[B, w[k+1], S/2**(k+2), ...]``); the deepest adds a dilated
    convolution (residual) for context: a Cabinet door and a Drawer front differ in shape, not
    colour. Decoder: 2x nearest upsampling, plus the 1x1-projected skip of that scale, one 3x3
    convolution; back at S/2 the 1x1 head, then bilinear upsampling of the logits to S.
    """

    MEAN = (0.45, 0.42, 0.38)
    STD = (0.25, 0.25, 0.25)

    def __init__(self, config: SegmenterConfig) -> None:
        super().__init__()
        self.config = config
        w = config.widths
        self.stem = nn.Sequential(_conv(3, w[0], stride=2), _conv(w[0], w[0]))
        self.down = nn.ModuleList(
            nn.Sequential(_conv(w[k], w[k + 1], stride=2), _conv(w[k + 1], w[k + 1]))
            for k in range(len(w) - 1))
        self.context = _conv(w[-1], w[-1], dilation=2)
        self.skip = nn.ModuleList(nn.Conv2d(w[k], w[k + 1], 1) for k in range(len(w) - 1))
        self.refine = nn.ModuleList(_conv(w[k + 1], w[k]) for k in range(len(w) - 1))
        self.head = nn.Conv2d(w[0], config.n_classes + 1, 1)
        self.mean: torch.Tensor
        self.std: torch.Tensor
        self.register_buffer('mean', torch.tensor(self.MEAN).view(1, 3, 1, 1), persistent=False)
        self.register_buffer('std', torch.tensor(self.STD).view(1, 3, 1, 1), persistent=False)

    def forward(self, rgb: torch.Tensor, full_size: bool = True) -> torch.Tensor:
        """``[B, 3, S, S]`` in [0, 1] -> ``[B, C + 1, S, S]`` (type logits, boundary logit);
        ``full_size=False``: the head's own ``[B, C + 1, S/2, S/2]`` (training computes its loss
        there: the upsampled 109-channel loss was half of a training step's time)."""
        x = self.stem((rgb - self.mean) / self.std)
        skips = [x]
        for block in self.down:
            x = block(x)
            skips.append(x)
        x = self.context(x) + x
        for k in range(len(self.down) - 1, -1, -1):
            x = F.interpolate(x, scale_factor=2.0, mode='nearest')
            x = self.refine[k](x + self.skip[k](skips[k]))
        logits = self.head(x)
        if not full_size:
            return logits
        return F.interpolate(logits, size=rgb.shape[-2:], mode='bilinear', align_corners=False)

    def memory_format(self, channels_last: bool) -> SegmenterNet:
        """The weights in channels-last layout (faster convolutions on CPU) or the default."""
        fmt = torch.channels_last if channels_last else torch.contiguous_format
        return self.to(memory_format=fmt)  # type: ignore[call-overload]

    def n_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())
