"""The U-Net (Ronneberger et al. 2015, the standard recipe): a contracting path of double 3x3
convolutions (batch norm, ReLU) with 2x2 max pooling, an expanding path of 2x2 transposed
convolutions concatenated with the matching encoder features, and a 1x1 head giving one logit per
pixel. Small by design: (8, 16, 32, 64, 128) channels, 0.49 M parameters. It runs at half the
sector image's resolution (2 x 2 average pooling in, bilinear upsampling of the logits out, both
inside the network, so the exported model maps the 256 x 192 image to 256 x 192 logits): the lumen
spans tens of pixels even at 2 mm, and ONNX Runtime then needs about 3 ms per frame on one core
instead of 13 ms at full resolution (benchmarks/perception_stages.py).

Imports torch: only the torch backend and the training code import this module.
"""

from __future__ import annotations

import torch
from torch import nn

DEFAULT_CHANNELS = (8, 16, 32, 64, 128)
DEFAULT_DOWNSAMPLE = 2


class DoubleConv(nn.Sequential):
    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__(
            nn.Conv2d(c_in, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out),
            nn.ReLU(inplace=True),
            nn.Conv2d(c_out, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out),
            nn.ReLU(inplace=True))


class UNet(nn.Module):
    """Input (N, 1, H, W) gray / 255 with H and W divisible by downsample * 2 ** (len(channels)
    - 1); output (N, 1, H, W) logits of 'lumen'."""

    def __init__(self, channels: tuple[int, ...] = DEFAULT_CHANNELS,
                 downsample: int = DEFAULT_DOWNSAMPLE) -> None:
        super().__init__()
        self.channels = tuple(int(c) for c in channels)
        self.downsample = int(downsample)
        c = 1
        self.down = nn.ModuleList()
        for c_out in self.channels[:-1]:
            self.down.append(DoubleConv(c, c_out))
            c = c_out
        self.bottom = DoubleConv(c, self.channels[-1])
        c = self.channels[-1]
        self.up = nn.ModuleList()
        self.merge = nn.ModuleList()
        for c_out in reversed(self.channels[:-1]):
            self.up.append(nn.ConvTranspose2d(c, c_out, 2, stride=2))
            self.merge.append(DoubleConv(2 * c_out, c_out))
            c = c_out
        self.head = nn.Conv2d(c, 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.downsample > 1:
            x = nn.functional.avg_pool2d(x, self.downsample)
        skips = []
        for block in self.down:
            x = block(x)
            skips.append(x)
            x = nn.functional.max_pool2d(x, 2)
        x = self.bottom(x)
        for up, merge in zip(self.up, self.merge, strict=True):
            x = merge(torch.cat([up(x), skips.pop()], dim=1))
        x = self.head(x)
        if self.downsample > 1:
            x = nn.functional.interpolate(x, scale_factor=self.downsample, mode='bilinear',
                                          align_corners=False)
        return x
