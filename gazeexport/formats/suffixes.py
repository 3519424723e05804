"""The one registry of file extensions: which format a suffix is, and which commands take it.

Output formats are named without the dot (``--format glb,usda``), files by their suffix.
"""

from __future__ import annotations

from pathlib import Path

from gazeexport.core.errors import InputError

GLTF_CONTAINERS = {".glb": "glb", ".vrm": "glb", ".gltf": "gltf"}
"""glTF suffixes and their container: GLB binary (.glb, .vrm) or JSON with separate files (.gltf)."""
USD = frozenset({".usd", ".usda", ".usdc", ".usdz"})
CHARACTERS = frozenset(GLTF_CONTAINERS) | USD
"""What ``--rig`` takes as the user's own character file."""
VRMA = ".vrma"
"""VRM Animation (VRMC_vrm_animation-1.0): a GLB holding only an animation, for VRM runtimes."""
VALIDATED = frozenset(GLTF_CONTAINERS) | {VRMA} | USD
"""What ``gazeexport validate`` checks."""

OUTPUT_FORMATS = ("glb", "gltf", "usda", "usdc", "usdz", "csv", "vrma")
"""What the writers write for a built-in rig, in the order help texts list them."""
TRACK_ONLY = frozenset({"csv"})
"""Formats that need only the track (no animation is computed for them)."""
ANIM_ONLY = frozenset({"usda", "usdc", "usdz"})
"""Formats that can hold an animation-only layer."""


def suffix(path: Path | str) -> str:
    """A path's suffix, lower case, with its dot ('' for none)."""
    return Path(path).suffix.lower()


def same_container(path: Path | str) -> set[str]:
    """The suffixes a copy of the character file ``path`` may be written as (same kind of file)."""
    if suffix(path) in USD:
        return set(USD)
    return {s for s, container in GLTF_CONTAINERS.items() if container == GLTF_CONTAINERS[suffix(path)]}


def known_outputs() -> str:
    """The output suffixes, for messages and help: '.glb, .gltf, ...'."""
    return ", ".join(f".{fmt}" for fmt in OUTPUT_FORMATS)


def output_paths(output: Path, formats: list[str] | None) -> dict[str, Path]:
    """format -> path: the format from -o's extension, or each of ``formats`` beside it."""
    output = Path(output)
    if not formats:
        fmt = output.suffix.lower().lstrip(".")
        if fmt not in OUTPUT_FORMATS:
            raise InputError(
                f"unknown output extension {output.suffix or '(none)'!r} for {output}; known: {known_outputs()}"
            )
        return {fmt: output}
    unknown = [f for f in formats if f not in OUTPUT_FORMATS]
    if unknown:
        raise InputError(f"unknown format {unknown[0]!r}; known: {known_outputs()}")
    stem = output.with_suffix("") if output.suffix.lower().lstrip(".") in OUTPUT_FORMATS else output
    return {fmt: stem.with_name(f"{stem.name}.{fmt}") for fmt in dict.fromkeys(formats)}
