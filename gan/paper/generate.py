"""Generation with numpy only: the trained generator's forward pass, and seamless tracks of any length.

The numpy forward pass reproduces ``gan.paper.models.Generator`` in evaluation mode (batch norm with
its running statistics) from the checkpoint's tensors; tests hold it equal to torch's.

Long tracks: windows of T frames are generated with the paper's latent continuity (each
window's noise begins with the second half of the previous window's), their first and last
``MARGIN`` frames (1.5 s, where the generator jitters most) are dropped, and consecutive
windows overlap by ``OVERLAP`` frames. At each
seam, ``CANDIDATES`` next windows are drawn and the one and cut frame inside the overlap where
its trajectory (x, y, pupil, jitter averaged out over ``MATCH`` frames) comes closest to the
track's, and its shifted frame to the old window's own frame there (so the jitter's phase
matches too), are kept; the new window is then inertialized: shifted by the remaining difference
there, the shift fading out over ``SETTLE`` frames (0.5 s). Nothing is blurred: every frame keeps its own motion.

``PaperArchitecture`` is the generator's architecture as its checkpoint records it, typed (gan.checkpoint_schema
checks it); ``NumpyGenerator`` reads it.
"""

from __future__ import annotations

from typing import Annotated, ClassVar

import numpy as np
from msgspec import Meta

from ..common.embedding_numpy import embed_labels
from ..common.schema import Architecture, size

MARGIN = 90
OVERLAP = 60
CANDIDATES = 4
SETTLE = 30
MATCH = 9
PHASE_WEIGHT = 1.0
BATCH = 64


class PaperArchitecture(Architecture, frozen=True, tag_field="model", tag="durupinar-cgan-1d"):
    family: ClassVar[str] = "paper cGAN"
    latent: Annotated[int, Meta(ge=2, le=4096)]  # noise dimensions; the latent continuity passes on half
    length: Annotated[int, Meta(multiple_of=4, gt=2 * MARGIN + OVERLAP, le=4096)]  # frames; seams need the overlap
    embedding: size(4096)
    kernel: size(63)


def _conv(x: np.ndarray, weight: np.ndarray, bias: np.ndarray, padding: int) -> np.ndarray:
    """torch.nn.functional.conv1d (stride 1) for (B, Cin, L) input and (Cout, Cin, K) weight."""
    batch, channels, _ = x.shape
    kernel = weight.shape[2]
    padded = np.pad(x, ((0, 0), (0, 0), (padding, padding)))
    windows = np.lib.stride_tricks.sliding_window_view(padded, kernel, axis=2)  # (B, Cin, Lout, K)
    columns = windows.transpose(0, 2, 1, 3).reshape(batch * windows.shape[2], channels * kernel)
    return (columns @ weight.reshape(weight.shape[0], -1).T).reshape(batch, windows.shape[2], -1).transpose(
        0, 2, 1
    ) + bias[None, :, None]


def _batch_norm(x: np.ndarray, tensors: dict, name: str) -> np.ndarray:
    scale = tensors[f"{name}.weight"] / np.sqrt(tensors[f"{name}.running_var"] + 1e-5)
    return (x - tensors[f"{name}.running_mean"][None, :, None]) * scale[None, :, None] + tensors[f"{name}.bias"][
        None, :, None
    ]


class NumpyGenerator:
    """The generator of a checkpoint: __call__(noise (B, 100), labels (B,)) -> (B, 4, T) in [-1, 1]."""

    def __init__(self, tensors: dict[str, np.ndarray], architecture: PaperArchitecture):
        self.t = {k: v.astype(np.float32) for k, v in tensors.items()}
        self.length = architecture.length
        self.latent = architecture.latent
        self.traits = architecture.conditioning.traits

    def __call__(self, noise: np.ndarray, labels: np.ndarray) -> np.ndarray:
        t, quarter = self.t, self.length // 4
        dense = lambda name, v: v @ t[f"{name}.weight"].T + t[f"{name}.bias"]  # noqa: E731
        label = np.repeat(dense("label_dense", embed_labels(self.t, self.traits, labels))[:, :, None], quarter, axis=2)
        hidden = dense("noise_dense", noise.astype(np.float32))
        hidden = np.where(hidden > 0, hidden, 0.2 * hidden).reshape(-1, 4, quarter)
        h = np.concatenate([hidden, label], axis=1)
        # a stride-1 transposed convolution is a convolution with the kernel flipped and its channels swapped
        flipped = np.ascontiguousarray(t["deconv1.weight"].transpose(1, 0, 2)[:, :, ::-1])
        h = np.maximum(_batch_norm(_conv(h, flipped, t["deconv1.bias"], 7), t, "norm1"), 0)
        h = np.maximum(
            _batch_norm(_conv(np.repeat(h, 2, axis=2), t["conv2.weight"], t["conv2.bias"], 7), t, "norm2"), 0
        )
        return np.tanh(_conv(np.repeat(h, 2, axis=2), t["conv3.weight"], t["conv3.bias"], 7))

    def windows(self, noise: np.ndarray, labels: np.ndarray) -> np.ndarray:
        """(W, T, 4) channels for (W, latent) noise, in batches."""
        parts = [self(noise[i : i + BATCH], labels[i : i + BATCH]) for i in range(0, len(noise), BATCH)]
        return np.concatenate(parts).transpose(0, 2, 1)


def _inertialize(part: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """Shift the new window's x, y, pupil by ``offset`` at its first frame, fading out over
    ``SETTLE`` frames (smoothstep): its own motion (saccades, jitter) is kept intact."""
    fade = 1.0 - np.clip(np.arange(len(part)) / SETTLE, 0.0, 1.0)
    fade = fade * fade * (3.0 - 2.0 * fade)
    shifted = part.copy()
    shifted[:, :3] += fade[:, None] * offset[None, :]
    return shifted


def _smooth(frames: np.ndarray) -> np.ndarray:
    """Moving mean over ``MATCH`` frames along axis -2 (edges repeated): the trajectory without jitter."""
    pad = [(0, 0)] * (frames.ndim - 2) + [(MATCH // 2, MATCH // 2), (0, 0)]
    padded = np.pad(frames, pad, mode="edge")
    return np.lib.stride_tricks.sliding_window_view(padded, MATCH, axis=-2).mean(axis=-1)


def generate_channels(generator: NumpyGenerator, label: int, frames: int, seed: int) -> tuple[np.ndarray, list[int]]:
    """(frames, 4) model channels of one seamless track for one class label, and the frame index of each seam."""
    rng = np.random.default_rng(seed)
    length, half = generator.length, generator.latent // 2
    usable = length - 2 * MARGIN
    hop = usable - OVERLAP
    seams = max(0, int(np.ceil((frames - usable) / hop)))
    first_noise = rng.standard_normal((1, generator.latent))
    fresh = rng.standard_normal((seams, CANDIDATES, generator.latent - half))
    labels = np.full(CANDIDATES, label)
    first = generator.windows(first_noise, labels[:1])[0, MARGIN : length - MARGIN]
    track, cuts, kept, before_last = [first], [], first_noise[0], 0  # before_last: frames ahead of track[-1]
    for seam in range(seams):
        noise = np.concatenate(
            [np.broadcast_to(kept[generator.latent - half :], (CANDIDATES, half)), fresh[seam]], axis=1
        )
        candidates = generator.windows(noise, labels)[:, MARGIN : length - MARGIN]
        tail, heads = track[-1][-OVERLAP:, :3], candidates[:, :OVERLAP, :3]
        gaps = _smooth(tail)[None] - _smooth(heads)
        phase = np.linalg.norm(heads + gaps - tail[None], axis=-1)  # the shifted frame against the old one's own
        cost = (np.linalg.norm(gaps, axis=-1) + PHASE_WEIGHT * phase)[
            :, MATCH // 2 : OVERLAP - MATCH // 2
        ]  # means see both sides
        best, cut = np.unravel_index(np.argmin(cost), cost.shape)
        cut += MATCH // 2
        offset = gaps[best, cut]
        track[-1] = track[-1][: len(track[-1]) - OVERLAP + cut]
        before_last += len(track[-1])
        cuts.append(before_last)
        track.append(_inertialize(candidates[best, cut:], offset))
        kept = noise[best]
    return np.concatenate(track)[:frames], [c for c in cuts if c < frames]
