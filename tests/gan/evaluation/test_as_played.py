"""The realism tests measure a model's windows as its exported file plays them (gan.sampling.as_played)."""

import numpy as np
import pytest

from gan.data.labels import joint_class, parse_code
from gan.sampling import SHIPPED_SETS, as_played, load_model, sample
from gazeexport.animation.animate import animate
from gazeexport.animation.clip import read_clip
from gazeexport.core.rates import RATE_HZ
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

GAZE_ATOL = 1e-3


@pytest.mark.parametrize("name", ["events", "paper"])
def test_as_played_is_what_the_exported_glb_plays(name, tmp_path):
    model = load_model(SHIPPED_SETS[name] / "joint")
    track = sample(model, joint_class(parse_code("HMLHL")), 10.0, 3)
    rig, path = load_rig("reference"), tmp_path / "clip.glb"
    path.write_bytes(glb_bytes(animate(track, rig, fps=RATE_HZ, smooth=not model.tracks_are_clean), rig))
    played = read_clip(path).frames()
    raw = track.frames()
    seen = as_played(model, raw[None])[0]
    # device units (1e-3 is about 0.1 deg): read back from the eyes' float32 rotations, which converge 1.5 m ahead
    np.testing.assert_allclose(seen[:, :2], played[:, :2], atol=GAZE_ATOL)
    np.testing.assert_allclose(seen[:, 2], played[:, 2], atol=1e-3)  # mm, through the pupil morph's weight
    np.testing.assert_array_equal(seen[:, 3], played[:, 3])  # the frames where the lids cover the pupil
    assert seen[:, 3].sum() > raw[:, 3].sum()  # which outlast the flags: the lids take time to open
    if model.tracks_are_clean:
        np.testing.assert_array_equal(seen[:, :3], raw[:, :3])  # rendered as a viewer sees it: played as it is
    else:
        assert np.abs(raw[:, :2] - played[:, :2]).max() > 10 * GAZE_ATOL  # the file plays the filtered gaze
