"""The house: every import points down a layer, no module imports itself round a circle, and
the commands that need no heavy library do not load one."""

import ast
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gazeexport", "gan", "rigs")
LAYERS = {  # layer -> module prefixes (the longest matching prefix decides)
    "core": ("gazeexport.core",),
    "formats": ("gazeexport.formats",),
    # the learning side, in layers of its own: data, what both model families share, the two families
    # (neither imports the other), the root files that load either kind, the evaluation that measures them
    "gan.data": ("gan.data",),
    "gan.common": ("gan.common",),
    "gan.paper": ("gan.paper",),
    "gan.events": ("gan.events",),
    "gan": ("gan",),
    "gan.evaluation": ("gan.evaluation",),
    "rigs": ("rigs",),
    "pipeline": (
        "gazeexport.animation",
        "gazeexport.writers",
        "gazeexport.retarget",
        "gazeexport.validate",
    ),
    "jobs": ("gazeexport.jobs",),
    "view": ("gazeexport.view",),
    # the top: the commands, and the package itself (its version and the Python API it re-exports)
    "cli": ("gazeexport", "gazeexport.cli", "gazeexport.__main__", "gazeexport.api"),
}
MODELS = {"gan.data", "gan.common", "gan.paper", "gan.events", "gan", "gan.evaluation"}  # the learning side
MAY_IMPORT = {  # layer -> the layers its modules may import (its own included)
    "core": {"core"},
    "formats": {"core", "formats"},
    "gan.data": {"core", "gan.data"},
    "gan.common": {"core", "gan.data", "gan.common"},
    "gan.paper": {"core", "gan.data", "gan.common", "gan.paper"},
    "gan.events": {"core", "gan.data", "gan.common", "gan.events"},
    "gan": {"core", "gan.data", "gan.common", "gan.paper", "gan.events", "gan"},
    "gan.evaluation": {"core"} | MODELS,
    "rigs": {"core", "rigs"},
    "pipeline": {"core", "formats", "rigs", "pipeline"},
    "jobs": {"core", "formats", "rigs", "pipeline", "jobs"} | MODELS,
    "view": {"core", "formats", "rigs", "pipeline", "jobs", "view"} | MODELS,
    "cli": set(LAYERS),
}


def layer_of(module: str) -> str:
    matches = [
        (len(prefix), layer)
        for layer, prefixes in LAYERS.items()
        for prefix in prefixes
        if module == prefix or module.startswith(prefix + ".")
    ]
    return max(matches)[1]


def module_imports() -> dict[str, set[str]]:
    """module -> the modules of ours it imports anywhere (deferred imports inside functions too)."""
    graph = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            module = ".".join(parts[:-1] if is_package else parts)
            found = set()
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.Import):
                    found |= {alias.name for alias in node.names}
                elif isinstance(node, ast.ImportFrom):
                    if node.level:
                        base = module.split(".") if is_package else module.split(".")[:-1]
                        base = base[: len(base) - node.level + 1]
                        name = ".".join(base + ([node.module] if node.module else []))
                    else:
                        name = node.module
                    found.add(name)
                    found |= {f"{name}.{alias.name}" for alias in node.names}  # `from pkg import module`
            graph[module] = {name for name in found if name.split(".")[0] in PACKAGES}
    modules = set(graph)
    return {module: {name for name in names if name in modules} - {module} for module, names in graph.items()}


def test_every_import_points_down_a_layer():
    upward = [
        f"{module} ({layer_of(module)}) imports {name} ({layer_of(name)})"
        for module, names in module_imports().items()
        for name in sorted(names)
        if layer_of(name) not in MAY_IMPORT[layer_of(module)]
    ]
    assert not upward, "\n".join(upward)


def test_no_import_circles():
    graph = module_imports()
    graph = {module: {name for name in names if not module.startswith(name + ".")} for module, names in graph.items()}
    state, cycles = {}, []  # a package importing from its own modules is not a circle

    def visit(module, trail):
        state[module] = "open"
        for name in sorted(graph[module]):
            if state.get(name) == "open":
                cycles.append(" -> ".join(trail[trail.index(name) :] + [name]))
            elif name not in state:
                visit(name, trail + [name])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert not cycles, "\n".join(cycles)


def folder_of(module: str) -> str:
    """The folder a module's file sits in (a package's own ``__init__`` counts as its folder's), as a
    dotted name: ``gazeexport`` for gazeexport/cli.py, ``gazeexport.retarget`` for
    gazeexport/retarget/avatar.py and for gazeexport/retarget/__init__.py."""
    parts = module.split(".")
    is_package = (ROOT.joinpath(*parts) / "__init__.py").exists()
    return module if is_package else ".".join(parts[:-1])


def test_no_folder_imports_another_round_a_circle():
    """Read as folders, the code is layered too: no folder's files import a folder that imports it back (a
    folder's files import its subfolders only through their modules; the root files of a package are a folder
    of their own, so gazeexport/'s files and gazeexport/retarget/ cannot import each other)."""
    graph: dict[str, set[str]] = {}
    for module, names in module_imports().items():
        graph.setdefault(folder_of(module), set()).update(folder_of(name) for name in names)
    graph = {folder: names - {folder} for folder, names in graph.items()}
    circles = sorted(
        f"{a} <-> {b} (through {' -> '.join(path)})"
        for a in graph
        for b in graph[a]
        if a < b and (path := _path(graph, b, a))
    )
    assert not circles, "\n".join(circles)


def _path(graph: dict[str, set[str]], start: str, goal: str) -> list[str]:
    """A chain of folders from ``start`` to ``goal`` along ``graph`` (empty if none)."""
    trail, seen = {start: [start]}, [start]
    while seen:
        folder = seen.pop()
        for name in sorted(graph.get(folder, ())):
            if name == goal:
                return trail[folder] + [goal]
            if name not in trail:
                trail[name] = trail[folder] + [name]
                seen.append(name)
    return []


HEAVY = ("numpy", "pxr", "trimesh", "pygltflib", "torch", "gazeexport.retarget", "gazeexport.writers")


def loaded_by(*arguments: str) -> list[str]:
    """The heavy modules a fresh `gazeexport ARGUMENTS` process has imported when it ends."""
    script = (
        "import sys, json; from gazeexport.cli import main; main(sys.argv[1:]); "
        f"print(json.dumps(sorted({{m.split('.')[0] if not m.startswith('gazeexport') else m for m in sys.modules}} "
        f"& set({list(HEAVY)!r}))))"
    )
    result = subprocess.run(
        [sys.executable, "-c", script, *arguments], capture_output=True, text=True, check=True, cwd=ROOT
    )
    return json.loads(result.stdout.splitlines()[-1])


def test_help_and_rigs_load_no_heavy_library():
    assert loaded_by("--help") == []
    assert loaded_by("sample", "--help") == []
    assert set(loaded_by("rigs")) <= {"numpy"}  # the reference head is numpy arrays; no trimesh, pxr or retargeting
