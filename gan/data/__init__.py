"""The data: what the models learn from and every measure reads, numpy only.

- ``labels``: trait order, bins, the joint class, OCEAN codes and what a code asks for.
- ``windows``: the Hoppe et al. 2018 recordings, cleaned, and the training windows cut from them.
- ``animation_view``: what a viewer of the animated eyes sees (running median and mean), for every source.
- ``saccades``: the velocity-threshold detector of saccades, fixations and blinks in windows.
- ``stats``: per-bin statistics of windows, the seam ratio, pupil pulses.
"""
