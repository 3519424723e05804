"""A user's character file as a rig: load it, map it, and write a copy of it with the gaze added.

``--rig avatar.glb`` (also .vrm, .gltf) gives a copy of the file with one more animation;
``--rig character.usda`` (also .usd, .usdc, .usdz) gives an animation layer over it
(gazeexport.retarget.usd_asset). The output has the input's kind: .glb/.vrm from a GLB-based
file, .gltf from a .gltf, a USD layer from a USD stage.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from gazeexport.core.errors import InputError
from gazeexport.core.files import check_regular
from gazeexport.core.limits import MAX_ASSET_FILE_BYTES
from gazeexport.formats.gltf_files import linked_paths
from gazeexport.formats.suffixes import CHARACTERS, USD, same_container, suffix

from ..animation.animate import Behaviour, check_focus
from . import gltf_asset
from .mapping import Character, character_for
from .mapping.scene import Scene
from .motion import retarget

VRM_EXTENSIONS = frozenset({"VRM", "VRMC_vrm"})


@dataclass(frozen=True)
class Avatar:
    """A loaded character file: the parsed asset, its Scene and the Character mapped onto it."""

    path: Path
    asset: object
    scene: Scene
    character: Character

    @property
    def is_usd(self) -> bool:
        return suffix(self.path) in USD

    @property
    def is_vrm(self) -> bool:
        """The file declares a VRM model (VRM 0.x's or VRM 1.0's document extension)."""
        return bool(VRM_EXTENSIONS & set(self.scene.extensions))

    def output_suffixes(self) -> set[str]:
        """What the copy may be called: the same kind of file, and .vrm only for a VRM character."""
        allowed = same_container(self.path)
        return allowed if self.is_vrm else allowed - {".vrm"}

    def default_output(self, label: str) -> Path:
        """``<avatar stem>_<label>`` in the current folder: the avatar's suffix, .usda (a layer) for USD."""
        return Path(f"{self.path.stem}_{label}{'.usda' if self.is_usd else self.path.suffix.lower()}")

    def input_files(self) -> tuple[Path, ...]:
        """The files the character is made of, which no output may replace: the file itself and, for
        glTF, the buffers and images its URIs name; for USD, every layer the stage composes and every
        file its asset paths resolve to (gazeexport.formats.usd.stage_files)."""
        if self.is_usd:
            from gazeexport.formats.usd import stage_files  # OpenUSD only for USD characters

            return (self.path, *stage_files(self.asset.stage))
        return (self.path, *linked_paths(self.path, self.asset.document))


def is_avatar(value: str) -> bool:
    """Whether a --rig value names a character file (by extension) rather than a built-in rig."""
    return suffix(value) in CHARACTERS


def load_avatar(
    path: Path,
    profile: str = "auto",
    maps: dict[str, str] | None = None,
    character: str | None = None,
    lids_only: bool = False,
) -> Avatar:
    """Read and map a character file (``character``: the node or prim, by name or USD path, that
    holds the one to animate when the file has several); InputError (one line) if it is unsafe,
    broken or has no eyes (``lids_only``: look shapes that move no eyeball are accepted, for blinks
    and the lids' follow of the gaze)."""
    path = Path(path)
    check_regular(path, "character file", MAX_ASSET_FILE_BYTES)  # a FIFO or device is refused before reading
    if suffix(path) in USD:
        return _load_usd(path, profile, maps, character, lids_only)
    asset = gltf_asset.read_asset(path)
    scene = gltf_asset.scene_of(asset)
    if character is not None:
        scene = scene.character(character)
    mapped = character_for(scene, profile, maps, source=path.name, lids_only=lids_only)
    return Avatar(path, asset, scene, replace(mapped, report=(*asset.notes, *mapped.report)))


def _load_usd(
    path: Path, profile: str, maps: dict[str, str] | None, chosen: str | None, lids_only: bool = False
) -> Avatar:
    """The one Skeleton of the stage whose eyes the profile finds (under the prim ``chosen``)."""
    from . import usd_asset  # OpenUSD only for USD characters

    found, errors = [], []
    characters = usd_asset.read_usd_characters(path)
    if chosen is not None:
        skeletons = [c for c, _ in characters]
        characters = [(c, scene) for c, scene in characters if _under(c.skeleton, chosen)]
        if not characters:
            raise InputError(
                f"--character {chosen}: no Skeleton at or under a prim of that name or path (skeletons: "
                f"{', '.join(str(c.skeleton) for c in skeletons)})"
            )
    for character, scene in characters:
        try:
            mapped = character_for(scene, profile, maps, f"{path.name} {character.skeleton}", lids_only)
        except InputError as error:
            errors.append(error)
            continue
        if character.existing_animation is not None:
            note = (
                f"animation source: {character.existing_animation} goes on playing: the new animation carries its "
                "joints and "
                "blend shapes too (the eyes and the driven shapes take the gaze)"
            )
            mapped = replace(mapped, report=(*mapped.report, note))
        found.append(Avatar(path, character, scene, mapped))
    if not found:
        raise errors[0]
    if len(found) > 1:
        raise InputError(
            f"{path}: several skeletons have eyes; choose one with --character "
            f"{' or '.join(str(a.asset.skeleton) for a in found)}"
        )
    return found[0]


def _under(skeleton, chosen: str) -> bool:
    """Whether ``chosen`` is the Skeleton's prim path or a path above it, or the name of a prim on that path."""
    prefixes = skeleton.GetPrefixes()
    return any(str(p) == chosen or p.name == chosen for p in prefixes)


def avatar_files(
    avatar: Avatar, behaviour: Behaviour, output: Path, focus_m: float = 1.5, flatten: bool = False
) -> dict[Path, bytes]:
    """The output files: the character with the baked behaviour (gazeexport.animation.animate.bake) as one
    animation named after
    ``output`` (glTF), or the animation layer over it (USD; ``flatten``: composed into one file).
    Writing them with ``write_files(..., inputs=avatar.input_files())`` keeps the character's own
    files from being replaced."""
    if output.suffix.lower() == ".vrm" and not avatar.is_vrm:
        raise InputError(
            f"{output.name}: {avatar.path.name} is no VRM model (no VRM or VRMC_vrm extension), so its copy is not a "
            f".vrm; write it as {' or '.join(sorted(avatar.output_suffixes()))}"
        )
    if output.suffix.lower() not in avatar.output_suffixes():
        raise InputError(
            f"a {avatar.path.suffix} character is written as {' or '.join(sorted(avatar.output_suffixes()))}, not "
            f"{output.suffix or '(no extension)'}"
        )
    check_focus(focus_m)
    curves = retarget(behaviour, avatar.character, avatar.scene, focus_m)
    if avatar.is_usd:
        from . import usd_asset

        return usd_asset.layer_files(avatar.asset, avatar.scene, avatar.character, curves, output, flatten)
    return gltf_asset.add_animation(avatar.asset, avatar.scene, curves, output, name=output.stem)
