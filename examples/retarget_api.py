"""Put a gaze track on your own character from Python, without the CLI.

Usage: python examples/retarget_api.py TRACK.csv CHARACTER.glb OUT.glb [LeftEye=NODE ...]
(also .vrm, .gltf; a .usda/.usdc/.usdz character gives a USD layer over it: OUT.usda)
"""

import sys
from pathlib import Path

from gazeexport.animation.animate import bake
from gazeexport.core.atomic import write_files
from gazeexport.core.track import read_track_csv
from gazeexport.retarget.avatar import avatar_files, load_avatar
from gazeexport.retarget.mapping import parse_maps

track_csv, character, output, *maps = sys.argv[1:]
avatar = load_avatar(Path(character), profile="auto", maps=parse_maps(maps))
print("\n".join(avatar.character.report))  # what was found and mapped, and what could not be animated
behaviour = bake(read_track_csv(Path(track_csv)), fps=60.0)  # gaze angles, lid closure and pupil per frame
files = avatar_files(avatar, behaviour, Path(output), focus_m=1.5)
for path in write_files(files, base=Path(output).parent, inputs=(Path(track_csv), *avatar.input_files())):
    print(f"wrote {path}")
