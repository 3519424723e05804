"""Rigs the tool can animate, by name. ``reference`` is the built-in head (rigs/reference_head.py)."""

from __future__ import annotations

import functools

from gazeexport.core.errors import InputError
from gazeexport.core.rig import Rig

from .reference_head import build_reference_head

BUILT_IN = {"reference": build_reference_head}


def load_rig(name: str) -> Rig:
    """The rig called ``name``; InputError lists the known names otherwise."""
    try:
        return BUILT_IN[name]()
    except KeyError:
        raise InputError(f"unknown rig {name!r}; known rigs: {', '.join(BUILT_IN)}") from None


@functools.cache
def shared_rig(name: str) -> Rig:
    """The rig called ``name`` as ``load_rig`` builds it, built once per process and shared by every caller
    (a batch worker's clips, the page's): its arrays are read-only. InputError as ``load_rig``."""
    rig = load_rig(name)
    for mesh in rig.meshes:
        for primitive in mesh.primitives:
            arrays = (primitive.positions, primitive.normals, primitive.indices, primitive.joint)
            for array in (*arrays, *primitive.targets.values()):
                array.setflags(write=False)
    return rig


def describe() -> list[str]:
    """What ``gazeexport rigs`` prints: each built-in rig's joints, meshes and ranges, then the profiles."""
    from .profile import load_profiles  # the profiles are read only here and for a character file

    lines = []
    for name in BUILT_IN:
        rig = load_rig(name)
        lines.append(f"{name}: joints {', '.join(j.name for j in rig.joints)}")
        for mesh in rig.meshes:
            lines.append(
                f"  mesh {mesh.name}: {len(mesh.primitives)} primitives, morph targets: "
                f"{', '.join(mesh.target_names) or 'none'}"
            )
        lines.append(
            f"  pupil {rig.pupil_range_mm[0]:g}-{rig.pupil_range_mm[1]:g} mm; lids follow up to "
            f"{rig.look_pitch_deg:g} deg of pitch"
        )
    lines.append("profiles for --rig CHARACTER (rigs/profiles; --profile auto tries them in this order):")
    for name, profile in load_profiles().items():
        channels = sorted({*profile.joints, *profile.joint_patterns, *profile.morphs, *profile.morph_patterns})
        lines.append(f"  {name}: {profile.family}; gaze by {profile.gaze_by}; channels {', '.join(channels)}")
    return lines
