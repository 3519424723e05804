"""The Python API: what the command line does, as four functions (re-exported by ``gazeexport``).

    import gazeexport
    clip = gazeexport.sample("MMHMM", duration_s=10.0, seed=0)         # clip.track: the GazeTrack
    gazeexport.write(clip, "clip.glb", formats="glb,usda")             # the bytes `gazeexport sample` writes
    gazeexport.write(gazeexport.read_track("gaze.csv"), "me_gaze.glb", rig="me.glb", log=print)  # your character

Errors are gazeexport.core.errors.InputError with the command line's one-line messages; outputs are written
to temporary names and renamed, never over an input, as the commands do.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from gazeexport.core.direction import Direction
from gazeexport.core.rates import ANIMATION_FPS
from gazeexport.core.track import GazeTrack

if TYPE_CHECKING:
    from gan.sampling import Sampled


def sample(
    ocean: str,
    duration_s: float = 30.0,
    seed: int = 0,
    model: str | None = None,
    loop: bool = False,
    direction: Direction | None = None,
) -> Sampled:
    """A duration_s clip (gan.sampling.Sampled: ``track`` at 60 Hz, the code's label and model) for an OCEAN
    code (five of L, M, H, ?), as ``gazeexport sample`` makes it: ``model`` a shipped set's name (default
    ``events``), a checkpoint folder or one checkpoint; ``direction`` look-at targets and art direction
    (gazeexport.core.direction). The same arguments give the same clip."""
    from gan.sampling import sample_code

    return sample_code(ocean, duration_s, seed, model, loop, direction or Direction())


def read_track(path: str | Path) -> GazeTrack:
    """A track CSV (docs/formats.md, "The track CSV") as a GazeTrack."""
    from gazeexport.core.track import read_track_csv

    return read_track_csv(Path(path))


def write(
    clip: GazeTrack | Sampled,
    output: str | Path,
    rig: str | Path = "reference",
    *,
    formats: str | None = None,
    profile: str = "auto",
    maps: Sequence[str] = (),
    fps: float = ANIMATION_FPS,
    focus_m: float = 1.5,
    smooth: bool | None = None,
    force: bool = False,
    log: Callable[[str], None] | None = None,
) -> list[Path]:
    """Write a track, or a clip from ``sample``, as ``gazeexport export`` and ``sample`` would: to ``output``
    (its suffix names the format; ``formats`` "glb,usda,csv" writes several beside it) on a built-in rig or a
    character file given as ``rig`` (with ``profile`` and CHANNEL=NAME ``maps``); ``fps`` frames per second,
    both eyes converging ``focus_m`` metres ahead, ``smooth`` the saccade-preserving filter (False: follow the
    track exactly; None: on for a track, off for a clean model's clip, as ``sample`` does). ``log`` receives
    what the command would print. The paths written."""
    from gazeexport import jobs

    track = clip if isinstance(clip, GazeTrack) else clip.track
    if smooth is None:
        smooth = isinstance(clip, GazeTrack) or not clip.clean
    character = jobs.CharacterChoice(str(rig), profile, tuple(maps))
    outputs = jobs.Outputs(Path(output), formats, force)
    return jobs.write_track(track, character, outputs, jobs.Motion(fps, focus_m, smooth), log or (lambda line: None))
