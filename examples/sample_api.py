"""Sample 10 s of an extravert's gaze from the shipped model and write a .glb, from Python.

Usage: python examples/sample_api.py OUT.glb
"""

import sys

import gazeexport

clip = gazeexport.sample("MMHMM", duration_s=10.0, seed=0)  # O, C, E, A, N: medium, except high extraversion
gazeexport.write(clip, sys.argv[1], force=True)  # the bytes `gazeexport sample --ocean MMHMM --duration 10s` writes
print(f"{clip.track.duration:.1f} s, {int(clip.track.blink.sum())} blink frames -> {sys.argv[1]}")
