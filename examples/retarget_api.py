"""Put a gaze track on your own character from Python, without the CLI.

Usage: python examples/retarget_api.py TRACK.csv CHARACTER.glb OUT.glb [LeftEye=NODE ...]
(also .vrm, .gltf; a .usda/.usdc/.usdz character gives a USD layer over it: OUT.usda)
"""

import sys

import gazeexport

track_csv, character, output, *maps = sys.argv[1:]
track = gazeexport.read_track(track_csv)
# log=print shows what was found and mapped, what could not be animated, and each file written
gazeexport.write(track, output, rig=character, maps=maps, fps=60.0, focus_m=1.5, log=print)
