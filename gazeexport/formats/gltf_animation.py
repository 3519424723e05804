"""One glTF animation as plain JSON: LINEAR channels on one shared key-time accessor.

Every glTF file gazeexport writes (the reference head, the .vrma, a character's copy) holds its clip this
way: the key times (s, float32, with the min and max glTF requires of an animation input) appended first,
then each channel's output in the order the channels are added, all through one BufferBuilder.
"""

from __future__ import annotations

import numpy as np

from .accessors import BufferBuilder


class AnimationBuilder:
    """Collects one animation's ``samplers`` and ``channels`` (``add``), which the writer puts in its animation."""

    def __init__(self, buffer: BufferBuilder, times_s: np.ndarray):
        self.buffer = buffer
        self.times = buffer.add(np.asarray(times_s, np.float32), bounds=True)
        self.samplers: list[dict] = []
        self.channels: list[dict] = []

    def add(self, node: int, path: str, values: np.ndarray) -> None:
        """A LINEAR channel animating ``path`` ("rotation", "translation", "weights") of node ``node`` with
        ``values`` (one key per key time; weights flattened key by key), stored as float32."""
        output = self.buffer.add(np.asarray(values, np.float32))
        self.samplers.append({"input": self.times, "output": output, "interpolation": "LINEAR"})
        self.channels.append({"sampler": len(self.samplers) - 1, "target": {"node": node, "path": path}})
