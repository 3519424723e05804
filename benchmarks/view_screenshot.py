"""The README's screenshot of the audition page on a character: ``gazeexport view --rig`` driven in Chromium.

Usage: python benchmarks/view_screenshot.py [--rig CHARACTER] [--out docs/view_character.png]

Without ``--rig`` it builds the VRM 1.0 test avatar (tests/clients/build_avatar.py, Blender as a Python module)
in a temporary folder. It starts ``gazeexport view --rig CHARACTER`` on a free port, generates HMLHL (seed 2,
4 s) in panel A with tests/clients/view_character_probe.mjs (node, Debian's chromium, npm ci), pauses at 1 s,
and writes panel A's part of the page.
"""

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PLAN = {"query": {"ocean": "HMLHL", "seed": "2", "duration": "4", "model": "events"}, "times": [1.0]}
PANEL_A = (28, 150, 497, 962)  # left, top, right, bottom of panel A in the page's 1100 px wide layout


def screenshot(rig: Path, out: Path) -> None:
    """Drive the page served for ``rig`` and write panel A's PNG to ``out``."""
    from PIL import Image

    command = [sys.executable, "-m", "gazeexport", "view", "--rig", str(rig), "--port", "0", "--no-browser"]
    server = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, text=True)
    try:
        url = next(line.split()[2] for line in server.stdout if line.startswith("gazeexport view: http"))
        with tempfile.TemporaryDirectory() as folder:
            page = Path(folder) / "page.png"
            probe = ["node", "tests/clients/view_character_probe.mjs", url, json.dumps(PLAN), "--screenshot", str(page)]
            done = subprocess.run(probe, cwd=REPO, capture_output=True, text=True, timeout=150)
            if done.returncode != 0:
                raise SystemExit(done.stderr[-2000:])
            Image.open(page).crop(PANEL_A).save(out)
    finally:
        server.terminate()
        server.wait(timeout=10)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rig", type=Path)
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "view_character.png")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        rig = args.rig
        if rig is None:
            rig = Path(folder) / "avatar.vrm"
            build = [sys.executable, str(REPO / "tests" / "clients" / "build_avatar.py"), "vrm1", str(rig)]
            subprocess.run(build, check=True, capture_output=True, timeout=300)
        screenshot(rig, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
