"""The evaluation's figures (matplotlib, Agg backend), each returned as PNG bytes.

Colours as the seed paper's Figures 2 and 3: low blue, medium green, high red. Time axes in
seconds (60 Hz frames), gaze in device space (y grows downward), pupil in millimetres.
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gazeexport.core.rates import RATE_HZ

from ..data.labels import BIN_LETTERS  # noqa: E402

COLOURS = ("tab:blue", "tab:green", "tab:red")
BIN_NAMES = ("low", "medium", "high")
DPI = 72
TRACE_DPI = 100  # traces: at least 1600 x 600 pixels, readable without zooming
TRACE_WIDTH_IN, TRACE_MIN_HEIGHT_IN, TRACE_ROW_IN = 16.0, 6.0, 2.4
CHANNELS = {"x": 0, "y": 1, "pupil (mm)": 2}


def _png(figure, dpi: int = DPI) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(figure)
    return buffer.getvalue()


def mean_traces(real: dict, synthetic: dict, channels: tuple[str, ...], synthetic_name: str) -> bytes:
    """Per trait (rows) and channel: the mean over windows at each frame, per bin, real beside synthetic.

    real, synthetic: {trait: {bin 0..2: (n, T, 4) raw windows}}; channels: names from CHANNELS.
    """
    traits = list(real)
    figure, axes = plt.subplots(
        len(traits), 2 * len(channels), figsize=(3.1 * 2 * len(channels), 1.9 * len(traits)), sharex=True, squeeze=False
    )
    for row, trait in enumerate(traits):
        for column, channel in enumerate(channels):
            pair = axes[row, 2 * column : 2 * column + 2]
            for axis, (source, sets) in zip(pair, (("real", real), (synthetic_name, synthetic))):
                for b, windows in sorted(sets.get(trait, {}).items()):
                    if len(windows):
                        mean = windows[..., CHANNELS[channel]].mean(axis=0)
                        axis.plot(
                            np.arange(len(mean)) / RATE_HZ,
                            mean,
                            color=COLOURS[b],
                            lw=1.2,
                            label=f"{BIN_NAMES[b]} ({len(windows)})",
                        )
                axis.set_title(f"{trait}: {channel}, {source}", fontsize=9)
                axis.tick_params(labelsize=7)
                if axis.lines:  # a trait without a synthetic set stays an empty panel
                    axis.legend(fontsize=6, loc="best")
            low = min(axis.get_ylim()[0] for axis in pair)
            high = max(axis.get_ylim()[1] for axis in pair)
            for axis in pair:
                axis.set_ylim(low, high)
    for axis in axes[-1]:
        axis.set_xlabel("time (s)", fontsize=8)
    figure.tight_layout()
    return _png(figure)


def blink_rates(rates: dict) -> bytes:
    """Bars of blinks per minute per trait and bin; rates: {trait: {letter: {source: rate or None}}}."""
    traits = list(rates)
    sources = list(next(iter(next(iter(rates.values())).values())))
    figure, axes = plt.subplots(1, len(traits), figsize=(2.6 * len(traits), 2.8), sharey=True, squeeze=False)
    width = 0.8 / len(sources)
    hatches = ("", "//", "..", "xx", "--")
    for axis, trait in zip(axes[0], traits):
        for b, letter in enumerate(BIN_LETTERS):
            for k, source in enumerate(sources):
                value = rates[trait].get(letter, {}).get(source)
                if value is not None:
                    axis.bar(
                        b + (k - (len(sources) - 1) / 2) * width,
                        value,
                        width,
                        color=COLOURS[b],
                        hatch=hatches[k % len(hatches)],
                        edgecolor="black",
                        lw=0.5,
                        alpha=1.0 if k == 0 else 0.6,
                    )
        axis.set_xticks(range(3), BIN_NAMES, fontsize=8)
        axis.set_title(trait, fontsize=10)
    axes[0, 0].set_ylabel("blinks per minute", fontsize=8)
    handles = [
        plt.Rectangle((0, 0), 1, 1, facecolor="white", edgecolor="black", hatch=hatches[k % len(hatches)])
        for k in range(len(sources))
    ]
    figure.legend(handles, sources, loc="upper center", ncol=len(sources), fontsize=8)
    figure.tight_layout(rect=(0, 0, 1, 0.88))
    return _png(figure)


def event_histograms(samples: dict, units: dict) -> bytes:
    """Density histograms: rows are views, columns measures; samples: {view: {measure: {source: values}}}.

    The range of each panel is the real samples' 0.5-99th percentile (the first source is the real one).
    """
    views = list(samples)
    measures = list(units)
    figure, axes = plt.subplots(
        len(views), len(measures), figsize=(3.2 * len(measures), 2.4 * len(views)), squeeze=False
    )
    for row, view in enumerate(views):
        for column, measure in enumerate(measures):
            axis = axes[row, column]
            sources = samples[view][measure]
            reference = next(iter(sources.values()))
            if len(reference) == 0:
                axis.set_visible(False)
                continue
            low, high = np.percentile(reference, [0.5, 99])
            edges = np.linspace(low, max(high, low + 1e-3), 40)
            for source, values in sources.items():
                if np.any((values >= edges[0]) & (values <= edges[-1])):
                    axis.hist(
                        values, bins=edges, density=True, histtype="step", lw=1.2, label=f"{source} ({len(values)})"
                    )
            axis.set_title(f"{measure.replace('_', ' ')} ({units[measure]}), {view}", fontsize=9)
            axis.tick_params(labelsize=7)
            axis.legend(fontsize=6)
    figure.tight_layout()
    return _png(figure)


def traces(tracks: dict[str, np.ndarray], times: dict[str, np.ndarray] | None = None) -> bytes:
    """Per source (rows), a stretch of (T, 4) frames (x, y, pupil mm, blink) over time: x and y (left),
    pupil (right), blinks shaded. ``times``: each source's (T,) seconds (default: 60 Hz frames from 0)."""
    height = max(TRACE_MIN_HEIGHT_IN, TRACE_ROW_IN * len(tracks))
    figure, axes = plt.subplots(len(tracks), 2, figsize=(TRACE_WIDTH_IN, height), sharex=True, squeeze=False)
    for row, (name, frames) in enumerate(tracks.items()):
        seconds = times[name] if times else np.arange(len(frames)) / RATE_HZ
        gaze, pupil = axes[row]
        gaze.plot(seconds, frames[:, 0], color="tab:blue", lw=0.9, label="x")
        gaze.plot(seconds, frames[:, 1], color="tab:orange", lw=0.9, label="y")
        gaze.set_ylim(0, 1)
        gaze.set_ylabel(name, fontsize=8)
        pupil.plot(seconds, frames[:, 2], color="black", lw=0.9)
        pupil.set_ylabel("pupil (mm)", fontsize=8)
        for axis in (gaze, pupil):
            closed = frames[:, 3] > 0.5
            shaded = "blink" if axis is gaze else None
            axis.fill_between(
                seconds, 0, 1, where=closed, transform=axis.get_xaxis_transform(), color="0.8", lw=0, label=shaded
            )
    axes[0, 0].legend(loc="upper right", fontsize=9)
    axes[-1, 0].set_xlabel("time (s)")
    axes[-1, 1].set_xlabel("time (s)")
    figure.tight_layout()
    return _png(figure, TRACE_DPI)
