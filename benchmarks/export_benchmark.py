"""Benchmark: 1 hour of 60 fps gaze animation written as .glb.

Usage: python benchmarks/export_benchmark.py [--minutes 60] [--repeats 3] [--no-blender]
Prints, all from one run: the seconds to animate (track -> Curves), the seconds and peak
traced memory of writing the .glb (Curves -> file; median of the repeats), numpy.save of the
same curve arrays (median), their ratio, and Blender 4.5's own glTF exporter on our file
(imported with its importer, then timed in export_scene.gltf), as the ratio ours / Blender's.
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

from gazeexport.animate import animate  # noqa: E402
from gazeexport.atomic import write_files  # noqa: E402
from gazeexport.writers.gltf import glb_bytes  # noqa: E402
from rigs import load_rig  # noqa: E402

BLENDER_EXPORT = """
import bpy, json, sys, time
path, out = sys.argv[1], sys.argv[2]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = 60
start = time.perf_counter(); bpy.ops.import_scene.gltf(filepath=path); imported = time.perf_counter() - start
start = time.perf_counter(); bpy.ops.export_scene.gltf(filepath=out, export_format="GLB"); exported = time.perf_counter() - start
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
    glb = folder / "bench.glb"

    def write_glb():
        write_files({glb: glb_bytes(curves, rig)}, force=True)

    tracemalloc.start()
    write_glb()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    glb_s, _ = timed(write_glb, args.repeats)
    arrays = {"times": curves.times, **{f"rot_{k}": v for k, v in curves.rotations.items()}, **{f"w_{k}": v for k, v in curves.weights.items()}}
    stacked = np.concatenate([a.reshape(len(curves), -1) for a in arrays.values()], axis=1).astype(np.float32)
    npy_s, _ = timed(lambda: np.save(folder / "curves.npy", stacked), args.repeats)

    print(f"{len(curves)} frames ({args.minutes:g} min at {curves.fps:g} fps), {glb.stat().st_size / 2**20:.1f} MiB .glb")
    print(f"animate (track -> Curves): {animate_s:.2f} s")
    print(f"write .glb: {glb_s:.3f} s (median of {args.repeats}), peak traced memory {peak / 2**20:.0f} MiB")
    print(f"numpy.save of the same float32 curves ({stacked.nbytes / 2**20:.1f} MiB): {npy_s:.3f} s; ratio glb / numpy.save = {glb_s / npy_s:.1f}")
    if not args.no_blender:
        result = subprocess.run([sys.executable, "-c", BLENDER_EXPORT, str(glb), str(folder / "blender.glb")], capture_output=True, text=True)
        if result.returncode != 0:
            sys.exit(f"Blender export failed: {result.stderr[-500:]}")
        blender = json.loads(result.stdout.strip().splitlines()[-1])
        print(f"Blender {blender['version']} export_scene.gltf of the same animation: {blender['export_s']:.2f} s "
              f"(its import took {blender['import_s']:.2f} s); ratio ours / Blender's = {glb_s / blender['export_s']:.2g}")


if __name__ == "__main__":
    main()
