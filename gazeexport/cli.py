"""The ``gazeexport`` command line. Bad input: one line on stderr, exit status 2."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from pathlib import Path

import click

from gan.data.labels import CONDITIONINGS
from gazeexport import __version__
from gazeexport.core.errors import InputError
from gazeexport.core.limits import MAX_TRACK_S
from gazeexport.core.parsing import parse_duration, parse_seed
from gazeexport.core.rates import ANIMATION_FPS
from gazeexport.formats.suffixes import known_outputs


def _character_options(command):
    """The options of ``export`` and ``sample`` that choose the rig or the user's character."""
    options = [
        click.option(
            "--rig",
            "rig_name",
            default="reference",
            show_default=True,
            help=(
                "A built-in rig (see `gazeexport rigs`) or your character: .glb, .vrm, .gltf (a copy with the gaze "
                "added), .usd[a|c|z] (a layer over it)."
            ),
        ),
        click.option(
            "--profile",
            default="auto",
            show_default=True,
            help="Rig profile of a --rig character file (rigs/profiles); auto detects it and prints the mapping.",
        ),
        click.option(
            "--map",
            "maps",
            multiple=True,
            metavar="CHANNEL=NAME",
            help="Map a channel to a name in your character, e.g. --map LeftEye=J_Adj_L_FaceEye or --map Head=Bone_003 "
            "(repeatable).",
        ),
        click.option(
            "--character",
            "character",
            metavar="NAME",
            help=(
                "A file with several characters: the node (glTF) or prim (USD, name or path) that holds the one to "
                "animate."
            ),
        ),
        click.option(
            "--flatten",
            is_flag=True,
            help="USD character: write the composed stage as one file instead of a layer over the character.",
        ),
        click.option(
            "--lids-only",
            is_flag=True,
            help=(
                "A character whose eyes cannot turn (its look shapes move no eyeball): animate its blinks and "
                "the lids' follow of the gaze only, instead of refusing it."
            ),
        ),
    ]
    for option in reversed(options):
        command = option(command)
    return command


class OutputFile(click.ParamType):
    """-o FILE: a file path; a trailing slash (a folder) is refused rather than dropped."""

    name = "path"

    def convert(self, value, param, ctx) -> Path:
        if isinstance(value, Path):
            return value
        if not value or value.endswith(("/", os.sep)):
            self.fail(f"{value!r} names a folder; give a file name such as clip.glb", param, ctx)
        return Path(value)


_output_option = click.option(
    "-o", "--output", type=OutputFile(), help=f"Output file; format from its extension ({known_outputs()})."
)
"""The output option of ``export`` and ``sample``."""

_focus_option = click.option(
    "--focus-distance",
    type=float,
    default=1.5,
    show_default=True,
    help="Metres to the point both eyes converge on (a track's focus_m column, or look-at points, set their own).",
)
"""The convergence distance option of ``export`` and ``sample``."""

_data_option = click.option(
    "--data",
    type=click.Path(path_type=Path),
    envvar="GAZEEXPORT_DATA",
    required=True,
    help="Hoppe data set folder (default: $GAZEEXPORT_DATA).",
)
"""The data set option of ``train`` and ``evaluate``."""


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="gazeexport")
def cli() -> None:
    """Personality-driven eye animation as glTF and USD assets that engines play as they are."""


@cli.command()
@click.argument("track_csv", required=False, type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "--hoppe",
    type=click.Path(path_type=Path),
    help="Read a recording from a Hoppe et al. 2018 data set folder instead of a track CSV.",
)
@click.option("--participant", type=int, help="Participant number in the Hoppe data set (with --hoppe).")
@click.option(
    "--start", type=float, default=0.0, show_default=True, help="Recording time (s) to start from (with --hoppe)."
)
@click.option("--duration", type=float, help="Seconds to export (with --hoppe; default: to the end).")
@_output_option
@click.option("--format", "formats", help="Comma-separated formats to write beside -o, e.g. glb,gltf,csv.")
@click.option("--fps", type=float, default=ANIMATION_FPS, show_default=True, help="Animation frames per second.")
@_focus_option
@click.option(
    "--no-filter", is_flag=True, help="Follow the track exactly (no removal of tracker spikes and fixation jitter)."
)
@_character_options
@click.option(
    "--anim-only",
    is_flag=True,
    help="USD: write only the SkelAnimation layer, for a character with the rig's prim paths to sublayer or reference.",
)
@click.option("--force", is_flag=True, help="Replace output files that exist.")
def export(
    track_csv,
    hoppe,
    participant,
    start,
    duration,
    output,
    formats,
    fps,
    focus_distance,
    no_filter,
    rig_name,
    profile,
    maps,
    character,
    flatten,
    lids_only,
    anim_only,
    force,
) -> None:
    """Turn a gaze track (CSV time,x,y,pupil_mm,blink) or a Hoppe recording into animation files."""
    from gazeexport import jobs

    jobs.export(
        jobs.Recording(track_csv, hoppe, participant, start, duration),
        _character(rig_name, profile, maps, character, lids_only),
        jobs.Outputs(output, formats, force, anim_only=anim_only, flatten=flatten),
        jobs.Motion(fps, focus_distance, not no_filter),
        click.echo,
    )


def _character(rig_name, profile, maps, character, lids_only=False):
    from gazeexport.jobs import CharacterChoice

    return CharacterChoice(rig_name, profile, tuple(maps), character, lids_only)


@cli.command()
@click.option(
    "--ocean", "code", required=True, help="Five letters L/M/H (or ? for open) in the order O, C, E, A, N, e.g. HMLHL."
)
@click.option(
    "--duration",
    default="30s",
    show_default=True,
    help=f"Clip length: 30s, 2m, 1h, 1m30s (at most {MAX_TRACK_S / 3600:g} h).",
)
@click.option(
    "--seed",
    default="0",
    show_default=True,
    help="Random seed (a whole number, 0 or more); the same seed gives the same files.",
)
@click.option("--fps", type=float, default=ANIMATION_FPS, show_default=True, help="Animation frames per second.")
@click.option(
    "--model",
    "chosen",
    help=(
        "events (the default: event model + physiological renderer), paper (the seed paper's dense cGAN), or a "
        "checkpoint or folder of them."
    ),
)
@click.option(
    "--loop",
    is_flag=True,
    help="Make a looping clip: the last frame equals the first and leads into it like any other frame.",
)
@click.option(
    "--look-at",
    "look_at",
    type=click.Path(path_type=Path),
    help="Targets CSV (time,x,y in device space, or time,x_m,y_m,z_m points that set the vergence; see "
    "docs/directing.md): the eyes hold each target from its time on.",
)
@click.option(
    "--attention",
    type=float,
    help="With --look-at: the share of each hold on the target, above 0 to 1 (default 0.75); the rest are glances.",
)
@click.option(
    "--head",
    is_flag=True,
    help="With --look-at: the head joins large shifts between targets and the eyes counter-rotate (the built-in head, "
    "or a character's head joint).",
)
@click.option(
    "--blink-rate",
    help="Blinks per minute (12, 12/min; up to 60) or a factor on the personality's rate (0.5x; up to 4x).",
)
@click.option(
    "--gaze-range",
    type=float,
    default=1.0,
    show_default=True,
    help="Factor on how far the eyes roam (saccade sizes and spread; 0.1 to 1.5); saccades keep the main sequence.",
)
@click.option(
    "--pupil-offset",
    type=float,
    default=0.0,
    show_default=True,
    help="Millimetres added to the pupil's level (-3 to 3), held within 1-10 mm.",
)
@_character_options
@_output_option
@click.option(
    "--format", "formats", help="Comma-separated formats to write beside -o (default without -o: glb,usda,csv)."
)
@_focus_option
@click.option("--no-filter", is_flag=True, help="Animate the sampled track exactly (no saccade-preserving clean-up).")
@click.option(
    "--plot", is_flag=True, help="Also write the track's trace plot beside the outputs (.png; needs matplotlib)."
)
@click.option("--force", is_flag=True, help="Replace output files that exist.")
def sample(
    code,
    duration,
    seed,
    fps,
    chosen,
    loop,
    look_at,
    attention,
    head,
    blink_rate,
    gaze_range,
    pupil_offset,
    rig_name,
    profile,
    maps,
    character,
    flatten,
    lids_only,
    output,
    formats,
    focus_distance,
    no_filter,
    plot,
    force,
) -> None:
    """Sample personality-driven eye behaviour from the trained models and write it as animation files."""
    from gazeexport import jobs
    from gazeexport.core.direction import direction_from

    seconds, seed_value = parse_duration(duration), parse_seed(seed)
    jobs.sample(
        jobs.Clip(
            code,
            seconds,
            seed_value,
            chosen,
            loop,
            direction_from(look_at, attention, head, blink_rate, gaze_range, pupil_offset),
        ),
        _character(rig_name, profile, maps, character, lids_only),
        jobs.Outputs(output, formats, force, flatten=flatten, plot=plot),
        jobs.Motion(fps, focus_distance, not no_filter),
        click.echo,
    )


@cli.command()
@_data_option
@click.option(
    "--condition",
    type=click.Choice(CONDITIONINGS),
    default="joint",
    show_default=True,
    help="One joint model (243 classes) or one trait's model.",
)
@click.option(
    "--kind",
    type=click.Choice(["event-mdn", "event-cgan", "paper"]),
    default="event-mdn",
    show_default=True,
    help="event-mdn: the default model's event MDN; event-cgan: the event GAN; paper: the seed paper's dense cGAN.",
)
@click.option(
    "--steps",
    type=click.IntRange(min=1),
    help="Optimiser steps of an event model (default: 20000 for event-mdn, 12000 for event-cgan).",
)
@click.option("--epochs", type=int, default=40, show_default=True, help="Epochs of the paper model.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--stride", type=int, default=60, show_default=True, help="Frames between window starts.")
@click.option("--strict", is_flag=True, help="The seed paper's window filter instead of the blink-aware one.")
@click.option(
    "--out",
    type=click.Path(path_type=Path, file_okay=False),
    default=Path("checkpoints"),
    show_default=True,
    help="Folder for checkpoints; training resumes from one found there.",
)
def train(data, condition, kind, steps, epochs, seed, stride, strict, out) -> None:
    """Train a model on the Hoppe data set (CPU is enough; the paper model resumes when interrupted)."""
    from gazeexport import jobs

    jobs.train(
        data, kind, condition, out, click.echo, seed=seed, steps=steps, epochs=epochs, stride=stride, strict=strict
    )


@cli.command()
@_data_option
@click.option(
    "--model",
    "chosen",
    help=(
        "paper (the default: the seed paper's models, whose Table 1 this reproduces), events, or a checkpoint or "
        "folder of them."
    ),
)
@click.option(
    "-o",
    "--output",
    type=click.Path(path_type=Path),
    required=True,
    help="Report folder to create: report.md, metrics.json, PNG figures.",
)
@click.option(
    "--windows",
    type=click.IntRange(min=1),
    default=1000,
    show_default=True,
    help="Synthetic windows per trait bin (joint model and baseline: 3 x).",
)
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True)
@click.option(
    "--epochs",
    type=click.IntRange(min=1),
    default=30,
    show_default=True,
    help="Classifier training epochs (per split).",
)
@click.option("--folds", type=click.IntRange(min=2), default=5, show_default=True, help="Participant-disjoint folds.")
@click.option("--force", is_flag=True, help="Replace the report folder if it exists.")
def evaluate(data, chosen, output, windows, seed, epochs, folds, force) -> None:
    """The paper's evaluation (classifier, inception scores, figures), under its protocol and a
    participant-disjoint one."""
    from gazeexport import jobs

    jobs.evaluate(data, chosen, output, force, click.echo, windows=windows, seed=seed, epochs=epochs, folds=folds)


@cli.command()
@click.argument("source", type=click.Path(path_type=Path, dir_okay=False))
@click.option("-o", "--output", type=OutputFile(), required=True, help="The PNG to write.")
@click.option("--force", is_flag=True, help="Replace the PNG if it exists.")
def plot(source, output, force) -> None:
    """A trace plot of a track CSV or of a clip gazeexport wrote (.glb, .gltf, USD on the reference head; .vrma):
    x, y, pupil over time, blinks shaded."""
    from gazeexport import jobs

    jobs.plot(source, output, force, click.echo)


@cli.command()
@click.option(
    "--rig",
    "rig_name",
    default="reference",
    show_default=True,
    help="A built-in rig or your .glb/.vrm/.gltf character.",
)
@click.option("--profile", default="auto", show_default=True, help="Rig profile of a --rig character file.")
@click.option("--map", "maps", multiple=True, metavar="CHANNEL=NAME", help="Map a channel to a name in your character.")
@click.option(
    "--port", type=click.IntRange(0, 65535), default=0, show_default=True, help="Port on 127.0.0.1 (0: a free one)."
)
@click.option("--no-browser", is_flag=True, help="Print the URL without opening a browser.")
def view(rig_name, profile, maps, port, no_browser) -> None:
    """Audition OCEAN codes on a local page (127.0.0.1): generate, play and compare two clips, download them."""
    from gazeexport.view.server import serve

    serve(_character(rig_name, profile, maps, None), port, not no_browser, click.echo)


@cli.command()
@click.argument("manifest", type=click.Path(path_type=Path, dir_okay=False))
@click.option(
    "-o",
    "--output",
    "outdir",
    type=click.Path(path_type=Path, file_okay=False),
    required=True,
    help="Folder for every row's files and batch.jsonl, the record resume reads (made if missing).",
)
@click.option("--jobs", type=click.IntRange(min=1), help="Local worker processes (default: one per core).")
@click.option(
    "--cluster",
    envvar="DASK_SCHEDULER_ADDRESS",
    help="Run the rows as tasks of a running Dask scheduler, e.g. tcp://host:8786 (default: $DASK_SCHEDULER_ADDRESS).",
)
@click.option(
    "--force",
    is_flag=True,
    help="Write into an OUTDIR that holds files but no batch record (files of the same names are replaced).",
)
def batch(manifest, outdir, jobs, cluster, force) -> int:
    """Many clips from a manifest CSV (columns name, ocean, duration, seed, rig, format, loop; see the README),
    in parallel. Each finished row is appended to OUTDIR/batch.jsonl (one JSON line: its files' SHA-256, size
    and mtime), so an interrupted batch, even killed, resumes with the same command; a row whose files still
    have the recorded size and mtime (or else SHA-256) is not made again. Exit 1 if a row failed; Ctrl-C or
    SIGTERM stops it at once, records every finished row and exits 130 or 143."""
    from gazeexport.jobs.batch import BatchStopped, run_batch
    from gazeexport.jobs.batch_record import RECORD

    try:
        records, failed = run_batch(manifest, outdir, jobs, cluster, click.echo, force)
    except BatchStopped as stopped:  # Ctrl-C or SIGTERM: every finished row is in batch.jsonl
        click.echo(f"gazeexport batch: {stopped}", err=True)
        return stopped.status
    click.echo(f"{len(records) - failed} rows done, {failed} failed; summary in {outdir / RECORD}")
    return 1 if failed else 0


@cli.command()
@click.argument("files", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--character",
    type=click.Path(path_type=Path),
    help="the character file the FILES were made for (--rig): what it already has is reported as inherited",
)
def validate(files, character) -> int:
    """Check files with the format's reference validator and our own checks; exit 1 on errors."""
    from gazeexport.validate import validate_files

    reports = validate_files(list(files), character)
    for report in reports:
        click.echo(report.text())
    return 0 if all(report.ok for report in reports) else 1


@cli.command(name="rigs")
def list_rigs() -> None:
    """List the built-in rigs and the rig profiles for your own characters."""
    import rigs

    for line in rigs.describe():
        click.echo(line)


class Terminated(BaseException):
    """SIGTERM, raised in the main thread as Ctrl-C raises KeyboardInterrupt: the command's ``with`` blocks and
    ``finally`` clauses (temporary folders, all-or-nothing writes) clean up on the way out. A BaseException, so
    no ``except Exception`` on the way swallows it."""


def _terminate(number, frame) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # the process is ending: a second SIGTERM must not cut its clean-up
    raise Terminated


@contextlib.contextmanager
def _sigterm_raises():
    """Within: SIGTERM raises Terminated (in the main thread only, where Python runs signal handlers)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def main(argv: list[str] | None = None) -> int:
    """Entry point: runs the CLI, turns bad input into one line on stderr and exit status 2; Ctrl-C and SIGTERM
    into ``gazeexport: stopped`` and the shell's 128 + the signal's number (130, 143), after the command has
    cleaned up."""
    try:
        with _sigterm_raises():
            result = cli.main(args=argv, prog_name="gazeexport", standalone_mode=False)
    except (InputError, click.ClickException) as error:
        message = error.format_message() if isinstance(error, click.ClickException) else str(error)
        click.echo(f"gazeexport: error: {message}", err=True)
        return 2
    except click.exceptions.Abort:  # Ctrl-C (click turns KeyboardInterrupt into Abort): the shell's 128 + SIGINT
        click.echo("gazeexport: stopped", err=True)
        return 130
    except Terminated:
        click.echo("gazeexport: stopped", err=True)
        return 128 + signal.SIGTERM
    return result if isinstance(result, int) else 0


def run() -> None:
    """Console-script entry point."""
    sys.exit(main())
