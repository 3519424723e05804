"""Sample 10 s of an extravert's gaze from the shipped model and write a .glb, from Python.

Usage: python examples/sample_api.py OUT.glb
"""

import sys
from pathlib import Path

from gan.sampling import sample_code
from gazeexport.animation.animate import animate
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

track = sample_code("MMHMM", duration_s=10.0, seed=0).track  # O, C, E, A, N: medium, except high extraversion
rig = load_rig("reference")
Path(sys.argv[1]).write_bytes(glb_bytes(animate(track, rig), rig))
print(f"{track.duration:.1f} s, {int(track.blink.sum())} blink frames -> {sys.argv[1]}")
