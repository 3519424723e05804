"""Look at a glTF character's morph targets before trusting their names.

An ARKit-named head may carry ``eyeLook*`` targets that move only the lids and the skin round
the eyes while its eyeballs are separate meshes with no targets and no eye joint: driving the
shapes by name would move the lids and leave the eyeballs staring ahead. ``GltfShapes`` reads
the look targets' POSITION deltas and says whether any of them moves an eyeball vertex.

The eyeballs are found by name, the way the test clients find pupils (a material called
``PupilLeft`` ...): a mesh primitive is part of an eyeball when its material's name, its
mesh's name or its node's name contains ``pupil``, ``iris``, ``sclera``, ``cornea``,
``eyeball`` or ``eye`` (not ``eyelash``, ``eyebrow``, ``eyelid``, ``eyeliner``, ``eyeshadow``,
``eye socket``, ``eyebag``, ``eye occlusion``, ``eyeAO``, with or without a separator). A vertex
is moved when a target's delta there is longer than 1/1000 of that primitive's size (the
diagonal of its POSITION bounds). A ``KHR_draco_mesh_compression`` primitive keeps its morph
targets as plain accessors (the extension compresses the base attributes), so those are read
without decoding Draco, its size taken from the POSITION accessor's min and max. An
``EXT_meshopt_compression`` bufferView that an accessor read here lives in is decoded
(gazeexport.formats.meshopt, in memory; the file is never rewritten) and read as a plain one;
quantized positions and deltas (``KHR_mesh_quantization``) share one space, so the 1/1000 rule
holds in it. When the look deltas have no data outside a Draco stream, a meshopt view cannot be
decoded (``KHR_meshopt_compression``, a broken stream), or no eyeball is found, the shapes cannot
be judged and their names are trusted, with a note saying so.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.formats.accessors import AccessorReader, UndecodableView
from gazeexport.formats.gltf_files import buffer_data

EYE_PART = re.compile(
    r"pupil|iris|sclera|cornea|eyeball|eye(?![ _.-]?(lash|brow|lid|liner|shadow|socket|bag|occlusion|ao(?![a-z])))",
    re.IGNORECASE,
)
MOVED_FRACTION = 1e-3  # of an eyeball primitive's size: a smaller delta is float noise, not a turn


@dataclass(frozen=True)
class LookVerdict:
    """``moved``: True (the look targets move eyeball vertices), False (they move none) or None
    (the file cannot tell: no eyeball found, or compressed geometry); ``note``: what was seen;
    ``eyeballs``: the eyeball parts found, as ``node:material`` labels."""

    moved: bool | None
    note: str
    eyeballs: tuple[str, ...] = ()


@dataclass
class GltfShapes:
    """A glTF asset's morph-target geometry, read on demand (gltf_asset.GltfAsset)."""

    asset: object
    _reader: AccessorReader | None = field(default=None, repr=False)

    def look_verdict(self, pairs: list[tuple[int, int]], nodes: list[int]) -> LookVerdict:
        """Whether the targets ``pairs`` ((node index, target index)) move any eyeball vertex of
        the mesh nodes ``nodes`` (the character's candidates)."""
        doc = self.asset.document
        meshes, materials = doc.get("meshes", []), doc.get("materials", [])
        parts = []  # (node, primitive, label)
        for index in nodes:
            node = doc["nodes"][index]
            if node.get("mesh") is None:
                continue
            mesh = meshes[node["mesh"]]
            for p, primitive in enumerate(mesh.get("primitives", [])):
                material = primitive.get("material")
                known = (
                    isinstance(material, int)
                    and 0 <= material < len(materials)
                    and isinstance(materials[material], dict)
                )
                material_name = str(materials[material].get("name", "")) if known else ""
                names = (material_name, str(mesh.get("name", "")), str(node.get("name", "")))
                if any(EYE_PART.search(n) for n in names):
                    label = f"{node.get('name', f'node{index}')}:{material_name or f'primitive {p}'}"
                    parts.append((index, p, label))
        if not parts:
            return LookVerdict(
                None,
                "look shapes not inspected: no eyeball found by name (no pupil / iris / sclera / eye material, mesh "
                "or node), so the shapes are trusted to turn the eyes",
            )
        labels = tuple(label for _, _, label in parts)
        compressed = self._compressed()
        if compressed:
            return LookVerdict(
                None,
                f"look shapes not inspected: the geometry is compressed ({compressed}), so the shapes are trusted to "
                "turn the eyes",
                labels,
            )
        try:
            return self._inspect(pairs, parts, labels)
        except UndecodableView as error:
            return LookVerdict(
                None, f"look shapes not inspected: {error}, so the shapes are trusted to turn the eyes", labels
            )

    def _inspect(self, pairs: list[tuple[int, int]], parts: list[tuple[int, int, str]], labels: tuple[str, ...]):
        doc = self.asset.document
        meshes = doc.get("meshes", [])
        targets_by_node: dict[int, list[int]] = {}
        for node, target in pairs:
            targets_by_node.setdefault(node, []).append(target)
        moved = total = 0
        for node, p, _ in parts:
            primitive = meshes[doc["nodes"][node]["mesh"]]["primitives"][p]
            position = primitive.get("attributes", {}).get("POSITION")
            if not isinstance(position, int):
                continue
            draco = "KHR_draco_mesh_compression" in (primitive.get("extensions") or {})
            count, size = self._rest(position, draco)
            total += count
            hit = np.zeros(count, bool)
            targets = primitive.get("targets") or []
            for target in targets_by_node.get(node, ()):
                delta = targets[target].get("POSITION") if target < len(targets) else None
                if not isinstance(delta, int):
                    continue
                accessor = doc["accessors"][delta]
                if draco and "bufferView" not in accessor and "sparse" not in accessor:
                    return LookVerdict(
                        None,
                        "look shapes not inspected: the eyeballs' look deltas are inside KHR_draco_mesh_compression "
                        "data (not decoded), so the shapes are trusted to turn the eyes",
                        labels,
                    )
                values = self._values(delta)
                if len(values) == count:
                    hit |= np.linalg.norm(values, axis=1) > MOVED_FRACTION * size
            moved += int(hit.sum())
        if moved:
            return LookVerdict(
                True, f"look shapes inspected: they move {moved} of the {total} eyeball vertices", labels
            )
        return LookVerdict(False, f"look shapes inspected: they move none of the {total} eyeball vertices", labels)

    def _compressed(self) -> str:
        """A compression whose data cannot be decoded here: KHR_meshopt_compression (any view may be)."""
        used = self.asset.document.get("extensionsUsed") or []
        return "KHR_meshopt_compression" if "KHR_meshopt_compression" in used else ""

    def _rest(self, position: int, draco: bool) -> tuple[int, float]:
        """(vertex count, size) of a primitive: its POSITION bounds' diagonal. A Draco-compressed
        primitive's positions are not decoded: its accessor's min and max (glTF requires them) serve."""
        accessor = self.asset.document["accessors"][position]
        if draco:
            low, high = accessor.get("min"), accessor.get("max")
            if not (isinstance(low, list) and isinstance(high, list) and len(low) == len(high)):
                return int(accessor["count"]), 0.0
            return int(accessor["count"]), float(np.linalg.norm(np.subtract(high, low, dtype=float)))
        rest = self._values(position)
        return len(rest), float(np.linalg.norm(rest.max(axis=0) - rest.min(axis=0))) if len(rest) else 0.0

    def _values(self, accessor: int) -> np.ndarray:
        doc = self.asset.document
        if self._reader is None:
            count = len(doc.get("buffers", []))
            self._reader = AccessorReader(
                doc, [buffer_data(self.asset.path, doc, i, self.asset.bin_chunk) for i in range(count)]
            )
        try:
            return self._reader.floats(accessor)
        except UndecodableView:
            raise
        except ValueError as error:
            raise InputError(f"{shown(self.asset.path)}: {error}") from None
