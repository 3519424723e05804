"""The evaluation's judge: a 1-D CNN that tells personality bins from real windows, and the splits.

Input: (W, T, 4) raw windows (x, y in device space, pupil mm, blink 0/1), encoded by a
``gan.paper.normaliser.Normaliser`` fitted to the classifier's own training windows (x, y -> 2v - 1,
pupil min-max, blink a soft closure), so real and synthetic windows go through the same map.

Network: three Conv1d layers (32, 64, 64 filters, kernel 5, stride 2, batch norm, ReLU), then
the mean and the maximum over time (128 features: window-level statistics such as where the
eyes rest, pupil size, how often they jump), dropout 0.3 and six linear heads: one per trait
(O, C, E, A, N; 3 bins) and one for the joint class (one output per joint class found in the
data set, as the paper's classifier had one per class seen). One network for all six keeps
the six protocols' trainings to one per split; the loss is the mean of the six
cross-entropies. Adam, learning rate 1e-3 and beta1 0.5 (the paper's classifier), batch 64.
The same seed, data and thread count give the same weights.

Splits (index arrays into the windows):
- ``random_split``: the paper's protocol, windows drawn at random; a test window overlaps
  training windows of the same participant (windows every 60 of 300 frames), so the
  classifier can pass by recognising participants.
- ``participant_folds``: grouped k-fold; participants shuffled by the seed and dealt into k
  folds, so no participant has windows on both sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ..data.labels import JOINT, TRAITS
from ..data.windows import labels_for
from ..paper.normaliser import Normaliser

HEADS = (*TRAITS, "joint")
BATCH = 64
LEARNING_RATE = 1e-3
BETA1 = 0.5
DROPOUT = 0.3
PREDICT_BATCH = 1024


class Network(nn.Module):
    """(B, 4, T) encoded windows -> {head: (B, classes) logits}."""

    def __init__(self, joint_classes: int):
        super().__init__()
        layers, width = [], 4
        for filters in (32, 64, 64):
            layers += [nn.Conv1d(width, filters, 5, stride=2, padding=2), nn.BatchNorm1d(filters), nn.ReLU()]
            width = filters
        self.trunk = nn.Sequential(*layers)
        self.dropout = nn.Dropout(DROPOUT)
        self.heads = nn.ModuleDict(
            {name: nn.Linear(2 * width, 3 if name != "joint" else joint_classes) for name in HEADS}
        )

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        features = self.trunk(x)
        pooled = self.dropout(torch.cat([features.mean(dim=2), features.amax(dim=2)], dim=1))
        return {name: head(pooled) for name, head in self.heads.items()}


@dataclass
class Classifier:
    """A trained network with its input normaliser and the joint classes its joint head names."""

    network: Network
    normaliser: Normaliser
    joint_classes: np.ndarray  # (K,) joint class (0..242) of each joint output

    def predict(self, windows: np.ndarray) -> dict[str, np.ndarray]:
        """{head: (W, classes) probabilities} for raw windows; trait heads' columns are bins 0..2."""
        self.network.eval()
        parts = {name: [] for name in HEADS}
        with torch.no_grad():
            for start in range(0, len(windows), PREDICT_BATCH):
                x = _tensor(self.normaliser.encode(windows[start : start + PREDICT_BATCH]))
                for name, logits in self.network(x).items():
                    parts[name].append(torch.softmax(logits, dim=1).numpy().astype(np.float64))
        return {name: np.concatenate(chunks) for name, chunks in parts.items()}


def targets(bins: np.ndarray, joint_classes: np.ndarray) -> dict[str, np.ndarray]:
    """Per head, the output index of each window's class; -1 where there is none to check.

    ``bins`` (W, 5) may hold -1 for a trait with no requested bin (a trait model's windows say
    nothing of the other traits); the joint target is -1 unless all five bins are given and the
    joint head has an output for that class.
    """
    bins = np.asarray(bins)
    result = {trait: bins[:, index] for index, trait in enumerate(TRAITS)}
    complete = np.all(bins >= 0, axis=1)
    joint = labels_for(np.where(complete[:, None], bins, 0), JOINT)
    position = np.minimum(np.searchsorted(joint_classes, joint), len(joint_classes) - 1)
    result["joint"] = np.where(complete & (joint_classes[position] == joint), position, -1)
    return result


def _tensor(encoded: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(encoded.transpose(0, 2, 1), np.float32))


def train_classifier(
    windows: np.ndarray,
    bins: np.ndarray,
    joint_classes: np.ndarray,
    epochs: int,
    seed: int,
    progress: bool = True,
    desc: str = "classifier",
) -> Classifier:
    """Train on raw (W, T, 4) windows and their (W, 5) bins; joint_classes: the joint head's classes, sorted."""
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(seed)
    normaliser = Normaliser.fit(windows)
    x = _tensor(normaliser.encode(windows))
    y = {name: torch.from_numpy(labels) for name, labels in targets(bins, joint_classes).items()}
    network = Network(len(joint_classes))
    optimizer = torch.optim.Adam(network.parameters(), lr=LEARNING_RATE, betas=(BETA1, 0.999))
    loss_function = nn.CrossEntropyLoss(ignore_index=-1)
    steps = max(1, len(x) // BATCH)
    bar = tqdm(total=epochs * steps, desc=desc, disable=not progress, leave=False)
    for epoch in range(epochs):
        network.train()
        order = torch.from_numpy(rng.permutation(len(x)))
        for step in range(steps):
            batch = order[step * BATCH : (step + 1) * BATCH]
            logits = network(x[batch])
            loss = sum(loss_function(logits[name], y[name][batch]) for name in HEADS) / len(HEADS)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            bar.update()
        bar.set_postfix(epoch=epoch + 1, loss=f"{loss.item():.3f}")
    bar.close()
    return Classifier(network, normaliser, np.asarray(joint_classes))


def random_split(count: int, test_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(train, test) window indices, test a random ``test_fraction`` of them (the paper's protocol)."""
    order = np.random.default_rng(seed).permutation(count)
    test = max(1, int(round(count * test_fraction)))
    return np.sort(order[test:]), np.sort(order[:test])


def participant_folds(owners: np.ndarray, folds: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Grouped k-fold: per fold (train, test) window indices; no participant on both sides."""
    participants = np.unique(owners)
    if not 2 <= folds <= len(participants):
        raise ValueError(f"{folds} folds need between 2 and {len(participants)} participants' worth of data")
    dealt = np.random.default_rng(seed).permutation(participants)
    result = []
    for fold in range(folds):
        held = np.isin(owners, dealt[fold::folds])
        result.append((np.flatnonzero(~held), np.flatnonzero(held)))
    return result
