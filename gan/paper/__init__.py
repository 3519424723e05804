"""The seed paper's dense conditional GAN (``--model paper``).

- ``models``: generator and discriminator (torch).
- ``normaliser``: its channel scale, raw features <-> [-1, 1].
- ``train``: training on Hoppe windows, with checkpoints and resume.
- ``generate``: the generator in numpy, and seamless tracks of any length.
"""
