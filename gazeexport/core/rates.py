"""Rate constants shared by every layer."""

RATE_HZ = 60.0
"""Samples per second of the Hoppe et al. 2018 recordings, and so of every track the models make."""

ANIMATION_FPS = 60.0
"""Keys per second of a written animation unless ``--fps`` says otherwise: a key per sample of a model's track."""
