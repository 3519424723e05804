"""Load a trained model (numpy, no torch) and sample a track of any length.

Two kinds of checkpoint, told apart by their metadata's architecture:
- ``event-mdn`` and ``event-cgan`` (``gan/weights/events``, the default, holds the one that
  measured best): an event model (gan.events.mdn, gan.events.cgan) makes fixation events, the
  physiological renderer (gan.events.render) the frames;
- ``durupinar-cgan-1d`` (``--model paper``, ``gan/weights/paper``): the seed paper's dense
  cGAN, gaze and pupil from its generator windows stitched seamlessly (gan.paper.generate).
Blinks come from the checkpoint's blink model (gan.common.blinks) in both. Each set holds ``joint``
and one model per trait (``O`` ... ``N``). Tracks are at the data's 60 Hz; durations above
``MAX_TRACK_S`` (gazeexport.core.limits: what can be animated) are refused (memory and time grow
linearly: split longer clips). A loaded checkpoint is a ``Model``: its numpy network and its metadata decoded
by gan.checkpoint_schema, which is what sampling reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from gazeexport.core.blink import blink_runs, covered, eyelid_weights
from gazeexport.core.direction import Direction
from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.filter import filter_gaze
from gazeexport.core.gaze import angles_to_device, device_to_angles
from gazeexport.core.limits import MAX_TRACK_S
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.track import GazeTrack

from .checkpoint_schema import Checkpoint, check_model
from .common import blinks
from .common.checkpoint import load_checkpoint
from .data.labels import JOINT, Conditioning, LabelChoice, choose_label, parse_code
from .events import sampling as event_sampling
from .events.fits import EventGANArchitecture, EventMDNArchitecture
from .events.sampling import UNDIRECTED, NumpyEventGenerator, NumpyEventMDN
from .paper.generate import NumpyGenerator, PaperArchitecture, generate_channels
from .paper.normaliser import Normaliser

WEIGHTS = Path(__file__).with_name("weights")
SHIPPED_SETS = {"events": WEIGHTS / "events", "paper": WEIGHTS / "paper"}
SHIPPED = SHIPPED_SETS["events"]
EVENT_MODELS = {EventMDNArchitecture: NumpyEventMDN, EventGANArchitecture: NumpyEventGenerator}  # -> numpy class


@dataclass(frozen=True)
class Model:
    """A generator checkpoint loaded for sampling: its numpy network and its metadata, typed (``checkpoint``)
    and as read (``meta``: what sampling does not read, such as provenance and per-bin statistics)."""

    generator: NumpyGenerator | NumpyEventGenerator | NumpyEventMDN
    checkpoint: Checkpoint
    meta: dict

    @property
    def name(self) -> str:
        """Its conditioning's name: "joint" or a trait letter."""
        return self.checkpoint.architecture.condition

    @property
    def conditioning(self) -> Conditioning:
        return self.checkpoint.architecture.conditioning

    @property
    def is_event_model(self) -> bool:
        return self.checkpoint.is_event_model

    @property
    def normaliser(self) -> Normaliser | None:
        """The paper model's channel scale (None: an event model)."""
        return self.checkpoint.normaliser

    @property
    def family(self) -> str:
        """The kind of network, as a log line names it: "event MDN" (the default), "event GAN" or "paper cGAN"."""
        return self.checkpoint.architecture.family

    @property
    def tracks_are_clean(self) -> bool:
        """Whether the model's tracks are already what a viewer sees (the event model renders them so: no
        tracker spikes, its fitted drift), so an export animates them as they are; the paper model's tracks
        jitter like a tracker's and get the animation's saccade-preserving clean-up."""
        return self.is_event_model

    @property
    def class_windows(self) -> dict[int, int]:
        return self.checkpoint.class_windows


def model_path(choice: str | Path | None, default: str = "events") -> Path:
    """A shipped set's folder by name (``events``, ``paper``), or the checkpoint or folder given."""
    return SHIPPED_SETS[choice or default] if (choice or default) in SHIPPED_SETS else Path(choice)


def load_model(path: Path) -> Model:
    """A generator checkpoint (NAME, NAME.json or NAME.safetensors); InputError if unusable: its
    metadata is checked against gan.checkpoint_schema, its tensors by one forward pass on zeros
    for the first and last class (which must give finite values of the architecture's shape)."""
    tensors, meta = load_checkpoint(path)
    checkpoint = check_model(meta, f"checkpoint {shown(path)}")
    architecture = checkpoint.architecture
    labels = np.array([0, architecture.classes - 1])  # every embedding row there is: bins 0 and 2
    try:
        if isinstance(architecture, PaperArchitecture):
            generator = NumpyGenerator(tensors, architecture)
            out = generator(np.zeros((2, architecture.latent), np.float32), labels)
            if out.shape != (2, 4, architecture.length):
                raise ValueError(f"it makes windows of {out.shape[-1]} frames, not {architecture.length}")
        else:
            generator = EVENT_MODELS[type(architecture)](tensors, architecture)
            out = generator.check(labels)
    except (KeyError, TypeError, ValueError, IndexError) as error:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise InputError(f"checkpoint {shown(path)}: its tensors do not fit its architecture ({reason})") from None
    if not all(np.isfinite(part).all() for part in (out if isinstance(out, tuple) else (out,))):
        raise InputError(f"checkpoint {shown(path)}: its generator gives non-finite values")
    return Model(generator, checkpoint, meta)


def load_named(choice: str | Path | None, conditioning: Conditioning, code: str) -> Model:
    """The model of ``conditioning`` (joint or a trait's) from a shipped set (``model_path``), a checkpoint
    folder or one checkpoint; InputError when a single checkpoint is another model."""
    path, name = model_path(choice), conditioning.name
    model = load_model(path / name if path.is_dir() else path)
    if model.conditioning != conditioning:
        raise InputError(f"{path} is the {model.name} model; code {code} needs the {name} model")
    return model


@dataclass(frozen=True)
class Sampled:
    track: GazeTrack  # 60 Hz, time from 0
    choice: LabelChoice  # the model, label and full code that made it
    unseen_note: str | None = None  # one line when the joint code is none of the data's codes
    clean: bool = False  # Model.tracks_are_clean of the model that made it
    family: str = ""  # Model.family of the model that made it


def unseen_note(model: Model, label: int, code: str) -> str | None:
    """One line saying how a joint model treats ``code`` when it is none of the codes it was trained on,
    else None."""
    if not model.conditioning.is_joint or label in model.class_windows:
        return None
    held = model.checkpoint.blinks.rate_range_per_min
    line = f"{code} is none of the {len(model.class_windows)} codes the model was trained on: composed from its bins"
    if held:
        line += (
            f"; its blink rate and pupil level are held to those codes' range ({held[0]:.0f}-{held[1]:.0f} blinks/min)"
        )
    return line


def sample_code(
    code: str,
    duration_s: float,
    seed: int,
    model: str | Path | None = None,
    loop: bool = False,
    direction: Direction = UNDIRECTED,
) -> Sampled:
    """A duration_s track for an OCEAN code (gan.data.labels: five of L/M/H/?), from ``model`` (a shipped
    set's name, default ``events``, a checkpoint folder or one checkpoint); the same seed gives the
    same track; ``direction``: gazeexport.core.direction's controls. What gazeexport sample writes."""
    bins = parse_code(code)
    given = code.strip().upper()
    joint = load_named(model, JOINT, given) if sum(b is not None for b in bins) != 1 else None
    choice = choose_label(bins, joint.class_windows if joint else {}, np.random.default_rng(seed))
    chosen = joint or load_named(model, choice.conditioning, choice.code)
    track = sample(chosen, choice.label, duration_s, seed, loop, direction)
    note = unseen_note(chosen, choice.label, choice.code)
    return Sampled(track, choice, note, chosen.tracks_are_clean, chosen.family)


def sample(
    model: Model, label: int, duration_s: float, seed: int, loop: bool = False, direction: Direction = UNDIRECTED
) -> GazeTrack:
    """A duration_s track (60 Hz, time from 0) for one class label of a loaded model; ``loop``
    (event model only): the last frame equals the first and leads into it like any other; ``direction``
    (gazeexport.core.direction; all but the blink rate need the event model, and look-at targets do not loop)."""
    if not 0 < duration_s <= MAX_TRACK_S:
        raise InputError(f"duration must be more than 0 s and at most {MAX_TRACK_S:g} s, not {duration_s:g} s")
    classes = model.checkpoint.architecture.classes
    if not 0 <= label < classes:
        raise InputError(f"label {label} is outside the model's {classes} classes")
    if loop and not model.is_event_model:
        raise InputError("--loop needs the event model (the default); the paper model's tracks do not loop")
    _check_direction(model, direction, duration_s, loop)
    frames = int(round(duration_s * RATE_HZ)) + 1
    with threadpool_limits(1):  # multithreaded BLAS sums in another order: the same seed must give the same bytes
        if model.is_event_model:
            fit = model.checkpoint.event_fit
            raw = event_sampling.track(model.generator, fit, label, frames, seed, loop, direction)
            blink = raw[:, 3].astype(np.uint8)
        else:
            channels, _ = generate_channels(model.generator, label, frames, seed)
            raw = model.normaliser.decode(channels)
            fit = model.checkpoint.blinks
            rate = None if direction.blink_rate is None else direction.blink_rate.of(blinks.rate(fit, label))
            blink = blinks.sample(fit, label, frames, np.random.default_rng([seed, 1]), rate)
    extra = iter(raw.T[4:])  # gan.events.sampling.track's optional columns, in order
    head = (next(extra), next(extra)) if direction.head else (None, None)
    focus = next(extra, None)
    return GazeTrack(np.arange(frames) / RATE_HZ, raw[:, 0], raw[:, 1], raw[:, 2], blink, *head, focus)


def _check_direction(model: Model, direction: Direction, duration_s: float, loop: bool) -> None:
    """InputError where ``direction`` cannot direct this clip."""
    if direction.shapes_motion and not model.is_event_model:
        option = "--look-at needs" if direction.look_at is not None else "--gaze-range and --pupil-offset need"
        raise InputError(f"{option} the event model (the default); the paper model makes whole windows")
    if direction.look_at is None:
        return
    if loop:
        raise InputError("--look-at and --loop do not go together: a directed clip ends where its targets leave it")
    beyond = direction.look_at.targets.first_beyond_eyes()
    if beyond is not None and not direction.head:
        raise InputError(
            f"look-at row {beyond + 1} is outside the eyes' 60 x 46 deg field: add --head to turn the head"
        )
    first = float(direction.look_at.targets.time[0])
    if first >= duration_s:
        raise InputError(
            f"the first look-at target comes at {first:g} s, at or after the clip's end ({duration_s:g} s)"
        )


def sample_windows(model: Model, labels: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(W, T, 4) raw windows (x, y, pupil_mm, blink) for class labels: what the evidence compares
    (T: the paper model's window length, 300 frames, for both kinds)."""
    if model.is_event_model:
        fit = model.checkpoint.event_fit
        return event_sampling.windows(model.generator, fit, np.asarray(labels), 300, rng).astype(np.float32)
    noise = rng.standard_normal((len(labels), model.generator.latent)).astype(np.float32)
    raw = model.normaliser.decode(model.generator.windows(noise, np.asarray(labels)))
    raw[..., 3] = [blinks.sample(model.checkpoint.blinks, int(label), raw.shape[1], rng) for label in labels]
    return raw


def as_played(model: Model, windows: np.ndarray) -> np.ndarray:
    """(W, T, 4) ``model``'s windows (x, y, pupil mm, blink at 60 Hz) as a file exported at 60 fps plays them: the
    gaze of a clean model (Model.tracks_are_clean: the event model renders in the animation view) as it is, the
    paper model's through the export's clean-up filter (gazeexport.core.filter); the pupil as it is; a blink on
    every frame where the played lids cover the pupil (gazeexport.core.blink), which a tracker filming the
    character would flag, as the recordings' blinks are flagged."""
    windows = np.array(windows, np.float64)
    times = np.arange(windows.shape[1]) / RATE_HZ
    for frames in windows:
        if not model.tracks_are_clean:
            yaw, pitch = filter_gaze(*device_to_angles(frames[:, 0], frames[:, 1]), RATE_HZ)
            frames[:, 0], frames[:, 1] = angles_to_device(yaw, pitch)
        frames[:, 3] = covered(eyelid_weights(blink_runs(times, frames[:, 3]), times))
    return windows
