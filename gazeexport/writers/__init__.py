"""Output formats by file extension: each turns (track, curves, rig) into named file contents.

Writers never recompute animation: glTF and USD read Curves + Rig; CSV writes the GazeTrack;
VRM Animation reads the rig-free Behaviour (``behaviour``: gazeexport.animation.animate.bake's, baked once
per export by the job, the same frames the Curves were made from). ``anim_only`` (USD only): write just
the animation layer (gazeexport.writers.usd). Each writer imports its library (pygltflib,
OpenUSD) when it runs, so a command pays only for the formats it writes.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Protocol

from gazeexport.core.curves import Curves
from gazeexport.core.rig import Rig
from gazeexport.core.track import GazeTrack, track_csv_bytes

if TYPE_CHECKING:
    from gazeexport.animation.animate import Behaviour


class Writer(Protocol):
    """What every writer is called with; it returns file path -> bytes."""

    def __call__(
        self,
        path: Path,
        track: GazeTrack,
        curves: Curves | None,
        rig: Rig,
        anim_only: bool = False,
        behaviour: Behaviour | None = None,
    ) -> dict[Path, bytes]: ...


def _glb(path, track, curves, rig, anim_only=False, behaviour=None):
    from .gltf import glb_bytes

    return {path: glb_bytes(curves, rig, name=path.stem)}


def _gltf(path, track, curves, rig, anim_only=False, behaviour=None):
    from .gltf import gltf_files

    bin_path = path.with_suffix(".bin")
    document, blob = gltf_files(curves, rig, bin_path.name, name=path.stem)
    return {bin_path: blob, path: document}


def _usd(path, track, curves, rig, anim_only=False, behaviour=None):
    from .usd import usd_bytes

    return {path: usd_bytes(path, curves, rig, anim_only)}


def _csv(path, track, curves, rig, anim_only=False, behaviour=None):
    return {path: track_csv_bytes(track)}


def _vrma(path, track, curves, rig, anim_only=False, behaviour=None):
    from .vrma import vrma_bytes

    if behaviour is None:
        raise ValueError("a .vrma is written from the baked Behaviour")
    return {path: vrma_bytes(behaviour, name=path.stem)}


WRITERS: dict[str, Writer] = {
    "glb": _glb,
    "gltf": _gltf,
    "usda": _usd,
    "usdc": _usd,
    "usdz": _usd,
    "csv": _csv,
    "vrma": _vrma,
}
"""One writer per output format of gazeexport.formats.suffixes.OUTPUT_FORMATS."""
