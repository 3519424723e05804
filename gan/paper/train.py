"""Training: the conditional GAN on Hoppe windows, with checkpoints and resume.

Losses: binary cross-entropy on logits, one-sided label smoothing (real target 0.9), and
spectral norm in the discriminator (both common GAN stabilisers). Adam 1e-4, beta1 0.5,
batch 64, as the paper. Deterministic for a seed: torch and numpy are seeded, torch runs
deterministic algorithms, and resuming restores every RNG state.

The blink path is gan.common.blinks' renewal model, fitted here and stored in the metadata.

Files in ``out``: ``CONDITION.safetensors`` + ``.json`` (the generator and its metadata: what
sampling loads) and ``CONDITION.state.safetensors`` + ``.json`` (discriminator, optimisers, RNG
states: what resume loads), both written every ``checkpoint_every`` epochs and at the end.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from gazeexport.core.errors import InputError

from ..common import blinks
from ..common.checkpoint import git_revision, load_checkpoint, save_checkpoint
from ..data.labels import LABEL_SCHEME, Conditioning
from ..data.stats import per_bin_stats
from ..data.windows import DataSummary, Recording, class_windows, labels_for, load_recordings, make_windows
from . import models
from .normaliser import Normaliser


@dataclass
class TrainConfig:
    condition: str = "joint"  # what the model is conditioned on (gan.data.labels.Conditioning): joint or O ... N
    epochs: int = 30
    seed: int = 0
    batch: int = 64
    learning_rate: float = 1e-4
    beta1: float = 0.5
    length: int = 300
    stride: int = 60
    strict: bool = False
    real_label: float = 0.9
    spectral_norm: bool = True
    mode_seeking: float = 1.0  # weight of the mode-seeking term (0: the paper's loss alone)
    checkpoint_every: int = 5


def _tensors(module: torch.nn.Module, prefix: str) -> dict[str, np.ndarray]:
    return {f"{prefix}{k}": v.detach().cpu().numpy() for k, v in module.state_dict().items()}


def _optimizer_tensors(optimizer: torch.optim.Optimizer, prefix: str) -> dict[str, np.ndarray]:
    result = {}
    for index, state in optimizer.state_dict()["state"].items():
        for key, value in state.items():
            result[f"{prefix}{index}.{key}"] = torch.as_tensor(value).cpu().numpy()
    return result


def _load_optimizer(optimizer: torch.optim.Optimizer, tensors: dict[str, np.ndarray], prefix: str) -> None:
    state = optimizer.state_dict()
    for name, value in tensors.items():
        if name.startswith(prefix):
            index, key = name[len(prefix) :].split(".")
            state["state"].setdefault(int(index), {})[key] = torch.from_numpy(value.copy())
    optimizer.load_state_dict(state)


@dataclass
class _TrainingData:
    """The recordings' windows for training: ``raw`` (W, T, 4) as make_windows gives them with their (W, 5)
    ``bins``, ``windows`` (W, 4, T) normalised for the networks, their ``labels`` under the conditioning, and
    what the metadata records (the recordings, the load summary, the normaliser)."""

    recordings: list[Recording]
    summary: DataSummary
    raw: np.ndarray
    bins: np.ndarray
    normaliser: Normaliser
    windows: torch.Tensor
    labels: torch.Tensor


@dataclass
class _Networks:
    """The generator, the discriminator and their Adam optimisers."""

    generator: models.Generator
    discriminator: models.Discriminator
    optimizer_g: torch.optim.Optimizer
    optimizer_d: torch.optim.Optimizer

    @classmethod
    def build(cls, conditioning: Conditioning, config: TrainConfig) -> _Networks:
        """Fresh networks (initialised from torch's RNG: the generator's first) and optimisers."""
        generator = models.Generator(conditioning, config.length)
        discriminator = models.Discriminator(conditioning, config.length, config.spectral_norm)
        adam = dict(lr=config.learning_rate, betas=(config.beta1, 0.999))
        return cls(
            generator,
            discriminator,
            torch.optim.Adam(generator.parameters(), **adam),
            torch.optim.Adam(discriminator.parameters(), **adam),
        )


def train(data: Path, config: TrainConfig, out: Path, progress: bool = True, log=print) -> Path:
    """Train (or resume) one model; returns the generator checkpoint's stem."""
    conditioning = Conditioning.parse(config.condition)
    if config.epochs < 1:
        raise InputError(f"epochs must be at least 1, not {config.epochs}")
    out = Path(out)
    torch.manual_seed(config.seed)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(config.seed)
    training = _training_data(data, config, conditioning, log)
    out.mkdir(parents=True, exist_ok=True)
    log(
        f"{len(training.raw)} windows of {config.length} frames (stride {config.stride}, "
        f"{'strict' if config.strict else 'blink-aware'} filter)"
    )
    networks = _Networks.build(conditioning, config)
    stem, state_stem = out / config.condition, out / f"{config.condition}.state"
    start_epoch = _resume(state_stem, config, networks, rng, log)
    steps = max(1, len(training.windows) // config.batch)  # whole batches; one partial batch for tiny data sets
    meta = _metadata(config, conditioning, training)
    for epoch in range(start_epoch, config.epochs):
        loss_d, loss_g = _epoch(networks, training, config, rng, steps, epoch, progress)
        done = epoch + 1
        if done % config.checkpoint_every == 0 or done == config.epochs:
            _save(stem, state_stem, networks, {**meta, "epochs_done": done}, config, rng)
            log(f"epoch {done}: loss D {loss_d.item():.3f}, G {loss_g.item():.3f}; saved {stem}.safetensors")
    if start_epoch >= config.epochs:  # a finished run: refresh its metadata with this code's
        save_checkpoint(stem, _tensors(networks.generator, ""), {**meta, "epochs_done": start_epoch})
        log(f"{config.condition} was already trained for {start_epoch} epochs; rewrote {stem}.json")
    return stem


def _training_data(data: Path, config: TrainConfig, conditioning: Conditioning, log) -> _TrainingData:
    """The data set's windows of ``config.length`` frames every ``config.stride`` (its load summary logged),
    normalised and labelled for ``conditioning``."""
    recordings, summary = load_recordings(data)
    for line in summary.lines():
        log(line)
    raw, bins, owners = make_windows(recordings, config.length, config.stride, config.strict)
    summary.windows = len(raw)
    normaliser = Normaliser.fit(raw)
    windows = torch.from_numpy(normaliser.encode(raw)).permute(0, 2, 1).contiguous()
    labels = torch.from_numpy(labels_for(bins, conditioning))
    return _TrainingData(recordings, summary, raw, bins, normaliser, windows, labels)


def _resume(state_stem: Path, config: TrainConfig, networks: _Networks, rng: np.random.Generator, log) -> int:
    """The epochs already done: 0 without a state checkpoint at ``state_stem``; else its networks, optimisers
    and RNG states (torch's and ``rng``'s) restored, InputError when it was trained with another
    configuration (any field but ``epochs``)."""
    if not state_stem.with_name(f"{state_stem.name}.json").exists():
        return 0
    state, state_meta = load_checkpoint(state_stem)
    if state_meta["config"] != asdict(config) | {"epochs": state_meta["config"]["epochs"]}:
        raise InputError(f"{state_stem} was trained with another configuration; use another --out")
    networks.generator.load_state_dict(
        {k[2:]: torch.from_numpy(v.copy()) for k, v in state.items() if k.startswith("g.")}
    )
    networks.discriminator.load_state_dict(
        {k[2:]: torch.from_numpy(v.copy()) for k, v in state.items() if k.startswith("d.")}
    )
    _load_optimizer(networks.optimizer_g, state, "og.")
    _load_optimizer(networks.optimizer_d, state, "od.")
    torch.set_rng_state(torch.from_numpy(state["rng.torch"].copy()))
    rng.bit_generator.state = state_meta["numpy_rng"]
    start_epoch = state_meta["epochs_done"]
    log(f"resuming {config.condition} after epoch {start_epoch}")
    return start_epoch


def _metadata(config: TrainConfig, conditioning: Conditioning, training: _TrainingData) -> dict:
    """The generator checkpoint's metadata (what sampling loads beside the tensors), less ``epochs_done``."""
    summary, raw, bins = training.summary, training.raw, training.bins
    return {
        "architecture": {
            "model": "durupinar-cgan-1d",
            "condition": config.condition,
            "classes": conditioning.classes,
            "length": config.length,
            "latent": models.LATENT,
            "embedding": models.EMBEDDING,
            "kernel": models.KERNEL,
            "channels": ["x", "y", "pupil", "blink"],
        },
        "normaliser": training.normaliser.to_json(),
        "labels": LABEL_SCHEME,
        "data": {
            "used": summary.used,
            "skipped": {str(k): v for k, v in summary.skipped.items()},
            "windows": summary.windows,
            "per_bin": per_bin_stats(raw, bins),
            "class_windows": class_windows(bins),
        },
        "blinks": blinks.fit(training.recordings, raw, bins, conditioning),
        "config": asdict(config),
        "git_revision": git_revision(),
    }


def _epoch(
    networks: _Networks,
    training: _TrainingData,
    config: TrainConfig,
    rng: np.random.Generator,
    steps: int,
    epoch: int,
    progress: bool,
) -> tuple[torch.Tensor, torch.Tensor]:
    """One pass over the windows in ``rng``'s order, ``steps`` batches of ``config.batch``; the last batch's
    (discriminator loss, generator loss)."""
    networks.generator.train()
    networks.discriminator.train()
    order = torch.from_numpy(rng.permutation(len(training.windows)))
    bar = tqdm(
        range(steps),
        desc=f"{config.condition} epoch {epoch + 1}/{config.epochs}",
        disable=not progress,
        leave=False,
    )
    for step in bar:
        batch = order[step * config.batch : (step + 1) * config.batch]
        loss_d, loss_g = _step(networks, training.windows[batch], training.labels[batch], config)
        bar.set_postfix(d=f"{loss_d.item():.3f}", g=f"{loss_g.item():.3f}")
    return loss_d, loss_g


def _step(
    networks: _Networks, real: torch.Tensor, label: torch.Tensor, config: TrainConfig
) -> tuple[torch.Tensor, torch.Tensor]:
    """One optimiser step of the discriminator, then of the generator, on one batch; (loss D, loss G)."""
    generator, discriminator = networks.generator, networks.discriminator
    bce = torch.nn.BCEWithLogitsLoss()
    count = len(real)
    noise = torch.randn(count, models.LATENT)
    fake = generator(noise, label)
    loss_d = bce(discriminator(real, label), torch.full((count,), config.real_label)) + bce(
        discriminator(fake.detach(), label), torch.zeros(count)
    )
    networks.optimizer_d.zero_grad()
    loss_d.backward()
    networks.optimizer_d.step()
    loss_g = bce(discriminator(fake, label), torch.ones(count))
    if config.mode_seeking:  # Mao et al. 2019: two noises for one label must give different windows
        other = torch.randn(count, models.LATENT)
        ratio = (fake - generator(other, label)).abs().mean() / (noise - other).abs().mean()
        loss_g = loss_g + config.mode_seeking / (ratio + 1e-5)
    networks.optimizer_g.zero_grad()
    loss_g.backward()
    networks.optimizer_g.step()
    return loss_d, loss_g


def _save(stem: Path, state_stem: Path, networks: _Networks, meta: dict, config: TrainConfig, rng) -> None:
    """Write the generator checkpoint (``meta`` its metadata) and the state checkpoint resume reads: both
    networks, both optimisers, torch's and ``rng``'s states, the configuration and ``meta["epochs_done"]``."""
    save_checkpoint(stem, _tensors(networks.generator, ""), meta)
    state = {
        **_tensors(networks.generator, "g."),
        **_tensors(networks.discriminator, "d."),
        **_optimizer_tensors(networks.optimizer_g, "og."),
        **_optimizer_tensors(networks.optimizer_d, "od."),
        "rng.torch": torch.get_rng_state().numpy(),
    }
    state_meta = {"config": asdict(config), "epochs_done": meta["epochs_done"], "numpy_rng": rng.bit_generator.state}
    save_checkpoint(state_stem, state, state_meta)
