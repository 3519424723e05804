"""Which joint turns the head (``--head``): the profile's ``Head`` joint, or the node ``--map Head=NODE`` names.

The head is optional: a character without one still gets its eyes and blinks, and only ``--head``
needs it. A node found is the head only when turning it carries the eyes: a joint or plain node
(not a skinned mesh's, whose transform glTF ignores) that is an ancestor of both eye joints, or,
for eyes turned by morph targets, of every mesh holding them or among their skins' joints. The eye
rotations stay relative to the head's, so the eyes compose with its turn with no change.
"""

from __future__ import annotations

from dataclasses import dataclass

from gazeexport.core.errors import InputError

from .eyes import joint_candidates
from .scene import Scene
from .types import MorphDrive, Strategy

HEAD = "Head"  # the channel: profiles' [joints] / [joint_patterns] key and --map's name
HINT = "name it with --map Head=NODE"


@dataclass(frozen=True)
class HeadJoint:
    """``node``: the scene node that turns the head, or None; ``note``: the report's line on it;
    ``problem``: why there is none, with what to do (empty when found)."""

    node: int | None
    note: str
    problem: str = ""


def head_joint(
    strategy: Strategy, scene: Scene, eyes: dict[str, int], looks: list[MorphDrive], maps: dict[str, str]
) -> HeadJoint:
    """The head joint for ``eyes`` (side -> eye joint node; empty when morph targets ``looks`` turn the
    eyes); InputError only for a ``--map Head`` that names no node or a node that cannot be the head."""
    hits, how = joint_candidates(strategy, scene, HEAD, maps)
    carried = [eyes[side] for side in sorted(eyes)] or sorted({d.node for d in looks})
    heads = [i for i in dict.fromkeys(hits) if not scene.nodes[i].skinned and _carries(scene, i, carried)]
    if len(heads) == 1:
        return HeadJoint(heads[0], f"{HEAD}: node {scene.nodes[heads[0]].name!r} (turned by --head)")
    if len(heads) > 1:
        names = ", ".join(repr(scene.nodes[i].name) for i in heads)
        problem = f"several nodes could be the head ({names}); {HINT}"
    elif hits:
        problem = f"{scene.nodes[hits[0]].name!r} ({how}) is no joint above the eyes, so it would not carry them"
        if HEAD in maps:
            raise InputError(f"{problem}; name the head joint, an ancestor of the eyes")
        problem += f"; {HINT}"
    else:
        problem = f"no head joint found ({how}); {HINT}"
    return HeadJoint(None, f"{HEAD}: none, so --head cannot turn it: {problem}", problem)


def _carries(scene: Scene, head: int, nodes: list[int]) -> bool:
    """Whether turning ``head`` moves every one of ``nodes``: each is below it, or a skinned mesh bound to it."""
    if not nodes:
        return False
    return all(head in scene.ancestors(n)[1:] or head in scene.nodes[n].skin_joints for n in nodes)
