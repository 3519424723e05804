"""Personality as effects: each trait's High-minus-Low difference in the data and in the model.

Usage: python benchmarks/personality_effects.py [--data DIR] [--models DIR] [--seed 0] [--boot 2000]

Per participant of the data (gan.data.windows' 5 s windows every 5 s, losses up to 0.2 s bridged, in the animation
view) and per synthetic "participant" (60 s clips of that participant's code from MODELDIR/joint, as
benchmarks/strong_realism.py makes them, read as the .glb plays them), one value per measure: blinks per
minute, the median over windows of the mean blink duration (windows with a blink), of the mean fixation
duration, of the mean saccade amplitude (device units), of the spread (std of x plus std of y, device units)
and of the mean pupil (mm). A trait's effect is the mean over its High participants minus the mean over its
Low ones; its 95 % interval comes from resampling the participants of each bin with replacement. Printed as
markdown: per trait and measure the data's effect and interval and the model's, whether the signs agree
where the data's interval excludes zero, and whether the model's effect lies inside the data's interval.
"""

import argparse
import os
from pathlib import Path

import numpy as np
from strong_realism import WINDOW, synthetic

from gan.data.animation_view import animation_view
from gan.data.labels import TRAITS
from gan.data.windows import load_recordings, make_windows
from gan.evaluation import rich_features
from gan.sampling import SHIPPED, load_model
from gazeexport.core.rates import RATE_HZ

REPO = Path(__file__).resolve().parents[1]
MEASURES = {  # name -> (feature, restrict to windows with a blink)
    "blinks/min": ("blinks", False),
    "blink duration (s)": ("blink_duration_mean", True),
    "fixation duration (s)": ("fixation_duration_mean", False),
    "saccade amplitude": ("saccade_amplitude_mean", False),
    "spread (std x + y)": ("spread", False),
    "pupil (mm)": ("pupil_mean", False),
}


def per_participant(features: np.ndarray, groups: np.ndarray) -> dict[int, dict[str, float]]:
    """participant -> measure -> value (module docstring)."""
    column = {name: features[:, k] for k, name in enumerate(rich_features.NAMES)}
    column["spread"] = column["std_x"] + column["std_y"]
    result = {}
    for participant in np.unique(groups):
        mine = groups == participant
        values = {}
        for measure, (feature, needs_blink) in MEASURES.items():
            chosen = column[feature][mine & (column["blinks"] > 0)] if needs_blink else column[feature][mine]
            if feature == "blinks":
                values[measure] = float(chosen.sum() / (mine.sum() * WINDOW / RATE_HZ / 60))
            else:
                values[measure] = float(np.median(chosen)) if len(chosen) else np.nan
        result[int(participant)] = values
    return result


def effect(values: dict[int, dict[str, float]], bins: dict[int, tuple], trait: int, measure: str, rng, boot: int):
    """(High minus Low mean, 2.5 %, 97.5 % bootstrap quantiles) over participants."""
    high = np.array([v[measure] for p, v in values.items() if bins[p][trait] == 2 and np.isfinite(v[measure])])
    low = np.array([v[measure] for p, v in values.items() if bins[p][trait] == 0 and np.isfinite(v[measure])])
    if not len(high) or not len(low):
        return np.nan, np.nan, np.nan
    draws = [rng.choice(high, len(high)).mean() - rng.choice(low, len(low)).mean() for _ in range(boot)]
    return float(high.mean() - low.mean()), *np.quantile(draws, [0.025, 0.975]).tolist()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_data = os.environ.get("GAZEEXPORT_DATA") or REPO / ".." / "shared" / "datasets" / "hoppe2018"
    parser.add_argument("--data", type=Path, default=Path(default_data))
    parser.add_argument("--models", type=Path, default=SHIPPED)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--boot", type=int, default=2000)
    args = parser.parse_args()
    recordings, _ = load_recordings(args.data)
    frames, bins, owners = make_windows(recordings, WINDOW, WINDOW)
    participant_bins = {int(p): tuple(bins[owners == p][0]) for p in np.unique(owners)}
    real = per_participant(rich_features.features(animation_view(frames)), owners)
    made = synthetic(load_model(args.models / "joint"), owners, bins, args.seed, True)[" played"]
    model = per_participant(rich_features.features(made.frames), made.groups)
    rng = np.random.default_rng(args.seed)
    print(f"{len(real)} participants; model {args.models / 'joint'}, {len(made.frames)} windows as the .glb plays\n")
    print("| trait | measure | data H-L [95 %] | model H-L [95 %] | sign | inside |")
    print("| --- | --- | --- | --- | --- | --- |")
    inside = cells = signs = clear = 0
    for index, trait in enumerate(TRAITS):
        for measure in MEASURES:
            data_effect, low, high = effect(real, participant_bins, index, measure, rng, args.boot)
            model_effect, model_low, model_high = effect(model, participant_bins, index, measure, rng, args.boot)
            excludes_zero = low > 0 or high < 0
            same_sign = np.sign(model_effect) == np.sign(data_effect)
            within = low <= model_effect <= high
            cells, inside = cells + 1, inside + int(within)
            clear, signs = clear + int(excludes_zero), signs + int(excludes_zero and same_sign)
            sign_text = ("yes" if same_sign else "NO") if excludes_zero else "–"
            print(
                f"| {trait} | {measure} | {data_effect:.3g} [{low:.3g}, {high:.3g}] | {model_effect:.3g} "
                f"[{model_low:.3g}, {model_high:.3g}] | {sign_text} | {'yes' if within else 'no'} |"
            )
    print(f"\nsame sign in {signs} of the {clear} cells whose data interval excludes zero; model inside the data's")
    print(f"interval in {inside} of {cells} cells ({inside / cells:.0%}; target at least 2/3)")


if __name__ == "__main__":
    main()
