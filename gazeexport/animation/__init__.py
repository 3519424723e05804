"""The clip: a gaze track baked into joint rotations and morph weights (``animate``), and a written
clip read back as what it plays (``clip``)."""
