"""Batch benchmark: clips per minute for 60 s clips, `gazeexport batch` against a shell loop and another tree.

Usage: python benchmarks/batch_benchmark.py [--clips 200] [--duration 60s] [--jobs 2] [--repeats 3]
       [--baseline-tree PATH] [--loop-clips 12] [--floor-clips 8] [--no-cluster]
The clips are HMLHL, seeds 0..N-1, .glb + .usda + .csv each. In one run:
- `gazeexport batch --jobs J` of this tree (and of ``--baseline-tree``, e.g. a `git worktree` of an older
  commit, its runs alternating with this tree's), ``--repeats`` times each into fresh folders: the median
  seconds and clips per minute, and the ratio of the medians (this tree over the baseline);
- a shell loop of `gazeexport sample` (one process a clip) over the first ``--loop-clips`` clips;
- `--cluster` on a local Dask cluster of 2 worker processes (when distributed is installed), once;
- the per-clip floor of this tree: sampling, the animation bake and each writer timed alone in this
  process (medians over ``--floor-clips`` clips, after one clip that loads everything), and the clips a
  minute their sum allows on J cores.
Prints the largest peak memory of a worker from the batch record, whether every way wrote the same bytes
(SHA-256 of each file) and the projection for 10 000 clips at the best rate.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(HERE))  # the floor is timed in this process, on this tree's code
RECORDS = ("batch.jsonl", "batch.json")  # the record of this tree and of trees before the appended record
FORMATS = "glb,usda,csv"
CODE = "HMLHL"


@dataclass
class Way:
    """One way of making the clips: its timed runs (seconds), the files its first run wrote (name -> SHA-256),
    whether every run wrote those same bytes, and the largest worker peak memory its records give (MiB; None
    where no record gives one)."""

    name: str
    clips: int
    seconds: list[float] = field(default_factory=list)
    hashes: dict[str, str] | None = None
    repeatable: bool = True
    peak_mib: float | None = None

    @property
    def median_s(self) -> float:
        return statistics.median(self.seconds)

    @property
    def per_minute(self) -> float:
        return 60 * self.clips / self.median_s


def command(tree: Path, *arguments: str) -> tuple[list[str], dict[str, str]]:
    """The gazeexport command line and environment that run ``tree``'s code (its gazeexport, gan and rigs), run
    with ``tree`` as the working folder: ``python -m`` puts the working folder before PYTHONPATH, so run from
    another checkout it would import that checkout's code instead."""
    return [sys.executable, "-m", "gazeexport", *arguments], {**os.environ, "PYTHONPATH": str(tree)}


def timed(tree: Path, *arguments: str) -> float:
    """Seconds one gazeexport command of ``tree`` takes, start-up included (paths in ``arguments`` absolute)."""
    line, environment = command(tree, *arguments)
    start = time.perf_counter()
    subprocess.run(line, check=True, capture_output=True, env=environment, cwd=tree)
    return time.perf_counter() - start


def manifest(folder: Path, clips: int, duration: str) -> Path:
    path = folder / "crowd.csv"
    rows = [f'clip{k:03d},{CODE},{duration},{k},reference,"{FORMATS}",false' for k in range(clips)]
    path.write_text("name,ocean,duration,seed,rig,format,loop\n" + "\n".join(rows) + "\n")
    return path


def hashes(folder: Path) -> dict[str, str]:
    """SHA-256 of every output in ``folder`` (the batch record left out), by file name."""
    return {
        path.name: hashlib.sha256(path.read_bytes()).hexdigest()
        for path in sorted(folder.iterdir())
        if path.name not in RECORDS
    }


def peak_mib(folder: Path) -> float | None:
    """The largest worker_peak_rss_mib in a batch record: batch.jsonl (a JSON object a line) or an older
    tree's batch.json (one object mapping row names to records); None when there is none."""
    if (folder / "batch.jsonl").exists():
        records = [json.loads(line) for line in (folder / "batch.jsonl").read_text().splitlines()]
    elif (folder / "batch.json").exists():
        records = list(json.loads((folder / "batch.json").read_text()).values())
    else:
        return None
    peaks = [record.get("worker_peak_rss_mib") for record in records if isinstance(record, dict)]
    return max((peak for peak in peaks if peak is not None), default=None)


def batches(trees: dict[str, Path], crowd: Path, scratch: Path, jobs: int, repeats: int) -> list[Way]:
    """``gazeexport batch --jobs`` of each tree, ``repeats`` times, the trees' order alternating per repeat."""
    ways = {label: Way(f"batch --jobs {jobs} ({label})", clips=_rows(crowd)) for label in trees}
    for repeat in range(repeats):
        order = list(trees) if repeat % 2 == 0 else list(reversed(trees))
        for label in order:
            way, out = ways[label], scratch / f"{label}-jobs{jobs}-{repeat}"
            way.seconds.append(timed(trees[label], "batch", str(crowd), "-o", str(out), "--jobs", str(jobs)))
            found = hashes(out)
            way.hashes = way.hashes or found
            way.repeatable = way.repeatable and found == way.hashes
            peak = peak_mib(out)
            if peak is not None:
                way.peak_mib = max(way.peak_mib or 0.0, peak)
            subprocess.run(["rm", "-rf", str(out)], check=True)
    return list(ways.values())


def _rows(crowd: Path) -> int:
    return len(crowd.read_text().splitlines()) - 1


def shell_loop(tree: Path, scratch: Path, clips: int, duration: str) -> Way:
    """A shell loop of ``gazeexport sample`` over the first ``clips`` clips, one process a clip."""
    loop = scratch / "loop"
    loop.mkdir()
    seconds = sum(
        timed(
            tree,
            "sample",
            "--ocean",
            CODE,
            "--duration",
            duration,
            "--seed",
            str(k),
            "--format",
            FORMATS,
            "-o",
            str(loop / f"clip{k:03d}"),
        )
        for k in range(clips)
    )
    return Way("shell loop of sample", clips, [seconds], hashes(loop))


def cluster(tree: Path, crowd: Path, scratch: Path) -> Way | None:
    """``gazeexport batch --cluster`` on a local Dask cluster of 2 worker processes, once; None without
    distributed."""
    try:
        from distributed import LocalCluster
    except ImportError:
        print("distributed is not installed: no cluster figure (pip install 'gazeexport[cluster]')")
        return None
    way, out = Way("batch --cluster (local, 2 workers)", _rows(crowd)), scratch / "cluster"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as local:
        way.seconds.append(timed(tree, "batch", str(crowd), "-o", str(out), "--cluster", local.scheduler_address))
    way.hashes = hashes(out)
    return way


def floor(clips: int, duration: str) -> dict[str, float]:
    """Median seconds a clip of this tree spends in each step timed alone, in this process: sampling, the
    animation bake (gazeexport.animation.animate: bake and rig_curves) and each writer (bytes in memory)."""
    import rigs
    from gan.sampling import sample_code
    from gazeexport.animation.animate import bake, rig_curves
    from gazeexport.core.parsing import parse_duration
    from gazeexport.writers import WRITERS

    rig, steps, duration_s = rigs.load_rig("reference"), {}, parse_duration(duration)
    for seed in range(clips + 1):  # seed 0 loads the model and imports the writers' libraries: not counted
        times = {}
        start = time.perf_counter()
        sampled = sample_code(CODE, duration_s, seed)
        times["sampling"] = time.perf_counter() - start
        start = time.perf_counter()
        curves = rig_curves(bake(sampled.track, smooth=not sampled.clean), rig)
        times["animation bake"] = time.perf_counter() - start
        for fmt in FORMATS.split(","):
            start = time.perf_counter()
            WRITERS[fmt](Path(f"clip.{fmt}"), sampled.track, curves, rig)
            times[f".{fmt} writer"] = time.perf_counter() - start
        if seed:
            for step, seconds in times.items():
                steps.setdefault(step, []).append(seconds)
    return {step: statistics.median(seconds) for step, seconds in steps.items()}


def report(args, ways: list[Way], steps: dict[str, float]) -> None:
    """Print every way's rate, the trees' ratio, the per-clip floor, memory, bytes and the projection."""
    print(f"{args.clips} clips of {args.duration} ({CODE}, .glb + .usda + .csv), one run, {os.cpu_count()} cores:")
    for way in ways:
        runs = ", ".join(f"{seconds:.1f}" for seconds in way.seconds)
        rate = f"{way.median_s:7.1f} s  {way.per_minute:6.1f} clips/min"
        print(f"  {way.name:44s} {rate}  ({way.clips} clips; runs {runs} s)")
    tree = next(way for way in ways if way.name.endswith("(this tree)"))
    baseline = next((way for way in ways if way.name.endswith("(baseline)")), None)
    if baseline is not None:
        print(f"  this tree / baseline, medians of clips/min: {tree.per_minute / baseline.per_minute:.2f}x")
    total = sum(steps.values())
    print(f"  per-clip floor of this tree (medians of {args.floor_clips} clips, each step alone, one process):")
    for step, seconds in steps.items():
        print(f"    {step:20s} {1000 * seconds:6.1f} ms")
    print(f"    {'sum':20s} {1000 * total:6.1f} ms: {60 * args.jobs / total:.0f} clips/min on {args.jobs} cores")
    for way in ways:
        if way.peak_mib is not None:
            print(f"  peak memory of a worker, {way.name}: {way.peak_mib:.0f} MiB")
    for way in ways:
        common = set(way.hashes) & set(tree.hashes)
        same = "yes" if common and all(way.hashes[name] == tree.hashes[name] for name in common) else "NO"
        alike = "" if len(way.seconds) == 1 else f"; its runs alike: {'yes' if way.repeatable else 'NO'}"
        print(f"  {way.name} wrote the same bytes as this tree's batch ({len(common)} files): {same}{alike}")
    best = min(way.median_s / way.clips for way in ways)
    print(f"  10 000 clips at the best rate here: {10_000 * best / 3600:.1f} h on this machine")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=200)
    parser.add_argument("--duration", default="60s")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline-tree", type=Path, help="another checkout whose batch is timed in the same run")
    parser.add_argument("--loop-clips", type=int, default=12, help="clips of the shell loop (0: none)")
    parser.add_argument("--floor-clips", type=int, default=8)
    parser.add_argument("--no-cluster", action="store_true")
    args = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="gazeexport-batch-"))
    crowd = manifest(scratch, args.clips, args.duration)
    trees = {"this tree": HERE} | ({"baseline": args.baseline_tree.resolve()} if args.baseline_tree else {})
    ways = batches(trees, crowd, scratch, args.jobs, args.repeats)
    if args.loop_clips:
        ways.append(shell_loop(HERE, scratch, min(args.loop_clips, args.clips), args.duration))
    if not args.no_cluster and (found := cluster(HERE, crowd, scratch)) is not None:
        ways.append(found)
    report(args, ways, floor(args.floor_clips, args.duration))
    subprocess.run(["rm", "-rf", str(scratch)], check=True)


if __name__ == "__main__":
    main()
