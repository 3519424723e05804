"""Benchmark of sampling: end-to-end `gazeexport sample` of 60 s, sampling 1 hour, and torch's cost.

Usage: python benchmarks/sample_benchmark.py [--repeats 3]
Prints, from one run, for the default model (events) and the paper model (``--model paper``):
the wall time and peak RSS of `gazeexport sample --ocean HMLHL --duration 60s` in a fresh
process (median of the repeats), and the time and traced peak memory of sampling 1 hour of track
with the shipped joint model (numpy); then the time `import torch` takes in a fresh process
(what the CLI would pay with a torch inference path), and the time of 1000 paper-generator
windows through numpy and through torch (when torch is installed).
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

from gan.sampling import SHIPPED_SETS, load_model, sample


def fresh_process(command: list[str], repeats: int) -> tuple[float, float]:
    """Median wall seconds and the largest peak RSS (MiB) of a command in fresh processes."""
    seconds, peaks = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        result = subprocess.run(
            [
                sys.executable,
                "-c",
                "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, capture_output=True); "
                "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)",
                *command,
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        seconds.append(time.perf_counter() - start)
        peaks.append(int(result.stdout) / 1024)
    return statistics.median(seconds), max(peaks)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    end_to_end(args.repeats)
    sample_hour()
    torch_s, _ = fresh_process([sys.executable, "-c", "import torch"], args.repeats)
    bare_s, _ = fresh_process([sys.executable, "-c", "pass"], args.repeats)
    print(f"import torch in a fresh process: {torch_s - bare_s:.2f} s (over a bare interpreter's {bare_s:.2f} s)")
    paper_windows()


def end_to_end(repeats: int) -> None:
    """Print each shipped set's `gazeexport sample` of 60 s (glb, usda, csv) in fresh processes: the median
    wall time and the largest peak RSS of ``repeats``."""
    cli = str(Path(sys.executable).with_name("gazeexport"))
    for name in SHIPPED_SETS:
        with tempfile.TemporaryDirectory(prefix="gazeexport-sample-") as made:
            folder = Path(made)
            seconds, peak = fresh_process(
                [
                    cli,
                    "sample",
                    "--ocean",
                    "HMLHL",
                    "--duration",
                    "60s",
                    "--model",
                    name,
                    "-o",
                    str(folder / "clip.glb"),
                    "--format",
                    "glb,usda,csv",
                    "--force",
                ],
                repeats,
            )
        print(
            f"gazeexport sample --ocean HMLHL --duration 60s --model {name} (glb, usda, csv): {seconds:.2f} s, "
            f"peak RSS {peak:.0f} MiB (time: median of {repeats}; peak RSS: the largest)"
        )


def sample_hour() -> None:
    """Print the time and traced peak memory of sampling 1 hour with each shipped set's joint model (numpy)."""
    for name, folder_of_set in SHIPPED_SETS.items():
        model = load_model(folder_of_set / "joint")
        start = time.perf_counter()
        track = sample(model, 140, 3600.0, seed=0)
        hour_s = time.perf_counter() - start
        tracemalloc.start()  # a second run, traced (tracing slows it); per set, unlike the RSS high-water mark
        sample(model, 140, 3600.0, seed=0)
        peak_mib = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        print(
            f"sampling 1 hour ({len(track)} frames) with the {name} joint model: {hour_s:.2f} s, "
            f"peak memory {peak_mib:.0f} MiB traced (numpy arrays included)"
        )


def paper_windows() -> None:
    """Print the time of 1000 paper-generator windows through numpy, and through torch when it is installed."""
    model = load_model(SHIPPED_SETS["paper"] / "joint")
    noise = np.random.default_rng(0).standard_normal((1000, 100)).astype(np.float32)
    labels = np.full(1000, 140)
    start = time.perf_counter()
    model.generator.windows(noise, labels)
    numpy_s = time.perf_counter() - start
    try:
        import torch

        from gan.data.labels import JOINT
        from gan.paper.models import Generator
    except ImportError:
        print(f"1000 windows: numpy {numpy_s:.2f} s (torch not installed)")
        return
    generator = Generator(JOINT)
    generator.load_state_dict({k: torch.from_numpy(v.copy()) for k, v in model.generator.t.items()})
    generator.eval()
    start = time.perf_counter()
    with torch.no_grad():
        generator(torch.from_numpy(noise), torch.from_numpy(labels))
    print(f"1000 windows: numpy {numpy_s:.2f} s, torch {time.perf_counter() - start:.2f} s")


if __name__ == "__main__":
    main()
