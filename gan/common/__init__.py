"""What the paper model and the event model share, below both.

- ``checkpoint``: checkpoint files (safetensors + JSON, read safely), provenance.
- ``schema``: the parts of a checkpoint's typed metadata: bounded numbers, the architecture every generator has.
- ``blinks``: the blink path, a personality-conditioned renewal process fitted to the data (``BlinkFit``).
- ``embedding``: the label embedding (torch); ``embedding_numpy``: its forward pass in numpy.
"""
