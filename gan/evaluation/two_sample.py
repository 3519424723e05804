"""Strong two-sample tests: can a classifier tell one set of 5 s windows from another?

Both tests fold by participant: every window carries a group (a real participant's id; a synthetic
window, the id of the participant whose code it was sampled for), and each group's windows of both
sides sit in exactly one of ``FOLDS`` folds, so a test fold holds people (and codes) the classifier
never saw. Per fold both sides are subsampled to the smaller one, so 0.5 is chance. Run between two
halves of the real participants the same test gives the control: what windows drawn like the real
ones score.

- ``boosted``: gradient-boosted trees (scikit-learn's HistGradientBoostingClassifier, the ``eval``
  extra) on gan.evaluation.rich_features, with permutation importance on the held-out folds (the accuracy lost
  when one feature's values are shuffled among the test windows), so every remaining gap has a name;
- ``cnn``: a small 1-D convolutional network (torch, the ``train`` extra) on the windows themselves:
  x, y, pupil, blink and the frame-to-frame differences of x, y and pupil, each
  standardised on the training side.

Accuracies are on held-out windows, pooled over the folds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import rich_features

FOLDS = 5
TREES = 200
CNN_EPOCHS = 12
CNN_BATCH = 64


@dataclass(frozen=True)
class Windows:
    """One side of a test: (W, T, 4) windows as seen (recordings through gan.data.animation_view, synthetic
    tracks as played, gan.sampling.as_played) and (W,) the group (participant) of each."""

    frames: np.ndarray
    groups: np.ndarray


@dataclass(frozen=True)
class BoostedResult:
    accuracy: float
    importance: dict[str, float]  # feature name -> mean held-out accuracy lost when it is shuffled


def fold_of(groups: np.ndarray, folds: int, rng: np.random.Generator) -> np.ndarray:
    """(N,) fold index 0..folds-1 of each row: the groups dealt to the folds in a random order."""
    unique, inverse = np.unique(groups, return_inverse=True)
    if len(unique) < folds:
        raise ValueError(f"{folds} folds need at least {folds} groups (participants), not {len(unique)}")
    return (rng.permutation(len(unique)) % folds)[inverse]


def _splits(a: Windows, b: Windows, folds: int, rng: np.random.Generator):
    """Per fold: balanced train and test index arrays of a and of b (one fold assignment for both sides'
    groups, so a participant and the synthetic windows of its code share a fold)."""
    fold = fold_of(np.concatenate([a.groups, b.groups]), folds, rng)
    a_fold, b_fold = fold[: len(a.groups)], fold[len(a.groups) :]
    for k in range(folds):
        train = _balanced(np.flatnonzero(a_fold != k), np.flatnonzero(b_fold != k), rng)
        test = _balanced(np.flatnonzero(a_fold == k), np.flatnonzero(b_fold == k), rng)
        if len(test[0]) and len(train[0]):
            yield train, test


def _balanced(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    size = min(len(a), len(b))
    return np.sort(rng.choice(a, size, replace=False)), np.sort(rng.choice(b, size, replace=False))


def boosted(
    a: Windows, b: Windows, seed: int = 0, folds: int = FOLDS, features: tuple[np.ndarray, np.ndarray] | None = None
) -> BoostedResult:
    """Held-out accuracy of boosted trees on gan.evaluation.rich_features telling a (0) from b (1), with permutation
    importance; ``features``: the two sides' feature rows when already computed."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    rng = np.random.default_rng(seed)
    fa, fb = features if features is not None else (rich_features.features(a.frames), rich_features.features(b.frames))
    correct = tested = 0
    lost = np.zeros(len(rich_features.NAMES))
    for (train_a, train_b), (test_a, test_b) in _splits(a, b, folds, rng):
        model = HistGradientBoostingClassifier(max_iter=TREES, learning_rate=0.05, max_leaf_nodes=15, random_state=seed)
        model.fit(np.concatenate([fa[train_a], fb[train_b]]), np.repeat([0, 1], [len(train_a), len(train_b)]))
        test = np.concatenate([fa[test_a], fb[test_b]])
        truth = np.repeat([0, 1], [len(test_a), len(test_b)])
        right = model.predict(test) == truth
        correct, tested = correct + int(right.sum()), tested + len(right)
        for column in range(test.shape[1]):
            shuffled = test.copy()
            shuffled[:, column] = rng.permutation(shuffled[:, column])
            lost[column] += right.sum() - int((model.predict(shuffled) == truth).sum())
    importance = dict(zip(rich_features.NAMES, (lost / max(tested, 1)).tolist()))
    return BoostedResult(correct / max(tested, 1), importance)


def boosted_scores(
    a: Windows, b: Windows, features: tuple[np.ndarray, np.ndarray], seed: int = 0, folds: int = FOLDS
) -> tuple[np.ndarray, np.ndarray]:
    """Held-out probabilities that each window is b's, for a's windows and b's: each fold's boosted trees (as
    ``boosted``'s) score the fold's windows, so every window is scored by trees that never saw its
    participant (NaN for a window no fold tests: the balanced folds leave some of the larger side out)."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    rng = np.random.default_rng(seed)
    (fa, fb), scores = features, (np.full(len(a.groups), np.nan), np.full(len(b.groups), np.nan))
    for (train_a, train_b), (test_a, test_b) in _splits(a, b, folds, rng):
        model = HistGradientBoostingClassifier(max_iter=TREES, learning_rate=0.05, max_leaf_nodes=15, random_state=seed)
        model.fit(np.concatenate([fa[train_a], fb[train_b]]), np.repeat([0, 1], [len(train_a), len(train_b)]))
        scores[0][test_a] = model.predict_proba(fa[test_a])[:, 1]
        scores[1][test_b] = model.predict_proba(fb[test_b])[:, 1]
    return scores


def cnn_channels(frames: np.ndarray) -> np.ndarray:
    """(W, 7, T) the CNN's input: x, y, pupil, blink of windows as seen and the steps of x, y, pupil
    (the first step repeated so every channel has T frames), unstandardised."""
    view = np.asarray(frames, np.float64)
    steps = np.diff(view[..., :3], axis=1, prepend=view[:, :1, :3])
    steps[:, 0] = steps[:, 1]
    return np.concatenate([view, steps], axis=-1).transpose(0, 2, 1).astype(np.float32)


def cnn(a: Windows, b: Windows, seed: int = 0, folds: int = FOLDS, epochs: int = CNN_EPOCHS) -> float:
    """Held-out accuracy of a 1-D CNN on the windows telling a (0) from b (1)."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    xa, xb = cnn_channels(a.frames), cnn_channels(b.frames)
    correct = tested = 0
    with torch.random.fork_rng():
        for (train_a, train_b), (test_a, test_b) in _splits(a, b, folds, rng):
            train = np.concatenate([xa[train_a], xb[train_b]])
            mean, std = train.mean(axis=(0, 2), keepdims=True), train.std(axis=(0, 2), keepdims=True) + 1e-6
            labels = np.repeat([0.0, 1.0], [len(train_a), len(train_b)]).astype(np.float32)
            network = _fit_cnn((train - mean) / std, labels, epochs, rng)
            test = np.concatenate([xa[test_a], xb[test_b]])
            truth = np.repeat([0, 1], [len(test_a), len(test_b)])
            with torch.no_grad():
                scores = network(torch.from_numpy((test - mean) / std)).numpy()
            correct += int(((scores > 0) == truth).sum())
            tested += len(truth)
    return correct / max(tested, 1)


def _fit_cnn(x: np.ndarray, y: np.ndarray, epochs: int, rng: np.random.Generator):
    import torch
    from torch import nn

    channels = x.shape[1]
    network = nn.Sequential(
        nn.Conv1d(channels, 32, 7, padding=3),
        nn.ReLU(),
        nn.MaxPool1d(2),
        nn.Conv1d(32, 64, 5, padding=2),
        nn.ReLU(),
        nn.MaxPool1d(2),
        nn.Conv1d(64, 64, 5, padding=2),
        nn.ReLU(),
        nn.AdaptiveMaxPool1d(1),
        nn.Flatten(),
        nn.Dropout(0.2),
        nn.Linear(64, 1),
        nn.Flatten(0),
    )
    optimizer = torch.optim.Adam(network.parameters(), lr=1e-3, weight_decay=1e-4)
    inputs, targets = torch.from_numpy(x), torch.from_numpy(y)
    network.train()
    for _ in range(epochs):
        for batch in np.array_split(rng.permutation(len(x)), max(1, len(x) // CNN_BATCH)):
            index = torch.from_numpy(batch)
            loss = nn.functional.binary_cross_entropy_with_logits(network(inputs[index]), targets[index])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    network.eval()
    return network


def halves(real: Windows, seed: int = 0) -> tuple[Windows, Windows]:
    """The real windows of two random halves of the participants: the control's two sides."""
    participants = np.random.default_rng(seed).permutation(np.unique(real.groups))
    first = np.isin(real.groups, participants[: len(participants) // 2])
    return Windows(real.frames[first], real.groups[first]), Windows(real.frames[~first], real.groups[~first])
