"""How many prims a USD stage could compose to, counted on its layers before OpenUSD composes them.

A few small layers can compose to billions of prims: a prim with two references to a layer whose prim
has two references to the next, and so on, doubles the count per layer (22 layers of 100 bytes made
4 million prims, 5 GiB and an abort inside OpenUSD). So the count is bounded from the layers that
``usd_files.open_layers`` opened with Sdf alone, and a stage over the limit is refused unopened.

The bound, for a prim path in a layer stack (a layer and its sublayers, strongest first): 1 for the
prim, plus the bound of each child named in any layer of the stack (a name once, as composition
merges them), plus each variant's children (every variant, not only the selected one), plus, for each
reference and payload of the prim in any layer of the stack, the bound of its target in the target's
layer stack less 1 (the target prim is the referencing prim; an empty asset path: this stack; no prim
path: the layer's defaultPrim), plus, alike, for each inherit and specialize, the bound of its path in
this stack and in the stage's root stack (where the implied class opinions of referenced assets are
strongest). Counting every arc in full makes it an
upper bound of what OpenUSD composes for references, payloads, sublayers and variants. A cycle of arcs
(a prim referencing its ancestor, layers referencing each other) is an ArcCycle: OpenUSD reports it as
a composition error and composes part of it before it drops the arc that closes it. Each (stack, path)
is counted once and without recursion, so the work is linear in the layers' prim specs and arcs, and it
stops once the count passes the limit.
"""

from __future__ import annotations

from pxr import Sdf


class ArcCycle(Exception):
    """The layers' composition arcs form a cycle; the message names a prim on it (its layer and path)."""


def composed_prims_bound(root: Sdf.Layer, limit: int) -> int:
    """An upper bound of the prims a stage opened on ``root`` composes to (module docstring), or ``limit + 1``
    once it is known to pass ``limit``; ArcCycle when its arcs form a cycle. Layers are found among those Sdf
    holds open (usd_files.open_layers); one it does not hold counts nothing, as OpenUSD cannot compose it
    either."""
    return _Bound(root, limit).total()


class _Bound:
    """One count: a memo of (stack, path) -> bound, filled depth first with an explicit stack."""

    def __init__(self, root: Sdf.Layer, limit: int):
        self.limit = limit
        self.root = self._stack(root)
        self.memo: dict[tuple[tuple[str, ...], str], int] = {}

    def total(self) -> int:
        top = Sdf.Path.absoluteRootPath
        return min(
            sum(self._count((self.root, top.AppendChild(name))) for name in self._names(self.root, top)), self.limit + 1
        )

    def _count(self, start: tuple[tuple[str, ...], Sdf.Path]) -> int:
        """The bound of one (stack, path), counting what it depends on first."""
        pending, open_nodes = [(start, None)], set()
        while pending:
            node, parts = pending.pop()
            key = self._key(node)
            if key in self.memo:
                continue
            if parts is None and key in open_nodes:
                raise ArcCycle(f"{Sdf.Layer.Find(node[0][0]).realPath or node[0][0]} {node[1]}")
            if parts is None:  # first visit: come back once everything it depends on is counted
                parts = self._parts(*node)
                open_nodes.add(key)
                pending.append((node, parts))
                pending.extend((part, None) for part, _ in parts if self._key(part) not in self.memo)
                continue
            open_nodes.discard(key)
            # an arc's target prim is the referencing prim itself: it adds its descendants
            total = 1 + sum(self.memo[self._key(part)] - arc for part, arc in parts)
            self.memo[key] = min(total, self.limit + 1)
        return self.memo[self._key(start)]

    @staticmethod
    def _key(node: tuple[tuple[str, ...], Sdf.Path]) -> tuple[tuple[str, ...], str]:
        return node[0], str(node[1])

    def _parts(self, stack: tuple[str, ...], path: Sdf.Path) -> list[tuple[tuple[tuple[str, ...], Sdf.Path], int]]:
        """What the prim at ``path`` in ``stack`` holds, each as (node, 1 for an arc's target else 0): its
        children (by name, and each variant's), and the targets of its arcs, one entry per arc."""
        parts = [((stack, path.AppendChild(name)), 0) for name in self._names(stack, path)]
        for identifier in stack:
            spec = _layer(identifier).GetPrimAtPath(path)
            if spec is None:
                continue
            for variant_set in spec.variantSets.values():
                for variant in variant_set.variants.values():
                    inner = variant.primSpec
                    parts += [(((identifier,), inner.path.AppendChild(name)), 0) for name in inner.nameChildren.keys()]
                    parts += [(target, 1) for target in self._arcs(identifier, stack, inner)]
            parts += [(target, 1) for target in self._arcs(identifier, stack, spec)]
        return parts

    def _arcs(self, identifier: str, stack: tuple[str, ...], spec) -> list[tuple[tuple[str, ...], Sdf.Path]]:
        """The targets of a prim spec's references, payloads, inherits and specializes."""
        targets = []
        for arc in (*spec.referenceList.GetAddedOrExplicitItems(), *spec.payloadList.GetAddedOrExplicitItems()):
            if arc.assetPath:
                layer = Sdf.Layer.Find(Sdf.ComputeAssetPathRelativeToLayer(_layer(identifier), arc.assetPath))
                if layer is None:
                    continue
                target_stack = self._stack(layer)
            else:
                layer, target_stack = _layer(identifier), stack
            path = arc.primPath if not arc.primPath.isEmpty else _default_prim(layer)
            if path is not None and path.IsPrimPath():
                targets.append((target_stack, path))
        for path in (*spec.inheritPathList.GetAddedOrExplicitItems(), *spec.specializesList.GetAddedOrExplicitItems()):
            if path.IsPrimPath():
                targets += [(stack, path)] + ([(self.root, path)] if self.root != stack else [])
        return targets

    def _names(self, stack: tuple[str, ...], path: Sdf.Path) -> list[str]:
        """The children's names at ``path`` in any layer of the stack, each once."""
        names: dict[str, None] = {}
        for identifier in stack:
            layer = _layer(identifier)
            if path == Sdf.Path.absoluteRootPath:
                names.update(dict.fromkeys(layer.rootPrims.keys()))
            elif (spec := layer.GetPrimAtPath(path)) is not None:
                names.update(dict.fromkeys(spec.nameChildren.keys()))
        return list(names)

    def _stack(self, layer: Sdf.Layer) -> tuple[str, ...]:
        """The layer and its sublayers, strongest first, each once (layers Sdf does not hold left out)."""
        order, pending, seen = [], [layer], set()
        while pending:
            current = pending.pop()
            if current.identifier in seen:
                continue
            seen.add(current.identifier)
            order.append(current.identifier)
            subs = [Sdf.Layer.Find(Sdf.ComputeAssetPathRelativeToLayer(current, p)) for p in current.subLayerPaths]
            pending.extend(reversed([sub for sub in subs if sub is not None]))
        return tuple(order)


def _layer(identifier: str) -> Sdf.Layer:
    return Sdf.Layer.Find(identifier)


def _default_prim(layer: Sdf.Layer) -> Sdf.Path | None:
    """The path of the layer's defaultPrim, or None when it names none."""
    return Sdf.Path.absoluteRootPath.AppendChild(layer.defaultPrim) if layer.defaultPrim else None
