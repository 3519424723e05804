"""The shipped default against the well-tracked segments it learned from (needs the data set): rendered and
taken through the animation view as the recordings are, its gaze fixates as long, jumps as often and spreads
as far as theirs."""

from __future__ import annotations

import numpy as np
import pytest

from gan.data.labels import joint_class
from gan.data.windows import load_recordings
from gan.events import calibration, scanpath
from gan.sampling import SHIPPED_SETS, load_model


@pytest.fixture(scope="module")
def segments(hoppe_root):
    recordings, _ = load_recordings(hoppe_root)
    return scanpath.segments(recordings)


def test_the_default_fixates_and_spreads_as_its_segments_do(segments):
    model = load_model(SHIPPED_SETS["events"] / "joint")
    labels = np.array([joint_class(segment.bins) for segment in segments])
    tracks = calibration.rendered_tracks(model.generator, model.checkpoint.event_fit, labels)
    real = np.nanmean([calibration.mean_fixation_s(segment.frames) for segment in segments])
    made = np.nanmean([calibration.mean_fixation_s(frames) for frames in tracks])
    assert made == pytest.approx(real, rel=0.1)
    per_minute = [60 * len(scanpath.fixation_spans(frames)[0]) / (len(frames) / scanpath.RATE_HZ) for frames in tracks]
    real_per_minute = [60 * len(segment.landing) / (len(segment.frames) / scanpath.RATE_HZ) for segment in segments]
    assert np.median(per_minute) == pytest.approx(np.median(real_per_minute), rel=0.15)
    spread = calibration.frame_spread(tracks)
    np.testing.assert_allclose(spread, calibration.frame_spread([segment.frames for segment in segments]), rtol=0.05)
