"""Scores that compare classifier outputs and distributions: numpy only.

- ``inception_score``: exp(E_x[KL(p(y|x) || p(y))]) over the rows of a probability matrix,
  p(y) their mean (Salimans et al. 2016; the seed paper's Table 1). It lies between 1 (every
  row the same) and the number of classes (confident, and classes used equally). The paper's
  code adds 1e-16 inside the logarithms; so do we.
- ``wasserstein_1``: the 1-D earth mover's distance between two samples, in the samples'
  unit: the integral of |F(t) - G(t)| over t, F and G the empirical distribution functions.
- ``mean_curve_movement``: how far the mean over windows moves over time, per channel. Real
  windows start at arbitrary times, so theirs is flat up to sampling noise; windows that share
  one trajectory (a mode-collapse of their own) move it.
"""

from __future__ import annotations

import numpy as np

EPS = 1e-16


def inception_score(probabilities: np.ndarray) -> float:
    """Inception score of (N, K) class probabilities (rows sum to 1)."""
    p = np.asarray(probabilities, np.float64)
    marginal = p.mean(axis=0, keepdims=True)
    kl = np.sum(p * (np.log(p + EPS) - np.log(marginal + EPS)), axis=1)
    return float(np.exp(kl.mean()))


def wasserstein_1(a: np.ndarray, b: np.ndarray) -> float:
    """Wasserstein-1 distance between the empirical distributions of samples a and b (NaN if one is empty)."""
    a, b = np.sort(np.asarray(a, np.float64).ravel()), np.sort(np.asarray(b, np.float64).ravel())
    if not len(a) or not len(b):
        return float("nan")
    points = np.concatenate([a, b])
    points.sort(kind="mergesort")
    widths = np.diff(points)
    cdf_a = np.searchsorted(a, points[:-1], side="right") / len(a)
    cdf_b = np.searchsorted(b, points[:-1], side="right") / len(b)
    return float(np.sum(np.abs(cdf_a - cdf_b) * widths))


def mean_curve_movement(windows: np.ndarray) -> np.ndarray:
    """(C,) standard deviation over the T frames of the mean over the W windows of (W, T, C) windows."""
    return np.asarray(windows, np.float64).mean(axis=0).std(axis=0)


def accuracy(probabilities: np.ndarray, labels: np.ndarray) -> float:
    """Fraction of rows whose most probable class is the label."""
    return float(np.mean(np.argmax(probabilities, axis=1) == np.asarray(labels)))
