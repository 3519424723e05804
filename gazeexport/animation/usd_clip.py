"""What a USD clip on the reference head plays, read back as a track, as clip.py reads a .glb.

The clip read is the one SkelAnimation the stage plays (the one a ``skel:animationSource`` names).
On a stage gazeexport writes for its reference head (.usda, .usdc, .usdz, the ``--anim-only``
layer, and a layer over one of those) it animates the joints ``Head/LeftEye`` and ``Head/RightEye``
and the reference head's blend shapes, as time samples (time code k at k / timeCodesPerSecond
seconds): the glTF clip's curves, read by clip.eyes_to_track. The stage must be Y-up with the head
and eyes resting unturned (when its Skeleton says how they rest). A layer over a user's character
(``--rig character.usd``) animates that character's own joints from their rest pose, so it is
refused in one line, as clip.py refuses a character's glTF copy.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pxr import Gf, Usd, UsdGeom, UsdSkel

from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.rig import EYE_JOINTS
from gazeexport.core.track import GazeTrack

from .clip import INSTEAD, eyes_to_track

SAME_CODE = 1e-6
"""Time codes closer than this are one sample (a layer over a character can hold 31 and 31 + 4e-15)."""
HEAD = "Head"
"""The reference head's root joint: its eye joints' tokens are ``Head/LeftEye`` and ``Head/RightEye``."""


def read_usd_clip(stage: Usd.Stage, path: Path) -> GazeTrack:
    """The track the opened ``stage`` of the file ``path`` plays (module docstring); InputError, one line
    saying why, for any other stage."""
    try:
        return _track(stage)
    except (ValueError, TypeError) as error:  # TypeError: a blocked (None) time sample
        raise InputError(f"{shown(path)}: not a gaze clip plot can read back: {error}; {INSTEAD}") from None


def _track(stage: Usd.Stage) -> GazeTrack:
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y:
        raise ValueError(f"the stage is {UsdGeom.GetStageUpAxis(stage)}-up, and the reference head Y-up")
    rate = stage.GetTimeCodesPerSecond()
    if not 0 < rate < float("inf"):
        raise ValueError(f"its timeCodesPerSecond is {rate:g}")
    skeleton, animation = _played(stage)
    joints = [str(token) for token in animation.GetJointsAttr().Get() or ()]
    eyes = {eye: f"{HEAD}/{eye}" for eye in EYE_JOINTS}
    missing = [token for token in eyes.values() if token not in joints]
    if missing:
        raise ValueError(
            f"{animation.GetPath()} animates no joint {', '.join(missing)} (a character's joints: "
            f"{', '.join(joints[:4]) or 'none'}{' ...' if len(joints) > 4 else ''})"
        )
    _check_rest(skeleton, [HEAD, *eyes.values()])
    rotations_attr, weights_attr = animation.GetRotationsAttr(), animation.GetBlendShapeWeightsAttr()
    codes = _distinct(rotations_attr.GetTimeSamples())
    if len(codes) < 2:
        raise ValueError(f"{animation.GetPath()}'s rotations have {len(codes)} time samples, not a clip")
    rotations = np.array([np.array(rotations_attr.Get(code), np.float64) for code in codes])  # (N, joints, 4) xyzw
    if rotations.shape[1:] != (len(joints), 4):
        raise ValueError(f"{animation.GetPath()}'s rotations are not one quaternion per joint at every time code")
    shapes = [str(token) for token in animation.GetBlendShapesAttr().Get() or ()]
    weights = np.array([np.array(weights_attr.Get(code), np.float64) for code in codes])
    if weights.shape != (len(codes), len(shapes)):
        raise ValueError(f"{animation.GetPath()}'s blendShapeWeights are not one per blend shape at every time code")
    return eyes_to_track(
        np.asarray(codes, np.float64) / rate,
        {eye: rotations[:, joints.index(token)] for eye, token in eyes.items()},
        {name: weights[:, k] for k, name in enumerate(shapes)},
    )


def _distinct(codes: list[float]) -> list[float]:
    """Time codes in order, those within SAME_CODE of the one before left out (one sample, not two)."""
    kept = []
    for code in codes:
        if not kept or code - kept[-1] > SAME_CODE:
            kept.append(code)
    return kept


def _played(stage: Usd.Stage) -> tuple[Usd.Prim, UsdSkel.Animation]:
    """(the prim whose skel:animationSource names it, the SkelAnimation it names): the one clip the stage
    plays; ValueError when it plays none or several (a stage of several characters)."""
    played = {}
    for prim in stage.TraverseAll():  # an --anim-only layer's Skeleton is an over
        if prim.HasAPI(UsdSkel.BindingAPI):
            for target in UsdSkel.BindingAPI(prim).GetAnimationSourceRel().GetTargets():
                played.setdefault(target, prim)
    if len(played) != 1:
        raise ValueError(f"{len(played)} SkelAnimations play in it, and in a clip on the reference head one")
    ((target, skeleton),) = played.items()
    prim = stage.GetPrimAtPath(target)
    if not prim or not prim.IsA(UsdSkel.Animation):
        raise ValueError(f"{skeleton.GetPath()}'s skel:animationSource {target} is no SkelAnimation")
    return skeleton, UsdSkel.Animation(prim)


def _check_rest(skeleton: Usd.Prim, tokens: list[str]) -> None:
    """ValueError unless the Skeleton playing the clip rests those joints unturned (nothing to check when it
    has no rest transforms, as the ``over`` of an ``--anim-only`` layer has none)."""
    if not skeleton.IsA(UsdSkel.Skeleton):
        return
    joints = [str(token) for token in UsdSkel.Skeleton(skeleton).GetJointsAttr().Get() or ()]
    rests = UsdSkel.Skeleton(skeleton).GetRestTransformsAttr().Get() or []
    if len(rests) != len(joints):
        return
    for token in tokens:
        if token in joints:
            rotation = np.array(Gf.Matrix4d(rests[joints.index(token)]).ExtractRotationMatrix())
            if not np.allclose(rotation, np.eye(3), atol=1e-6):
                raise ValueError(f"joint {token} rests turned, as a character's bones do")
