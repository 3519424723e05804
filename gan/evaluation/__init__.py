"""The evaluation: what ``gazeexport evaluate`` and the benchmarks measure, one job a module.

``gazeexport evaluate``:
- ``run``: ``EvalConfig``, ``load_models`` and ``evaluate``: loads the data, samples the synthetic sets, calls the
  rest and returns the report folder's files as bytes.
- ``measures``: the numbers: classifier protocols, events, blink rate, spread, mean-curve movement, distributions;
  ``SyntheticSet`` and the one per-bin walk (``trait_bins``).
- ``targets``: the pass/fail judgements, and the seed paper's Table 1.
- ``report``: report.md, metrics.json and the figures; ``figures``: the figures (matplotlib; also the trace
  plots of ``gazeexport plot``).

What they and the benchmarks build on:
- ``classifier``: the 1-D CNN judge and both protocols' splits (torch); ``metrics``: inception score,
  Wasserstein-1, mean-curve movement.
- ``realism``: realism measures of windows as a viewer sees them; ``realism_report``: their tables.
- ``rich_features``: the strong test's per-window features; ``two_sample``: the boosted-tree and CNN
  two-sample tests with participant folds.
- ``baseline``: the procedural generator without personality that the models are measured against.

This file imports nothing, so ``gazeexport plot`` loads ``figures`` without the evaluation's torch.
"""
