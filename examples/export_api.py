"""Export a gaze track to .glb from Python, without the CLI.

Usage: python examples/export_api.py TRACK.csv OUT.glb
"""

import sys

import gazeexport

track = gazeexport.read_track(sys.argv[1])
written = gazeexport.write(track, sys.argv[2], fps=60.0, focus_m=1.5)  # smooth=False follows the track exactly
print(f"{track.duration:.1f} s -> {', '.join(map(str, written))}")
