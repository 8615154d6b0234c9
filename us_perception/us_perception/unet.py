"""The U-Net (Ronneberger et al. 2015, the standard recipe): a contracting path of double 3x3
convolutions (batch norm, ReLU) with 2x2 max pooling, an expanding path of 2x2 transposed
convolutions concatenated with the matching encoder features, and a 1x1 head giving one logit per
pixel. Small by design: (8, 16, 32, 64, 128) channels, 0.49 M parameters, so ONNX Runtime runs a
256 x 192 sector image in about 8 ms on two CPU cores.

Imports torch: only the torch backend and the training code import this module.
"""

from __future__ import annotations

import torch
from torch import nn

DEFAULT_CHANNELS = (8, 16, 32, 64, 128)


class DoubleConv(nn.Sequential):
    def __init__(self, c_in: int, c_out: int) -> None:
        super().__init__(
            nn.Conv2d(c_in, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out),
            nn.ReLU(inplace=True),
            nn.Conv2d(c_out, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out),
            nn.ReLU(inplace=True))


class UNet(nn.Module):
    """Input (N, 1, H, W) gray / 255 with H and W divisible by 2 ** (len(channels) - 1);
    output (N, 1, H, W) logits of 'lumen'."""

    def __init__(self, channels: tuple[int, ...] = DEFAULT_CHANNELS) -> None:
        super().__init__()
        self.channels = tuple(int(c) for c in channels)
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
        skips = []
        for block in self.down:
            x = block(x)
            skips.append(x)
            x = nn.functional.max_pool2d(x, 2)
        x = self.bottom(x)
        for up, merge in zip(self.up, self.merge, strict=True):
            x = merge(torch.cat([up(x), skips.pop()], dim=1))
        return self.head(x)
