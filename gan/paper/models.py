"""The conditional GAN of the seed paper (PAPER.md), in PyTorch.

Generator: noise (100) -> dense -> (4, T/4), LeakyReLU; label embedding (50) -> dense -> 4
values, held constant over the T/4 positions; concatenated (8 channels) -> ConvTranspose1d 128
(stride 1) -> 64 -> 4, kernel 15, batch norm + ReLU between, tanh out: (4, T) channels x, y,
pupil, blink closure, all in [-1, 1]. The paper maps the label embedding densely to (4, T/4),
which gives every class a fixed trajectory of its own: after 6 epochs of the joint model, the
mean x and y of 2000 windows of one class moved by 0.063 and 0.092 with that map (commit
bc5f7b8) and by 0.011 and 0.012 with the constant one (benchmarks/shared_trajectory.py: the
standard deviation over the 120 frames sampling uses, channel units, mean of 5 classes); real
windows start at arbitrary times, so their mean curve is flat. Where the paper doubles the
length with stride-2 transposed convolutions, we double it by nearest-neighbour upsampling
followed by a convolution (Odena et al. 2016): strided
transposed convolutions leave a period-2 "checkerboard" pattern, here a frame-to-frame
oscillation of the gaze (after 6 epochs: median step 2.23 deg/frame and second/first
difference ratio 1.58 with them, 1.68 and 1.26 without; real gaze 0.50 and 1.08).
Discriminator: label embedding -> dense T -> one extra input channel; two Conv1d of 128
filters (kernel 15, stride 2, LeakyReLU 0.2, dropout 0.3); dense -> one logit. Our additions:
the discriminator also sees the frame-to-frame differences of all four channels (scaled by
``MOTION_SCALE``), so frame-level jitter, which the paper's generator produces early on and
which makes eyes shiver, is easy for it to tell from real gaze (median step 0.5 deg/frame);
and, as one more constant channel, the window's closed fraction (mean blink closure, scaled
likewise): a window that never blinks, or blinks too often for its label, stands out.

Label embedding: a trait model embeds its 3 bins (3 x 50). The joint model's label is the
class 0..242, embedded as the sum of one 3 x 50 embedding per trait: the paper's 243-row
table leaves the classes that never occur in the data (216 of 243 in our windows) at their random start, while the
sum composes every class from bins the data does show.
"""

from __future__ import annotations

import torch
from torch import nn

from ..common.embedding import EMBEDDING, LabelEmbedding
from ..data.labels import Conditioning

LATENT = 100
KERNEL = 15
CHANNELS = 4
MOTION_SCALE = 10.0


class Generator(nn.Module):
    def __init__(self, conditioning: Conditioning, length: int = 300):
        super().__init__()
        self.quarter = length // 4
        self.embedding = LabelEmbedding(conditioning)
        self.label_dense = nn.Linear(EMBEDDING, 4)
        self.noise_dense = nn.Linear(LATENT, 4 * self.quarter)
        self.deconv1 = nn.ConvTranspose1d(8, 128, KERNEL, stride=1, padding=7)
        self.norm1 = nn.BatchNorm1d(128)
        self.conv2 = nn.Conv1d(128, 64, KERNEL, padding=7)
        self.norm2 = nn.BatchNorm1d(64)
        self.conv3 = nn.Conv1d(64, CHANNELS, KERNEL, padding=7)

    def forward(self, noise: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """(B, 100) noise, (B,) labels -> (B, 4, T) in [-1, 1]."""
        label = self.label_dense(self.embedding(labels)).unsqueeze(2).expand(-1, -1, self.quarter)
        noise = nn.functional.leaky_relu(self.noise_dense(noise), 0.2).view(-1, 4, self.quarter)
        h = torch.relu(self.norm1(self.deconv1(torch.cat([noise, label], dim=1))))
        h = torch.relu(self.norm2(self.conv2(nn.functional.interpolate(h, scale_factor=2, mode="nearest"))))
        return torch.tanh(self.conv3(nn.functional.interpolate(h, scale_factor=2, mode="nearest")))


class Discriminator(nn.Module):
    def __init__(self, conditioning: Conditioning, length: int = 300, spectral_norm: bool = True):
        super().__init__()
        wrap = nn.utils.parametrizations.spectral_norm if spectral_norm else (lambda layer: layer)
        self.length = length
        self.embedding = LabelEmbedding(conditioning)
        self.label_dense = nn.Linear(EMBEDDING, length)
        self.conv1 = wrap(nn.Conv1d(2 * CHANNELS + 2, 128, KERNEL, stride=2, padding=7))
        self.conv2 = wrap(nn.Conv1d(128, 128, KERNEL, stride=2, padding=7))
        self.dropout = nn.Dropout(0.3)
        self.out = wrap(nn.Linear(128 * (length // 4), 1))

    def forward(self, windows: torch.Tensor, labels: torch.Tensor) -> torch.Tensor:
        """(B, 4, T) windows, (B,) labels -> (B,) logits (real > 0)."""
        label = self.label_dense(self.embedding(labels)).view(-1, 1, self.length)
        motion = MOTION_SCALE * nn.functional.pad(torch.diff(windows, dim=2), (1, 0))
        closed = MOTION_SCALE * ((windows[:, 3:] + 1) / 2).mean(dim=2, keepdim=True).expand(-1, -1, self.length)
        h = self.dropout(nn.functional.leaky_relu(self.conv1(torch.cat([windows, motion, closed, label], dim=1)), 0.2))
        h = self.dropout(nn.functional.leaky_relu(self.conv2(h), 0.2))
        return self.out(h.flatten(1)).squeeze(1)
