"""Benchmark: 1 hour of 60 fps gaze animation written as .glb and as .usdc.

Usage: python benchmarks/export_benchmark.py [--minutes 60] [--repeats 3] [--no-blender]
Prints, all from one run: the seconds to animate (track -> Curves); per format the seconds
and peak traced memory of writing the file (Curves -> file; median of the repeats) and the
ratio to numpy.save of the same curve arrays (median); and Blender 4.5's own exporter of the
same animation (our file imported with Blender's importer, then timed in export_scene.gltf
or wm.usd_export), as the ratio ours / Blender's.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from procedural_track import procedural_track  # noqa: E402

from gazeexport.animation.animate import animate  # noqa: E402
from gazeexport.core.atomic import write_files  # noqa: E402
from gazeexport.writers import WRITERS  # noqa: E402
from rigs import load_rig  # noqa: E402

BLENDER_EXPORT = """
import bpy, json, sys, time
path, out = sys.argv[1], sys.argv[2]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = 60
importer, exporter = {
    ".glb": (bpy.ops.import_scene.gltf, lambda: bpy.ops.export_scene.gltf(filepath=out, export_format="GLB")),
    ".usdc": (bpy.ops.wm.usd_import, lambda: bpy.ops.wm.usd_export(filepath=out, export_animation=True)),
}[path[path.rindex("."):]]
start = time.perf_counter(); importer(filepath=path); imported = time.perf_counter() - start
start = time.perf_counter(); exporter(); exported = time.perf_counter() - start
print(json.dumps({"import_s": imported, "export_s": exported, "version": bpy.app.version_string}))
"""


def timed(function, repeats: int) -> tuple[float, object]:
    """Median seconds over repeats, and the last result."""
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), result


def _status_kib(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise KeyError(field)


def peak_memory_mib(function) -> tuple[float, float]:
    """(peak traced Python/numpy memory, peak resident-set growth incl. C++ such as USD), MiB, of one call."""
    Path("/proc/self/clear_refs").write_text("5")  # Linux: reset the peak RSS (VmHWM) to the current RSS
    before = _status_kib("VmRSS")
    tracemalloc.start()
    function()
    traced = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return traced / 2**20, (_status_kib("VmHWM") - before) / 2**10


def blender_export(ours: Path, out: Path) -> dict:
    result = subprocess.run([sys.executable, "-c", BLENDER_EXPORT, str(ours), str(out)], capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"Blender export failed: {result.stderr[-500:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=60.0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--no-blender", action="store_true")
    args = parser.parse_args()

    rig = load_rig("reference")
    track = procedural_track(duration_s=args.minutes * 60)
    animate_s, curves = timed(lambda: animate(track, rig), 1)
    folder = Path(tempfile.mkdtemp(prefix="gazeexport-bench-"))
    arrays = [curves.times, *curves.rotations.values(), *curves.weights.values()]
    stacked = np.concatenate([a.reshape(len(curves), -1) for a in arrays], axis=1).astype(np.float32)
    npy_s, _ = timed(lambda: np.save(folder / "curves.npy", stacked), args.repeats)
    print(
        f"{len(curves)} frames ({args.minutes:g} min at {curves.fps:g} fps); animate (track -> Curves): "
        f"{animate_s:.2f} s"
    )
    print(
        f"numpy.save of the same float32 curves ({stacked.nbytes / 2**20:.1f} MiB): {npy_s:.4f} s (median of "
        f"{args.repeats})"
    )
    for fmt in ("glb", "usdc"):
        path = folder / f"bench.{fmt}"

        def write(fmt=fmt, path=path):
            write_files(WRITERS[fmt](path, track, curves, rig, False), force=True)

        traced, resident = peak_memory_mib(write)
        seconds, _ = timed(write, args.repeats)
        print(
            f".{fmt}: {path.stat().st_size / 2**20:.1f} MiB in {seconds:.3f} s (median of {args.repeats}); peak memory "
            f"{traced:.0f} MiB traced, {resident:.0f} MiB resident growth; ours / numpy.save = {seconds / npy_s:.1f}"
        )
        if not args.no_blender:
            blender = blender_export(path, folder / f"blender.{fmt}")
            print(
                f"  Blender {blender['version']} export of the same animation: {blender['export_s']:.2f} s "
                f"(its import took {blender['import_s']:.2f} s); ours / Blender's = {seconds / blender['export_s']:.2g}"
            )


if __name__ == "__main__":
    main()
