"""The non-adversarial event model (torch): an autoregressive mixture density network over fixation events.

Same events and channels as gan.events.cgan (gan.events.fits.EventScale). Each event is drawn given the
``ORDER`` (4) before it and the personality: those events' channels and the label embedding
(gan.common.embedding.LabelEmbedding, summed per trait for the joint model, so unseen codes compose) -> two
dense layers of ``HIDDEN`` (LeakyReLU 0.2; dropout ``DROPOUT`` between them while training) -> a
mixture of ``COMPONENTS`` Gaussians with diagonal covariance over the 3 channels (weights, means, log
standard deviations). Trained by maximum likelihood (Bishop 1994), AdamW 1e-3 with weight decay
``WEIGHT_DECAY``, so it needs no discriminator and cannot collapse onto a few modes the way a GAN can.

Early stopping: the well-tracked spans hold about 8,000 events from about 30 people, and the label of
a joint code is close to naming a person, so a network soon learns those people's scanpaths rather than
personality (256 units without dropout or weight decay, on 6 held-out participants: 1.58 nats per event
after 250 steps, 2.15 after 1,000, 6.6 after 3,000, while the training events' likelihood kept rising).
The small, regularised network carries more over to new people: on the held-out participants of the
shipped models it reaches 1.38 nats per event for the joint model and 1.16-1.34 for the trait models,
where 256 units without regularisation reached 1.68 and 1.37-1.38. So ``HELD_OUT`` of
the participants (at least one; none when there are fewer than two) are held out, their events'
likelihood is measured every ``CHECK_EVERY`` steps, the weights of the best check are kept, and training
ends ``PATIENCE`` checks after the best one.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import msgspec
import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from ..common.checkpoint import save_checkpoint
from ..common.embedding import LabelEmbedding
from ..data.labels import Conditioning
from ..data.windows import labels_for
from . import calibration
from .fits import EventMDNArchitecture, EventModelFit
from .sampling import MIN_LOG_STD, NumpyEventMDN
from .training_data import checkpoint_meta, training_set

HIDDEN = 64
DROPOUT = 0.2
WEIGHT_DECAY = 0.01
COMPONENTS = 10
ORDER = 4  # events of context
FEATURES = 3  # log duration, x, y
HELD_OUT = 0.15  # share of the participants whose events choose the training step
CHECK_EVERY = 50
PATIENCE = 40


class EventMDN(nn.Module):
    def __init__(self, conditioning: Conditioning):
        super().__init__()
        self.embedding = LabelEmbedding(conditioning)
        width = ORDER * FEATURES + self.embedding.tables[0].embedding_dim
        self.hidden1, self.hidden2 = nn.Linear(width, HIDDEN), nn.Linear(HIDDEN, HIDDEN)
        self.out = nn.Linear(HIDDEN, COMPONENTS * (1 + 2 * FEATURES))
        self.dropout = nn.Dropout(DROPOUT)

    def forward(self, context: torch.Tensor, labels: torch.Tensor):
        """Mixture logits (B, K), means (B, K, 3) and log standard deviations (B, K, 3) of the next event."""
        h = torch.cat([context.flatten(1), self.embedding(labels)], dim=1)
        h = self.dropout(nn.functional.leaky_relu(self.hidden1(h), 0.2))
        h = nn.functional.leaky_relu(self.hidden2(h), 0.2)
        out = self.out(h)
        logits = out[:, :COMPONENTS]
        means, log_std = out[:, COMPONENTS:].view(-1, COMPONENTS, 2 * FEATURES).split(FEATURES, dim=-1)
        return logits, means, log_std.clamp(min=MIN_LOG_STD)


def negative_log_likelihood(model: EventMDN, context, labels, target) -> torch.Tensor:
    """Mean negative log-likelihood (nats per event) of (B, 3) targets."""
    logits, means, log_std = model(context, labels)
    z = (target[:, None] - means) / log_std.exp()
    per_component = -0.5 * (z**2).sum(-1) - log_std.sum(-1) - 0.5 * FEATURES * np.log(2 * np.pi)
    return -torch.logsumexp(torch.log_softmax(logits, dim=1) + per_component, dim=1).mean()


@dataclass
class _Best:
    """The best held-out check so far: its negative log-likelihood, step and a copy of the weights."""

    nll: float = float("inf")
    step: int = 0
    weights: dict | None = None

    def offer(self, nll: float, step: int, model: nn.Module) -> None:
        if nll < self.nll:
            self.nll, self.step = nll, step
            self.weights = {k: v.detach().clone() for k, v in model.state_dict().items()}


def _held_out_split(owners: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the training events and of the held-out participants' events (module docstring)."""
    participants = rng.permutation(np.unique(owners))
    if len(participants) < 2:
        return np.arange(len(owners)), np.zeros(0, int)
    held = np.isin(owners, participants[: max(1, int(round(HELD_OUT * len(participants))))])
    return np.flatnonzero(~held), np.flatnonzero(held)


def _nll(model: EventMDN, encoded: torch.Tensor, labels: torch.Tensor, rows: np.ndarray) -> float:
    """Mean negative log-likelihood (nats per event) of the events at ``rows``."""
    index = torch.from_numpy(rows)
    model.eval()
    with torch.no_grad():
        value = negative_log_likelihood(model, encoded[index, :ORDER], labels[index], encoded[index, ORDER]).item()
    model.train()
    return value


@dataclass
class MDNTrainConfig:
    condition: str = "joint"  # what the model is conditioned on (gan.data.labels.Conditioning): joint or O ... N
    steps: int = 20000
    seed: int = 0
    batch: int = 256
    learning_rate: float = 1e-3


def _calibrate(meta: dict, tensors: dict[str, np.ndarray], prepared, conditioning: Conditioning, log) -> None:
    """Writes into ``meta`` (the checkpoint's metadata, JSON) the duration level offset, the landing temperature,
    the landing level offset and the blink-coupling probability (gan.events.calibration), each calibrated on
    the samples of the network of ``tensors`` read as sampling reads a checkpoint: the metadata decoded
    (gan.events.fits), with the calibrations before it. ``prepared``: the training data
    (gan.events.training_data.Prepared)."""
    fit = msgspec.convert(meta, EventModelFit)
    architecture = meta["architecture"]

    def network(**calibrated) -> NumpyEventMDN:
        return NumpyEventMDN(tensors, msgspec.convert({**architecture, **calibrated}, EventMDNArchitecture))

    segment_labels = labels_for(np.array([segment.bins for segment in prepared.segments]), conditioning)
    fixation_s = np.array([calibration.mean_fixation_s(segment.frames) for segment in prepared.segments])
    durations = calibration.calibrate_durations(
        lambda offset: network(duration_level_offset=offset), fit, segment_labels, fixation_s
    )
    architecture["duration_level_offset"] = durations
    log(f"duration level offset: intercept {durations[0]}, the segments' mean fixation {np.nanmean(fixation_s):.3f} s")
    target = calibration.frame_spread([segment.frames for segment in prepared.segments])
    temperature = calibration.calibrate(
        lambda temperature: network(landing_temperature=temperature), fit, segment_labels, target
    )
    architecture["landing_temperature"] = temperature
    log(f"landing temperature x, y {temperature}: the segments' 5 s spread x, y {target.round(4).tolist()}")
    segment_events = [segment.events() for segment in prepared.segments]
    levels = calibration.calibrate_levels(network(), fit.scale, segment_labels, segment_events)
    architecture["landing_level_offset"] = levels
    largest = np.abs(np.array(levels)[1:]).max(axis=0)
    log(f"landing level offset: intercept x, y {levels[0]}, largest trait-bin term {largest.round(4).tolist()}")
    coupling = meta["motion"]["blink_coupling"]
    chosen = segment_labels[np.linspace(0, len(segment_labels) - 1, calibration.COUPLING_TRACKS).astype(int)]
    coupling["probability"] = calibration.calibrate_coupling(network(), fit, chosen, coupling["shift_fraction"])
    log(f"blink coupling {coupling['probability']}: {coupling['shift_fraction']:.0%} of blinks shift the gaze")


def train_mdn(data: Path, config: MDNTrainConfig, out: Path, progress: bool = True, log=print) -> Path:
    """Train one event MDN; writes out/CONDITION.safetensors + .json and returns the stem."""
    conditioning = Conditioning.parse(config.condition)
    prepared, scale, encoded, labels = training_set(data, conditioning, config.steps, ORDER + 1, 1, log)
    encoded, labels = torch.from_numpy(encoded), torch.from_numpy(labels)
    torch.manual_seed(config.seed)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(config.seed)
    log(f"{len(encoded)} events with {ORDER} events of context from {len(prepared.segments)} segments")
    train_rows, held_rows = _held_out_split(prepared.owners, rng)
    model = EventMDN(conditioning)
    optimizer = torch.optim.AdamW(model.parameters(), lr=config.learning_rate, weight_decay=WEIGHT_DECAY)
    best = _Best()
    bar = tqdm(range(config.steps), desc=f"event MDN {config.condition}", disable=not progress, leave=False)
    for step in bar:
        batch = torch.from_numpy(rng.choice(train_rows, size=config.batch))
        loss = negative_log_likelihood(model, encoded[batch, :ORDER], labels[batch], encoded[batch, ORDER])
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        if step % 50 == 0:
            bar.set_postfix(nll=f"{loss.item():.3f}")
        if len(held_rows) and ((step + 1) % CHECK_EVERY == 0 or step + 1 == config.steps):
            best.offer(_nll(model, encoded, labels, held_rows), step + 1, model)
            if step + 1 - best.step >= PATIENCE * CHECK_EVERY:
                break
    if best.weights is not None:
        model.load_state_dict(best.weights)
        log(f"kept the weights of step {best.step}: {best.nll:.3f} nats per event on held-out participants")
    full = _nll(model, encoded, labels, np.arange(len(encoded)))
    architecture = {
        "model": "event-mdn",
        "condition": config.condition,
        "hidden": HIDDEN,
        "components": COMPONENTS,
        "order": ORDER,
        "channels": ["log_duration", "x", "y"],
    }
    tensors = {k: v.detach().numpy() for k, v in model.state_dict().items()}
    meta = checkpoint_meta(prepared, architecture, scale, conditioning, asdict(config))
    _calibrate(meta, tensors, prepared, conditioning, log)
    meta["training_nll"] = round(full, 5)
    if best.weights is not None:
        held = len(np.unique(prepared.owners[held_rows]))
        meta["held_out"] = {"nll": round(best.nll, 5), "step": best.step, "participants": held}
    Path(out).mkdir(parents=True, exist_ok=True)
    stem = Path(out) / config.condition
    save_checkpoint(stem, tensors, meta)
    log(f"steps {step + 1}: negative log-likelihood {full:.3f} nats per event; saved {stem}.safetensors")
    return stem
