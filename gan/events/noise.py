"""Random processes the renderer draws from (numpy; all randomness from the ``rng`` passed in), at 60 Hz.

- ``ar1_filter``: a first-order autoregression driven by given innovations;
- ``slow_noise``: a stationary AR(1) process of a time constant and spread;
- ``spectral_noise``: stationary Gaussian noise with a given amplitude spectrum, periodic over its length;
- ``hippus``: the pupil's fluctuation, spectral noise whose scale varies slowly (a log-normal scale with
  the time constant ``HIPPUS_SCALE_S``), as gan.events.scanpath.hippus_fit fits it.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.rates import RATE_HZ

HIPPUS_SCALE_S = 2.0  # time constant of the hippus's scale (calm and lively stretches)


def ar1_filter(phi: float, innovations: np.ndarray) -> np.ndarray:
    """(N,) v[k] = phi v[k - 1] + innovations[k], from v[-1] = 0."""
    out, value = np.empty(len(innovations)), 0.0
    for k, e in enumerate(innovations.tolist()):
        value = phi * value + e
        out[k] = value
    return out


def slow_noise(time_constant_s: float, spread: float, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count,) a stationary AR(1) process at 60 Hz with that time constant (s) and standard deviation."""
    phi = float(np.exp(-1.0 / (time_constant_s * RATE_HZ)))
    series = ar1_filter(phi, rng.standard_normal(count) * spread * np.sqrt(1 - phi * phi))
    return series + rng.standard_normal() * spread * phi ** np.arange(1, count + 1)  # started from its stationary law


def spectral_noise(amplitude: np.ndarray, std: float, frames: int, rng: np.random.Generator) -> np.ndarray:
    """(frames,) stationary Gaussian noise with the amplitude spectrum ``amplitude`` (over frequencies
    0 .. 30 Hz, any scale) and standard deviation ``std``: white noise shaped in the frequency domain.
    The result is periodic over the clip, so a looping clip's hippus wraps without a seam."""
    length = max(frames, 2)
    spectrum = np.fft.rfft(rng.standard_normal(length))
    gain = np.interp(np.fft.rfftfreq(length), np.linspace(0.0, 0.5, len(amplitude)), amplitude)
    gain[0] = 0.0  # no offset: the slow level carries the mean
    power = (gain[0] ** 2 + 2 * np.sum(gain[1:] ** 2) - (gain[-1] ** 2 if length % 2 == 0 else 0)) / length
    shaped = np.fft.irfft(spectrum * gain, length)
    return (shaped * std / np.sqrt(power) if power > 0 else np.zeros(length))[:frames]


def hippus(amplitude: np.ndarray, std: float, log_scale_sd: float, frames: int, rng: np.random.Generator) -> np.ndarray:
    """(frames,) spectral noise of ``amplitude`` and ``std`` (mm) times exp(a), a a slow process of spread
    ``log_scale_sd`` and time constant ``HIPPUS_SCALE_S``."""
    scale = np.exp(slow_noise(HIPPUS_SCALE_S, log_scale_sd, frames, rng))
    return spectral_noise(amplitude, std, frames, rng) * scale
