"""Sample 10 s of an extravert's gaze from the shipped joint model and write a .glb, from Python.

Usage: python examples/sample_api.py OUT.glb
"""

import sys
from pathlib import Path

from gan.labels import joint_class
from gan.sampling import SHIPPED, load_model, sample
from gazeexport.animate import animate
from gazeexport.track import GazeTrack
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

model = load_model(SHIPPED / "joint")
arrays = sample(model, joint_class((1, 1, 2, 1, 1)), duration_s=10.0, seed=0)  # MMHMM: O, C, E, A, N bins
track = GazeTrack(arrays["time"], arrays["x"], arrays["y"], arrays["pupil_mm"], arrays["blink"])
rig = load_rig("reference")
Path(sys.argv[1]).write_bytes(glb_bytes(animate(track, rig), rig))
print(f"{track.duration:.1f} s, {int(track.blink.sum())} blink frames -> {sys.argv[1]}")
