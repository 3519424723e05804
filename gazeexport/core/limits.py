"""What the tool accepts, stated once, with the reason for each. Every reader and command checks
these before any work, so no input can make it allocate, read or loop without bound.
"""

from __future__ import annotations

MAX_TRACK_S = 2 * 3600.0
"""Longest track (s): two hours, what sample makes at most; split longer clips (memory and time grow linearly)."""
MIN_FPS, MAX_FPS = 1.0, 240.0
"""Animation rates (frames per second): up to the 240 Hz of fast eye trackers and high-refresh headsets."""
MAX_TRACK_ROWS = int(MAX_TRACK_S * MAX_FPS) + 1
"""Rows of a track CSV: the longest track at the fastest rate."""
MAX_LOOK_AT_ROWS = 100_000
"""Rows of a look-at CSV: a new target every 0.1 s for the longest track (targets change every few seconds)."""
MAX_LOOK_AT_FILE_BYTES = 16 * 2**20
"""A look-at CSV: 100 000 rows of three full-precision numbers take about 7 MB."""
MAX_TRACK_FILE_BYTES = 256 * 2**20
"""A track CSV: 2 h at 240 Hz of rows with full float precision is about 170 MB."""
MAX_ASSET_FILE_BYTES = 2 * 2**30
"""A character file (.glb, .vrm, .gltf, its .bin, a USD file): 2 GiB, the GLB format's practical ceiling."""
MAX_JSON_BYTES = 256 * 2**20
"""A JSON document (glTF JSON, checkpoint metadata)."""
MAX_JSON_DEPTH = 64
"""Nesting of objects and arrays in a JSON document; glTF itself needs 6, extras rarely more than 10."""
MAX_BATCH_RECORD_BYTES = 256 * 2**20
"""A batch record (OUTDIR/batch.jsonl, or an earlier version's batch.json): a row of three files takes
about 600 bytes, so 400 000 rows, 40 times the 10 000-clip batch the README projects; a larger batch is
split across output folders. Reading keeps only the manifest's rows, so this bounds the time to read it."""
MAX_GLTF_NODES = 20_000
"""Nodes of a glTF document (.glb, .vrm, .gltf): real characters have a few hundred (a Ready Player Me avatar
about 70, a VRoid VRM 300 to 700 with its spring bones) to a few thousand (a film face rig); reading,
mapping and writing take about 0.1 ms per node, so the bound keeps any file to a couple of seconds."""
MIN_FOCUS_M, MAX_FOCUS_M = 0.05, 1000.0
"""Convergence distance (m): nearer than 5 cm the eyes would cross, beyond 1 km they are parallel."""
MAX_SEED = 2**63 - 1
"""Largest --seed: numpy's seeding takes any integer, but a longer one names no more clips."""
MAX_NAME_BYTES = 255
"""A file name (one path component): what Linux, macOS and Windows file systems allow."""
MAX_PATH_BYTES = 4095
"""An output's whole path, made absolute: Linux's PATH_MAX (4096 with its terminating NUL); a longer one
cannot be opened at all."""
MAX_USD_NESTING = 1000
"""Nesting of a USD layer (prims, variants, dictionaries, lists and tuples, counted together) and of the
composed stage's prims: characters need a few dozen; OpenUSD's text parser and writers recurse per level
(26.11's parser crashed between 40,000 and 60,000 levels on an 8 MiB stack)."""
MAX_USD_PRIMS = 20_000
"""Prims of a USD character's composed stage: real ones have tens to a few thousand (a Skeleton holds all its
joints in one prim; meshes, materials and their shaders add the rest). Bounded on the layers before OpenUSD
composes them (formats.usd_prim_bound: references can multiply a few hundred bytes into millions of prims,
which OpenUSD would compose until memory ran out), then counted on the composed stage before our per-prim
work (finding the Skeleton, listing the layers, writing the layer over it: about 0.1 ms a prim)."""
MAX_USD_ASSET_PATHS = 100_000
"""Asset paths a USD character's layers name (layers, textures; each layer's distinct ones, summed): real
ones have hundreds; each is checked on disk, and the bound keeps millions of paths from filling memory."""
