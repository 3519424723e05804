"""The label embedding both model families condition on (torch): one 3 x ``EMBEDDING`` table per trait.

A trait model embeds its 3 bins. The joint model's label is the class 0..242, embedded as the sum of one
table per trait (its base-3 digits O..N), so every class composes from bins the data does show (a
243-row table, as the seed paper's, leaves the classes that never occur in the data at their random
start). The paper's generator and discriminator (gan.paper.models) and the event models
(gan.events.cgan, gan.events.mdn) hold one; gan.common.embedding_numpy is its numpy forward pass.
"""

from __future__ import annotations

import torch
from torch import nn

from ..data.labels import Conditioning

EMBEDDING = 50


class LabelEmbedding(nn.Module):
    def __init__(self, conditioning: Conditioning):
        super().__init__()
        self.traits = conditioning.traits
        self.tables = nn.ModuleList(nn.Embedding(3, EMBEDDING) for _ in range(self.traits))

    def forward(self, labels: torch.Tensor) -> torch.Tensor:
        total = 0
        for index, table in enumerate(self.tables):
            bins = torch.div(labels, 3 ** (self.traits - 1 - index), rounding_mode="floor") % 3
            total = total + table(bins)
        return total
