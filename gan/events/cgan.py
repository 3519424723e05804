"""The event-level conditional GAN (torch): sequences of fixation events, conditioned on personality.

Events (gan.events.scanpath): per fixation, duration and landing point, as the 3 channels of
gan.events.fits.EventScale.

- Generator: noise (``LATENT``), the label embedding (gan.common.embedding.LabelEmbedding: the joint model
  sums one embedding per trait, so the 243 codes compose from the bins the data shows) and the
  event before the sequence (its context) -> two dense layers of ``HIDDEN`` (LeakyReLU 0.2) ->
  ``LENGTH`` events; x and y through tanh. Chaining
  sequences, each with the previous one's last event as context, gives scanpaths of any length.
- Discriminator: the context, the events, their differences (saccade vectors and duration
  changes) and its own label embedding -> two dense layers of ``HIDDEN`` -> a logit.
  Binary cross-entropy, Adam, betas (0.5, 0.9). (Spectral norm with a hinge loss, and a
  projection term for the label, trained worse here: after 4000 steps the y mean of the
  generated landings was off by 0.3 and fixation durations ran at the 4 s cap.)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ..common.checkpoint import save_checkpoint
from ..common.embedding import LabelEmbedding
from ..data.labels import Conditioning
from .training_data import checkpoint_meta, training_set

LATENT = 32
HIDDEN = 256
LENGTH = 16
FEATURES = 3  # log duration, x, y


class EventGenerator(nn.Module):
    def __init__(self, conditioning: Conditioning):
        super().__init__()
        self.embedding = LabelEmbedding(conditioning)
        width = LATENT + self.embedding.tables[0].embedding_dim + FEATURES
        self.hidden1, self.hidden2 = nn.Linear(width, HIDDEN), nn.Linear(HIDDEN, HIDDEN)
        self.out = nn.Linear(HIDDEN, LENGTH * FEATURES)

    def forward(self, noise: torch.Tensor, labels: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """(B, LENGTH, 3) model channels after the (B, 3) context event."""
        h = torch.cat([noise, self.embedding(labels), context], dim=1)
        h = nn.functional.leaky_relu(self.hidden1(h), 0.2)
        h = nn.functional.leaky_relu(self.hidden2(h), 0.2)
        raw = self.out(h).view(-1, LENGTH, FEATURES)
        return torch.cat([raw[..., :1], torch.tanh(raw[..., 1:3])], dim=-1)


class EventDiscriminator(nn.Module):
    def __init__(self, conditioning: Conditioning):
        super().__init__()
        self.embedding = LabelEmbedding(conditioning)
        width = FEATURES + 2 * LENGTH * FEATURES + self.embedding.tables[0].embedding_dim
        self.hidden1, self.hidden2, self.out = nn.Linear(width, HIDDEN), nn.Linear(HIDDEN, HIDDEN), nn.Linear(HIDDEN, 1)

    def forward(self, events: torch.Tensor, labels: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        steps = torch.diff(torch.cat([context[:, None], events], dim=1), dim=1)
        h = torch.cat([context, events.flatten(1), steps.flatten(1), self.embedding(labels)], dim=1)
        h = nn.functional.leaky_relu(self.hidden1(h), 0.2)
        h = nn.functional.leaky_relu(self.hidden2(h), 0.2)
        return self.out(h)[:, 0]


@dataclass
class EventTrainConfig:
    condition: str = "joint"  # what the model is conditioned on (gan.data.labels.Conditioning): joint or O ... N
    steps: int = 12000
    seed: int = 0
    batch: int = 128
    learning_rate: float = 1e-4
    stride: int = 2  # events between the starts of consecutive training sequences


def train_events(data: Path, config: EventTrainConfig, out: Path, progress: bool = True, log=print) -> Path:
    """Train one event model; writes out/CONDITION.safetensors + .json and returns the stem."""
    conditioning = Conditioning.parse(config.condition)
    prepared, scale, encoded, labels = training_set(data, conditioning, config.steps, LENGTH + 1, config.stride, log)
    encoded, labels = torch.from_numpy(encoded), torch.from_numpy(labels)
    torch.manual_seed(config.seed)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(config.seed)
    log(f"{len(encoded)} sequences of {LENGTH} fixation events (+1 context) from {len(prepared.segments)} segments")
    generator, discriminator = EventGenerator(conditioning), EventDiscriminator(conditioning)
    adam = dict(lr=config.learning_rate, betas=(0.5, 0.9))
    optimizer_g = torch.optim.Adam(generator.parameters(), **adam)
    optimizer_d = torch.optim.Adam(discriminator.parameters(), **adam)
    bce, ones = nn.BCEWithLogitsLoss(), torch.ones(config.batch)
    bar = tqdm(range(config.steps), desc=f"events {config.condition}", disable=not progress, leave=False)
    for step in bar:
        batch = torch.from_numpy(rng.integers(len(encoded), size=config.batch))
        context, real, label = encoded[batch, 0], encoded[batch, 1:], labels[batch]
        fake = generator(torch.randn(config.batch, LATENT), label, context)
        loss_d = bce(discriminator(real, label, context), ones) + bce(
            discriminator(fake.detach(), label, context), ones * 0
        )
        optimizer_d.zero_grad()
        loss_d.backward()
        optimizer_d.step()
        loss_g = bce(discriminator(fake, label, context), ones)
        optimizer_g.zero_grad()
        loss_g.backward()
        optimizer_g.step()
        if step % 50 == 0:
            bar.set_postfix(d=f"{loss_d.item():.3f}", g=f"{loss_g.item():.3f}")
    architecture = {
        "model": "event-cgan",
        "condition": config.condition,
        "latent": LATENT,
        "hidden": HIDDEN,
        "length": LENGTH,
        "channels": ["log_duration", "x", "y"],
    }
    meta = checkpoint_meta(prepared, architecture, scale, conditioning, asdict(config))
    Path(out).mkdir(parents=True, exist_ok=True)
    stem = Path(out) / config.condition
    tensors = {k: v.detach().numpy() for k, v in generator.state_dict().items()}
    save_checkpoint(stem, tensors, meta)
    log(f"steps {config.steps}: loss D {loss_d.item():.3f}, G {loss_g.item():.3f}; saved {stem}.safetensors")
    return stem
