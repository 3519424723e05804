"""The ARKit shapes strategy: heads with no eye bones whose gaze is per-eye eyeLook* morph targets.

Found by name as the names strategy finds them (profiles with ``source = "names"`` and ``gaze.by =
"morphs"``). Each look shape is taken to turn its eye ``horizontal`` (In/Out) or ``vertical``
(Up/Down) degrees at weight 1, and the eyes are kept within those angles. Look shapes are not
trusted by their names alone: when the scene can read its geometry (glTF, shapes.py), the
mapping is refused if no look target moves an eyeball vertex (lids and skin only), unless
``--lids-only`` asks for the lids' follow of the gaze.
"""

from __future__ import annotations

from gazeexport.core.errors import InputError

from .names import Names
from .types import Gaze, GazeBy, MorphDrive


class ArkitShapes(Names):
    """A names profile whose gaze drives its ``eyeLook*`` channels (the module docstring)."""

    def gaze(self) -> Gaze:
        profile = self.profile
        h, v = float(profile.gaze["horizontal"]), float(profile.gaze["vertical"])
        return Gaze(
            GazeBy.MORPHS,
            {"outward": (h, h), "inward": (h, h), "up": (v, v), "down": (v, v)},
            f"look shapes taken to turn the eyes {h:g} deg sideways and {v:g} deg up or down at weight 1, eyes kept "
            "within those angles",
            tuple(c for c in (*profile.morphs, *profile.morph_patterns) if c.startswith("eyeLook")),
        )

    def look_note(self, drives: list[MorphDrive], source: str, lids_only: bool) -> str | None:
        """What the look targets move (None when the scene cannot read its geometry); InputError when they
        move no eyeball vertex (no eye joint turns the eyeballs either), unless ``lids_only``."""
        scene = self.scene
        if scene.shapes is None:
            return None
        verdict = scene.shapes.look_verdict([(d.node, d.target) for d in drives], [i for i, _ in scene.candidates()])
        if verdict.moved is False and lids_only:
            return (
                f"lids only (--lids-only): the eyeLook* morph targets move no vertex of the eyeballs "
                f"({', '.join(verdict.eyeballs)}), so the eyes stay still; they drive the lids' follow of the gaze, "
                "and the blinks play"
            )
        if verdict.moved is False:
            raise InputError(
                f"{source}: the eyeLook* morph targets move no vertex of the eyeballs ({', '.join(verdict.eyeballs)}; "
                "they move only the lids and skin) and no eye joint turns them, so the eyes would stare ahead; name "
                "the eye bones with --map LeftEye=NODE --map RightEye=NODE, add eye joints or look shapes that move "
                "the eyeballs, or animate only the blinks and the lids' follow with --lids-only"
            )
        return verdict.note
