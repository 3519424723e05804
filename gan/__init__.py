"""The learning side of gazeexport: the data, the models that make eye behaviour, and their evaluation.

Sub-packages, in layer order (each imports only those before it; tests/test_layers.py checks it):

- ``gan.data``: the Hoppe et al. 2018 recordings as windows, personality labels and the conditioning a
  model is trained on, the animation view, the saccade detector, per-bin statistics (numpy).
- ``gan.common``: what both model families share: checkpoint files, the parts of the typed metadata, the
  blink model, the label embedding (torch) and its numpy forward pass.
- ``gan.paper``: the seed paper's dense conditional GAN: networks, training, numpy generation.
- ``gan.events``: the default event model: training data, the event MDN and event GAN, their numpy
  sampling and calibration, the physiological renderer and its noise.
- ``gan.sampling`` and ``gan.checkpoint_schema`` (this folder's own files) tie the two families
  together: load either kind of checkpoint, typed at the door, as a ``Model`` and sample a track;
  ``weights/`` holds the shipped checkpoints.
- ``gan.evaluation``: what ``gazeexport evaluate`` and the benchmarks measure: realism, the two-sample
  tests, the classifier, the procedural baseline, the report and its figures.

Knows nothing of rigs or file formats; training needs torch, sampling needs only numpy.
"""
