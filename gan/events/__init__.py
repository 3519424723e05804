"""The event model, the default: fixation events from a network, frames from a physiological renderer.

- ``scanpath``: the recordings as sequences of fixation events, and the in-event motion the renderer needs.
- ``fits``: the checkpoint's metadata as sampling, rendering and calibration read it (typed).
- ``training_data``: training data, the pupil fit and checkpoint metadata (JSON) of both networks.
- ``mdn`` (the shipped one) and ``cgan``: the event networks and their training (torch).
- ``sampling``: their forward passes in numpy, scanpaths of any length, tracks.
- ``calibration``: the MDN calibrated through its own samples (landing spread and level, blink coupling).
- ``render``: the physiological renderer, events -> 60 Hz frames; ``noise``: the random processes it draws.
"""
