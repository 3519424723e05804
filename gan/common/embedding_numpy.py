"""The label embedding's forward pass in numpy (gan.common.embedding.LabelEmbedding from a checkpoint's
tensors), for sampling without torch: the paper's generator (gan.paper.generate) and the event models
(gan.events.sampling) embed labels through it.
"""

from __future__ import annotations

import numpy as np


def label_digits(labels: np.ndarray, traits: int) -> np.ndarray:
    """(N, traits) bins 0..2 of class labels: a joint class's base-3 digits O..N, or a trait model's bin."""
    labels = np.asarray(labels)
    return np.stack([(labels // 3 ** (traits - 1 - index)) % 3 for index in range(traits)], axis=-1)


def embed_labels(tensors: dict, traits: int, labels: np.ndarray) -> np.ndarray:
    """gan.common.embedding.LabelEmbedding in numpy: the sum of one embedding row per trait's bin."""
    digits = label_digits(labels, traits)
    return sum(tensors[f"embedding.tables.{index}.weight"][digits[:, index]] for index in range(traits))
