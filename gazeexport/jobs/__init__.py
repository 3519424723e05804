"""The work behind ``gazeexport export`` and ``sample``: options in (as dataclasses), files out.

Each job checks everything it can before any long work (the code, the rig or character, the
output paths and whether they may be written: gazeexport.core.atomic.check_writable, given the
files the job reads, so that no output replaces the track, the character or a file it names),
then makes the track, animates it and writes every output atomically. ``log`` receives the
lines a user should see (the character's mapping, what is sampled, each file written). Libraries load when a job needs
them: pygltflib and OpenUSD for the formats written, the models for sampling, the
retargeting stack for a character file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from gazeexport.core.atomic import check_output_name, check_writable, write_files
from gazeexport.core.direction import Direction
from gazeexport.core.errors import InputError, missing_extra
from gazeexport.core.files import shown
from gazeexport.core.rates import ANIMATION_FPS
from gazeexport.core.track import GazeTrack
from gazeexport.formats.suffixes import (
    ANIM_ONLY,
    CHARACTERS,
    GLTF_CONTAINERS,
    TRACK_ONLY,
    USD,
    VRMA,
    output_paths,
    suffix,
)

Log = Callable[[str], None]


@dataclass(frozen=True)
class CharacterChoice:
    """What to animate: a built-in rig by name, or the user's character file and how to map it."""

    rig: str = "reference"
    profile: str = "auto"  # rig profile of a character file (rigs/profiles), or auto
    maps: tuple[str, ...] = ()  # CHANNEL=NAME overrides
    character: str | None = None  # the node or prim holding the one to animate
    lids_only: bool = False  # a character whose eyes cannot turn: blinks and lid-follow only

    @property
    def is_file(self) -> bool:
        return suffix(self.rig) in CHARACTERS


@dataclass(frozen=True)
class Outputs:
    """What to write and where: -o (or None for the default name), extra formats beside it, --force, and
    the options that shape a file rather than the motion in it."""

    output: Path | None = None
    formats: str | None = None  # comma-separated, e.g. "glb,usda,csv"
    force: bool = False
    anim_only: bool = False  # USD from a built-in rig: only the SkelAnimation layer
    flatten: bool = False  # USD character: one composed file instead of a layer over it
    plot: bool = False  # sample: also the track's trace plot, <first output>.png


@dataclass(frozen=True)
class Motion:
    """How the track becomes animation: key rate, convergence distance, the saccade-preserving filter."""

    fps: float = ANIMATION_FPS
    focus_distance: float = 1.5  # metres
    smooth: bool = True


@dataclass(frozen=True)
class Clip:
    """What to sample: an OCEAN code (gan.data.labels), its length, the seed, the model (None: the default),
    whether the clip loops, and how it is directed (gazeexport.core.direction: look-at targets, blink rate,
    gaze range, pupil offset; Direction() is the model as it is)."""

    code: str
    duration_s: float = 30.0
    seed: int = 0
    model: str | None = None
    loop: bool = False
    direction: Direction = field(default_factory=Direction)

    @property
    def label(self) -> str:
        """The default file stem, e.g. HMLHL_s0 ('?' is awkward in file names: x)."""
        return f"{self.code.strip().upper().replace('?', 'x')}_s{self.seed}"


@dataclass(frozen=True)
class Recording:
    """A track to export: a CSV, or a participant of a Hoppe et al. 2018 data set folder."""

    csv: Path | None = None
    hoppe: Path | None = None
    participant: int | None = None
    start: float = 0.0  # s
    duration: float | None = None  # s; None: to the end


@dataclass(frozen=True)
class _Defaults:
    """What a job writes without -o: the file name's suffix after the label, the formats, and
    the formats beside a character file's copy."""

    suffix: str
    formats: str | None
    character_formats: str | None


EXPORT_DEFAULTS = _Defaults(".glb", None, None)  # <label>.glb
SAMPLE_DEFAULTS = _Defaults("", "glb,usda,csv", "csv")  # <label>.glb, .usda, .csv


def export(source: Recording, character: CharacterChoice, outputs: Outputs, motion: Motion, log: Log) -> list[Path]:
    """Write a recorded track as animation files; the paths written."""
    _check_motion(motion)
    if (source.csv is None) == (source.hoppe is None):
        raise InputError("give either a track CSV or --hoppe DIR --participant N")
    if source.hoppe is not None:
        if source.participant is None:
            raise InputError("--hoppe needs --participant N")
        if source.duration is not None and source.duration <= 0:
            raise InputError(f"--duration must be positive, not {source.duration:g}")
        label = f"p{source.participant:02d}"
    else:
        label = source.csv.stem
    return _write_checked(character, outputs, motion, label, lambda: _read(source, log), _track_files(source), log)


def write_track(track: GazeTrack, character: CharacterChoice, outputs: Outputs, motion: Motion, log: Log) -> list[Path]:
    """Write a track already in memory as animation files (as ``export`` does a file's); the paths written."""
    _check_motion(motion)
    return _write_checked(character, outputs, motion, "track", lambda: track, (), log)


def _write_checked(
    character: CharacterChoice,
    outputs: Outputs,
    motion: Motion,
    label: str,
    read: Callable[[], GazeTrack],
    track_inputs: tuple[Path, ...],
    log: Log,
) -> list[Path]:
    """Check the outputs against the character and every input (``track_inputs`` and the character's files),
    then ``read()`` the track and write it."""
    _check_outputs(character, outputs)
    rig = _load_rig(character, log)
    paths = _paths(rig, character, outputs, label, EXPORT_DEFAULTS)
    if outputs.anim_only and not set(paths) <= ANIM_ONLY:
        raise InputError(
            f"--anim-only writes USD layers only (.usda, .usdc, .usdz), not .{min(set(paths) - ANIM_ONLY)}"
        )
    inputs = (*track_inputs, *_character_files(rig, character))
    check_writable(_written(paths), outputs.force, inputs=inputs)
    return _write(rig, paths, read(), motion, outputs, inputs, log)


def sample(clip: Clip, character: CharacterChoice, outputs: Outputs, motion: Motion, log: Log) -> list[Path]:
    """Sample the clip and write it; the paths written."""
    rig, paths = _prepare_sample(clip, character, outputs, motion, log)
    inputs = _character_files(rig, character)
    check_writable(_written(paths), outputs.force, inputs=inputs)
    sampled = _sampled(clip)
    choice = sampled.choice
    model = f"the {choice.conditioning.name} model ({sampled.family}, seed {clip.seed})"
    log(f"sampling {clip.duration_s:g} s of {choice.code} from {model}")
    if sampled.unseen_note:
        log(sampled.unseen_note)
    return _write(rig, paths, sampled.track, _as_rendered(sampled, motion), outputs, inputs, log)


def _prepare_sample(clip: Clip, character: CharacterChoice, outputs: Outputs, motion: Motion, log: Log) -> tuple:
    """Everything ``sample`` and ``sample_files`` check before sampling: the code (before anything is
    loaded), the options, the rig or character; (rig, format -> path)."""
    from gan.data.labels import parse_code

    parse_code(clip.code)
    _check_motion(motion)
    _check_outputs(character, outputs)
    rig = _load_rig(character, log)
    paths = _paths(rig, character, outputs, clip.label, SAMPLE_DEFAULTS)
    if clip.direction.head:
        _check_head(rig, paths)
    if outputs.plot:
        paths["trace"] = next(iter(paths.values())).with_suffix(".png")
    return rig, paths


def _as_rendered(sampled, motion: Motion) -> Motion:
    """The motion options for a sampled track: a clean one (gan.sampling.Model.tracks_are_clean) is animated
    as it is, without the clean-up filter meant for trackers' spikes and jitter."""
    return replace(motion, smooth=False) if sampled.clean else motion


def _sampled(clip: Clip):
    """The clip's gan.sampling.Sampled."""
    from gan.sampling import sample_code

    return sample_code(clip.code, clip.duration_s, clip.seed, clip.model, clip.loop, clip.direction)


def _check_motion(motion: Motion) -> None:
    """The rate and focus distance within the tool's limits, before any work."""
    from gazeexport.animation.animate import check_focus, check_fps

    check_fps(motion.fps)
    check_focus(motion.focus_distance)


def _check_outputs(character: CharacterChoice, outputs: Outputs) -> None:
    """The file-shaping options fit the character, before anything is loaded."""
    if outputs.flatten and not (character.is_file and suffix(character.rig) in USD):
        raise InputError("--flatten is for a USD character given with --rig (.usd, .usda, .usdc, .usdz)")
    if outputs.anim_only and character.is_file:
        raise InputError(
            "--anim-only is for the built-in rigs; a --rig character file always gets only the animation added"
        )


def check_character(character: CharacterChoice, log: Log) -> None:
    """Load and map the rig or character file now, logging the mapping: InputError (the line ``sample`` would
    print) for one that cannot be animated, before any clip is asked for."""
    _load_rig(character, log)


def _load_rig(character: CharacterChoice, log: Log):
    """A built-in Rig (rigs.shared_rig: built once per process, read-only), or the user's character file
    mapped by its profile (an Avatar; the mapping is logged)."""
    if character.is_file:
        from gazeexport.retarget.avatar import load_avatar
        from gazeexport.retarget.mapping import parse_maps

        avatar = load_avatar(
            Path(character.rig), character.profile, parse_maps(character.maps), character.character, character.lids_only
        )
        for line in avatar.character.report:
            log(line)
        return avatar
    if character.profile != "auto" or character.maps or character.character is not None or character.lids_only:
        raise InputError(
            "--profile, --map, --character and --lids-only apply to a character file given with --rig (.glb, .vrm, "
            ".gltf, .usd[a|c|z])"
        )
    import rigs

    return rigs.shared_rig(character.rig)


def planned_paths(clip: Clip, character: CharacterChoice, outputs: Outputs) -> dict[str, Path]:
    """The files ``sample`` would write (format -> path) for -o ``outputs.output``, without loading
    anything (a character file needs ``outputs.output``)."""
    return _paths(None, character, outputs, clip.label, SAMPLE_DEFAULTS)


def _paths(rig, character: CharacterChoice, outputs: Outputs, label: str, defaults: _Defaults) -> dict[str, Path]:
    """format -> output path; a character file's copy is under the key ``avatar`` (-o or
    <character>_<label>), with a track CSV and a VRM Animation beside it when asked (a .vrm
    character's copy always gets its .vrma)."""
    if outputs.output is not None and outputs.formats:  # -o is then the stem the outputs are named after
        check_output_name(outputs.output)
    if character.is_file:
        target = outputs.output or rig.default_output(label)
        extra = outputs.formats or (defaults.character_formats if outputs.output is None else None)
        beside = {f for f in (extra or "").split(",") if f} | ({"vrma"} if suffix(character.rig) == ".vrm" else set())
        unknown = sorted(beside - {"csv", "vrma"})
        if unknown:
            raise InputError(
                "with a --rig character file, --format adds only csv (the track) and vrma (VRM Animation) to the "
                f"character copy, not {unknown[0]!r}"
            )
        return {"avatar": target, **{fmt: target.with_suffix(f".{fmt}") for fmt in sorted(beside)}}
    if outputs.output is None:
        output, formats = Path(label + defaults.suffix), outputs.formats or defaults.formats
    else:
        output, formats = outputs.output, outputs.formats
    return output_paths(output, formats.split(",") if formats else None)


def _written(paths: dict[str, Path]) -> list[Path]:
    """Every file the outputs ``paths`` make: each of them, and the .bin beside a .gltf."""
    return [*paths.values(), *(path.with_suffix(".bin") for path in paths.values() if suffix(path) == ".gltf")]


def _track_files(source: Recording) -> tuple[Path, ...]:
    """The files the track is read from: the CSV, or the participant's files in the Hoppe folder."""
    if source.hoppe is None:
        return (source.csv,)
    from gazeexport.core.hoppe import participant_files

    return participant_files(source.hoppe, source.participant)


def _character_files(rig, character: CharacterChoice) -> tuple[Path, ...]:
    """A character file and every file it names (gazeexport.retarget.avatar.Avatar.input_files); none for a
    built-in rig."""
    return rig.input_files() if character.is_file else ()


def _read(source: Recording, log: Log) -> GazeTrack:
    if source.hoppe is None:
        from gazeexport.core.track import read_track_csv

        return read_track_csv(source.csv)
    from gazeexport.core.hoppe import read_participant

    track, report = read_participant(source.hoppe, source.participant, source.start, source.duration)
    for line in report.lines():
        log(f"participant {source.participant}: {line}")
    return track


def _write(
    rig,
    paths: dict[str, Path],
    track: GazeTrack,
    motion: Motion,
    outputs: Outputs,
    inputs: tuple[Path, ...],
    log: Log,
) -> list[Path]:
    """Animate the track (unless only the track is asked for) and write every output, none over ``inputs``."""
    contents, base = _contents(rig, paths, track, motion, outputs)
    written = write_files(contents, outputs.force, base, inputs)
    for path in written:
        log(f"wrote {path}")
    if "vrma" in paths:
        log(_players(paths["vrma"], paths.get("avatar")))
    return written


def _contents(
    rig, paths: dict[str, Path], track: GazeTrack, motion: Motion, outputs: Outputs
) -> tuple[dict[Path, bytes], Path | None]:
    """Every output's bytes by path, and the folder below which missing folders may be made."""
    from gazeexport.animation.animate import bake, rig_curves
    from gazeexport.writers import WRITERS

    contents, base, paths, curves, behaviour = {}, None, dict(paths), None, None
    if track.has_head:
        _check_head(rig, paths)
    if "trace" in paths:
        trace = paths.pop("trace")
        contents[trace] = _trace_png(track, trace.stem)
    if not set(paths) <= TRACK_ONLY:
        behaviour = bake(track, motion.fps, motion.smooth)  # once: every animated output plays the same frames
    if "avatar" in paths:
        from gazeexport.retarget.avatar import avatar_files

        base = paths["avatar"].parent  # a .gltf copy may bring its textures/ folder
        contents.update(avatar_files(rig, behaviour, paths.pop("avatar"), motion.focus_distance, outputs.flatten))
    elif not set(paths) <= TRACK_ONLY | {"vrma"}:
        curves = rig_curves(behaviour, rig, motion.focus_distance)
    for fmt, path in paths.items():
        contents.update(WRITERS[fmt](path, track, curves, rig, outputs.anim_only, behaviour=behaviour))
    return contents, base


def _check_head(rig, paths: dict[str, Path]) -> None:
    """InputError, before any work, when a character's copy is to turn the head and the character has no head joint."""
    if "avatar" in paths:
        from gazeexport.retarget.motion import check_head_joint

        check_head_joint(rig.character)


def sample_files(clip: Clip, character: CharacterChoice, motion: Motion, formats: str | None = None):
    """What ``sample --format FORMATS`` writes without -o, in memory: (gan.sampling.Sampled,
    {format: (path, bytes)}), ``avatar`` for a character file's copy (gazeexport view serves these)."""
    outputs = Outputs(formats=formats)
    rig, paths = _prepare_sample(clip, character, outputs, motion, lambda line: None)
    sampled = _sampled(clip)
    contents, _ = _contents(rig, paths, sampled.track, _as_rendered(sampled, motion), outputs)
    return sampled, {fmt: (path, contents[path]) for fmt, path in paths.items()}


def _players(vrma: Path, avatar: Path | None) -> str:
    """Which runtime plays which file, for the user."""
    line = f"play {vrma} in VRM runtimes (three-vrm with three-vrm-animation, UniVRM) on any VRM avatar"
    return line + (f"; {avatar} in plain glTF players and Blender" if avatar is not None else "")


def train(
    data: Path,
    kind: str,
    condition: str,
    out: Path,
    log: Log,
    seed: int = 0,
    steps: int | None = None,
    epochs: int = 40,
    stride: int = 60,
    strict: bool = False,
) -> Path:
    """Train one model (kind: event-mdn, event-cgan or paper) into ``out``; the checkpoint's stem.
    ``steps``: an event model's optimiser steps (None: its default); ``epochs``, ``stride``,
    ``strict``: the paper model's."""
    try:
        from gan.events.cgan import EventTrainConfig, train_events
        from gan.events.mdn import MDNTrainConfig, train_mdn
        from gan.paper.train import TrainConfig
        from gan.paper.train import train as train_paper
    except ImportError as error:
        raise missing_extra("training needs torch and tqdm", "train", error) from None
    step_option = {"steps": steps} if steps else {}
    if kind == "paper":
        stem = train_paper(
            data, TrainConfig(condition=condition, epochs=epochs, seed=seed, stride=stride, strict=strict), out, log=log
        )
    elif kind == "event-mdn":
        stem = train_mdn(data, MDNTrainConfig(condition=condition, seed=seed, **step_option), out, log=log)
    else:
        stem = train_events(data, EventTrainConfig(condition=condition, seed=seed, **step_option), out, log=log)
    log(f"wrote {stem}.safetensors and {stem}.json")
    return stem


def evaluate(data: Path, model: str | None, output: Path, force: bool, log: Log, **config) -> list[Path]:
    """The evaluation report of a model set (default: the paper's) into the new folder ``output`` (never one
    that holds the data set or the models), with the other shipped sets in its realism section;
    ``config``: gan.evaluation.EvalConfig fields."""
    try:
        from gan.evaluation.run import EvalConfig, load_models
        from gan.evaluation.run import evaluate as run_evaluation
        from gan.sampling import SHIPPED_SETS, load_model, model_path
    except ImportError as error:
        raise missing_extra("evaluation needs torch, tqdm, matplotlib and scikit-learn", "train,eval", error) from None
    from gazeexport.core.atomic import check_folder_writable, write_folder

    path = model_path(model, default="paper")
    inputs = (data, path)
    check_folder_writable(output, force, inputs)
    models = load_models(path)
    others = {
        f"{name} (shipped)": load_model(folder / "joint")
        for name, folder in SHIPPED_SETS.items()
        if folder.resolve() != path.resolve()
    }  # the realism section compares them too
    files = run_evaluation(data, models, EvalConfig(**config), log=log, others=others)
    written = write_folder(output, files, force, inputs)
    for written_path in written:
        log(f"wrote {written_path}")
    return written


def plot(source: Path, output: Path, force: bool, log: Log) -> list[Path]:
    """A trace plot (PNG: x and y, pupil, blinks shaded) of a track CSV or of a clip gazeexport wrote: a
    .glb/.gltf or USD file on the reference head, or a .vrma (gazeexport.animation: clip, usd_clip, vrma_clip);
    the path written, never one of the files it reads. A character's copy (``--rig``) is refused in one line."""
    inputs, read = _plot_source(source)
    check_writable([output], force, inputs=inputs)
    if suffix(output) != ".png":
        raise InputError(f"a trace plot is a .png, not {shown(output.name)}")
    trace = read()
    if not isinstance(trace, GazeTrack):
        log(f"{shown(source.name)}: a .vrma holds no pupil, so its pupil panel is empty")
    written = write_files({output: _trace_png(trace, source.name)}, force, inputs=inputs)
    log(f"wrote {output}")
    return written


def _plot_source(source: Path) -> tuple[tuple[Path, ...], Callable]:
    """(the files plot reads: the track CSV, or the clip and the files it names; a function reading the trace)."""
    kind = suffix(source)
    if kind in GLTF_CONTAINERS or kind == VRMA:
        from gazeexport.animation.clip import read_clip
        from gazeexport.animation.vrma_clip import read_vrma
        from gazeexport.formats.gltf_files import linked_paths, read_gltf

        read = read_vrma if kind == VRMA else read_clip
        return (source, *linked_paths(source, read_gltf(source)[0])), lambda: read(source)
    if kind in USD:
        from gazeexport.animation.usd_clip import read_usd_clip
        from gazeexport.formats.usd import stage_files
        from gazeexport.retarget.usd_asset import open_stage

        stage = open_stage(source)
        return (source, *stage_files(stage)), lambda: read_usd_clip(stage, source)
    from gazeexport.core.track import read_track_csv

    return (source,), lambda: read_track_csv(source)


def _trace_png(track, name: str) -> bytes:
    """The trace PNG of a GazeTrack or a .vrma's LookTrack (its pupil column NaN: an empty panel)."""
    try:
        from gan.evaluation import figures
    except ImportError as error:
        raise missing_extra("plots need matplotlib", "plot", error) from None
    pupil = track.pupil_mm if isinstance(track, GazeTrack) else np.full(len(track.time), np.nan)
    frames = np.stack([track.x, track.y, pupil, track.blink], axis=1)
    return figures.traces({name: frames}, {name: track.time - track.time[0]})
