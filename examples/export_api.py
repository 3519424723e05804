"""Export a gaze track to .glb from Python, without the CLI.

Usage: python examples/export_api.py TRACK.csv OUT.glb
"""

import sys
from pathlib import Path

from gazeexport.animation.animate import animate
from gazeexport.core.track import read_track_csv
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

track = read_track_csv(Path(sys.argv[1]))
rig = load_rig("reference")
curves = animate(track, rig, fps=60.0, focus_m=1.5)  # smooth=False follows the track exactly
Path(sys.argv[2]).write_bytes(glb_bytes(curves, rig))
print(f"{len(curves)} frames -> {sys.argv[2]}")
