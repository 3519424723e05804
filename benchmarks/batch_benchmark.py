"""Batch benchmark: clips per minute for 60 s clips, a shell loop of `sample` against `gazeexport batch`.

Usage: python benchmarks/batch_benchmark.py [--clips 12] [--duration 60s]
In one run, the same clips (HMLHL, seeds 0..N-1, .glb + .usda + .csv each) made four ways: a
shell loop of `gazeexport sample` (one process a clip), `gazeexport batch --jobs 1`, `--jobs 2`,
and `--cluster` on a local Dask cluster of 2 worker processes (when distributed is installed).
Prints clips per minute, the largest peak memory of a worker from batch.jsonl, whether every way
wrote the same bytes, and the projection for 10 000 clips at the best rate.
"""

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CLI = [sys.executable, "-m", "gazeexport"]


def manifest(folder: Path, clips: int, duration: str) -> Path:
    path = folder / "crowd.csv"
    rows = [f'clip{k:03d},HMLHL,{duration},{k},reference,"glb,usda,csv",false' for k in range(clips)]
    path.write_text("name,ocean,duration,seed,rig,format,loop\n" + "\n".join(rows) + "\n")
    return path


def timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, capture_output=True)
    return time.perf_counter() - start


def files(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in folder.iterdir() if path.name != "batch.jsonl"}


def peak_mib(folder: Path) -> float:
    """The largest worker_peak_rss_mib in the batch's record (one JSON object a line)."""
    lines = (folder / "batch.jsonl").read_text().splitlines()
    return max(json.loads(line).get("worker_peak_rss_mib", 0.0) for line in lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=12)
    parser.add_argument("--duration", default="60s")
    args = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="gazeexport-batch-"))
    crowd = manifest(scratch, args.clips, args.duration)
    ways, outputs = {}, {}

    loop = scratch / "loop"
    loop.mkdir()
    start = time.perf_counter()
    for k in range(args.clips):
        subprocess.run(
            [
                *CLI,
                "sample",
                "--ocean",
                "HMLHL",
                "--duration",
                args.duration,
                "--seed",
                str(k),
                "--format",
                "glb,usda,csv",
                "-o",
                str(loop / f"clip{k:03d}"),
            ],
            check=True,
            capture_output=True,
        )
    ways["shell loop of sample"] = time.perf_counter() - start
    outputs["shell loop of sample"] = files(loop)
    peaks = {}
    for jobs in (1, 2):
        out = scratch / f"jobs{jobs}"
        ways[f"batch --jobs {jobs}"] = timed([*CLI, "batch", str(crowd), "-o", str(out), "--jobs", str(jobs)])
        outputs[f"batch --jobs {jobs}"] = files(out)
        peaks[jobs] = peak_mib(out)
    try:
        from distributed import LocalCluster
    except ImportError:
        print("distributed is not installed: no cluster figure (pip install 'gazeexport[cluster]')")
    else:
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            out = scratch / "cluster"
            ways["batch --cluster (local, 2 workers)"] = timed(
                [*CLI, "batch", str(crowd), "-o", str(out), "--cluster", cluster.scheduler_address]
            )
            outputs["batch --cluster (local, 2 workers)"] = files(out)
    print(f"{args.clips} clips of {args.duration} (HMLHL, .glb + .usda + .csv), one run, 1 machine:")
    for way, seconds in ways.items():
        print(f"  {way:38s} {seconds:7.1f} s   {60 * args.clips / seconds:6.1f} clips/min")
    print(f"  peak memory of a batch worker: {peaks[1]:.0f} MiB (--jobs 1), {peaks[2]:.0f} MiB (--jobs 2)")
    reference = outputs["shell loop of sample"]
    same = all(found == reference for found in outputs.values())
    print(f"  every way wrote the same bytes as the shell loop: {'yes' if same else 'NO'}")
    best = min(ways.values()) / args.clips
    print(f"  10 000 clips at the best rate here: {10_000 * best / 3600:.1f} h on this machine")


if __name__ == "__main__":
    main()
