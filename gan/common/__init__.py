"""What the paper model and the event model share, below both.

- ``checkpoint``: checkpoint files (safetensors + JSON, read safely), the loaded ``Model``, provenance.
- ``blinks``: the blink path, a personality-conditioned renewal process fitted to the data.
- ``embedding``: the label embedding (torch); ``embedding_numpy``: its forward pass in numpy.
"""
