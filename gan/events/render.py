"""The physiological renderer: fixation events -> a 60 Hz track (x, y, pupil mm, blink flags).

Deterministic for a seed (all randomness from the ``rng`` passed in); the checkpoint's fits come typed
(gan.events.fits.MotionFit, PupilFit). Per event i (gan.events.scanpath):
fixation i starts at s_i and holds for its duration d_i, then a saccade carries the gaze to the
next landing point; s_{i+1} = s_i + d_i + D_i.

- Saccades: duration from the main sequence D = ``MS_SLOPE_S_PER_DEG`` * A + ``MS_INTERCEPT_S``
  (2.5 ms/deg + 21 ms), A the angle between landing points. The textbook 2.2 ms/deg measured
  1.98 ms/deg + 13.8 ms through the 60 Hz detector (gan.evaluation.realism.main_sequence), the recordings
  2.35 ms/deg + 12.9 ms, so the slope is raised to match what the detector sees in the data.
  The velocity profile is asymmetric,
  the Beta(2, 3) one (position 6w^2 - 8w^3 + 3w^4 over w in [0, 1]): speed peaks at a third of
  the saccade, as real saccades accelerate faster than they stop.
- Fixations hold with drift: the gaze velocity (deg/frame, yaw and pitch) is the fitted AR(1)
  process whose innovations are drawn from the recordings' residual quantiles (so its heavy
  tails bring micro-saccades), scaled by exp(a) with a a slow AR(1) process (time constant
  ``ACTIVITY_S``) of the fitted spread, so calm and busy stretches alternate as in the
  recordings; its integral since the landing frame moves the gaze. On top of it a fixation
  of duration d drifts at a steady pace towards the next landing point, covering the share
  gain * (1 - exp(-d / time_constant)) of the way by its end (``motion.toward_next``, fitted by
  gan.events.scanpath.fit_toward_next), so the saccade that follows covers the rest: its main-sequence
  duration is that of the remaining amplitude.
- Held fixations (a directed clip's fixations on a target, gan.events.directed): the fitted in-fixation
  motion is mostly the recordings' tracker noise (a median step of 0.2 deg per frame), and integrated
  it wanders 4 deg (95th percentile) from where a fixation landed, which a look at a target cannot
  do. A held fixation moves with the same velocity process scaled by ``HOLD_DRIFT_SCALE`` and through a
  leaky integral of time constant ``HOLD_DRIFT_S`` (the eyes' fixational corrections pull the gaze back
  onto the target): still never still, but within about a degree of the target.
- Pupil (mm): the label's slow level (gan.events.training_data.fit_pupil) plus the clip's offset (drawn once,
  of the fitted spread between segments) and the stationary AR(1) wander within a clip (the fitted
  spread and time constant) through the same 1 s mean the fit saw, plus
  the hippus (Gaussian noise with the recordings' amplitude spectrum, its scale varying with a
  gan.events.noise.HIPPUS_SCALE_S time constant as gan.events.scanpath.hippus_fit fitted it), reflected into the
  recordings' range of slow levels (clipping left the pupil flat at a bound for seconds), then
  no per-frame change over ``PUPIL_MAX_STEP_MM`` (about 5 mm/s, the light reflex's fastest
  constriction).
- Blinks: the renewal model's flags (gan.common.blinks), each moved onto a saccade of over
  ``gan.events.scanpath.COUPLED_SHIFT_DEG`` starting within ``COUPLE_WINDOW_S`` with the fitted
  coupling probability (blinks accompany large gaze shifts); then each run ends
  gazeexport.core.blink.covered_after_s() (49 ms, 3 frames) earlier, keeping at least one frame: the
  drawn durations are the recordings' Blink runs, the time the tracker could not see the pupil, and
  the exported lids keep the pupil covered that long after a flagged run ends, so a played blink
  covers the pupil as long as a recorded one did.
- Loops (``loop=True``): the last frame equals the first, and the frame before it leads into
  it as any frame leads into the next: the event under the last frame is the first event again
  at the same phase (the fixation durations in between scaled to fit), its drift repeats the
  first one's, the pupil closes its remaining gap over the last ``LOOP_BLEND_S``, and no blink
  is closer to either end than its lid motion (gazeexport.core.blink).
- Seen: last, the frames go through gan.data.animation_view (a loop's wrapping round its seam), the view that
  every fit (gan.events.scanpath) and calibration (gan.events.calibration) measured the recordings and the
  renderer through, so the exported file plays what they measured: fixations without the drift's frame-to-frame
  jitter, a pupil without a ripple above a few hertz. Pupil steps stay within ``PUPIL_MAX_STEP_MM``.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.blink import CLOSE_S, LEAD_S, OPEN_S, covered_after_s
from gazeexport.core.gaze import angles_to_device, angles_to_directions, device_to_angles
from gazeexport.core.runs import runs

from ..common.blinks import REFRACTORY_S
from ..data.animation_view import MEDIAN_FRAMES, PUPIL_MEAN_FRAMES, animation_view, running_mean
from ..data.saccades import SACCADE_DEG_S, step_speed
from . import noise
from .fits import MotionFit, PupilFit
from .scanpath import COUPLED_SHIFT_DEG, PUPIL_LEVEL_S, RATE_HZ, toward_next_share

MS_SLOPE_S_PER_DEG = 0.0025
MS_INTERCEPT_S = 0.021
PUPIL_MAX_STEP_MM = 0.1
COUPLE_WINDOW_S = 0.5
LOOP_BLEND_S = 2.0
ACTIVITY_S = 5.0
HOLD_DRIFT_SCALE = 0.2
HOLD_DRIFT_S = 0.1
LEVEL_MEAN_FRAMES = int(PUPIL_LEVEL_S * RATE_HZ) | 1  # 61: the slow level's running mean, as fitted


def saccade_profile(w: np.ndarray) -> np.ndarray:
    """Share of the saccade's amplitude covered at time fraction w in [0, 1] (Beta(2, 3) speed)."""
    w = np.clip(w, 0.0, 1.0)
    return w * w * (6.0 - 8.0 * w + 3.0 * w * w)


def landing_amplitudes(yaw: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """(n - 1,) angles (deg) between consecutive landing points."""
    d = angles_to_directions(yaw, pitch)
    return np.degrees(np.arccos(np.clip(np.sum(d[1:] * d[:-1], axis=-1), -1.0, 1.0)))


def _rate_limit(values: np.ndarray, step: float) -> np.ndarray:
    out, value = np.empty(len(values)), float(values[0])
    for k, target in enumerate(values.tolist()):
        value += min(max(target - value, -step), step)
        out[k] = value
    return out


def _timeline(events: np.ndarray, yaw, pitch, frames: int, phase: float, loop: bool, share: np.ndarray):
    """Fixation starts s (s), durations d (s), saccade durations D (s) and the count of events used;
    ``share``: (n,) the share of the jump to the next landing point that each fixation drifts."""
    durations = events[:, 0].astype(np.float64).copy()
    saccades = saccade_durations(landing_amplitudes(yaw, pitch) * (1.0 - share[:-1]))
    end = (frames - 1) / RATE_HZ
    if not loop:
        first = -phase * durations[0]
        starts = first + np.concatenate([[0.0], np.cumsum(durations[:-1] + saccades)])
        used = min(len(events), int(np.searchsorted(starts, end, side="right")) + 1)
        return starts[:used], durations[:used], saccades[: used - 1], used
    # the event at the last frame is event 0 again, at the same phase; scale the fixations between
    span = np.cumsum(durations[:-1] + saccades)  # start of event m minus start of event 0, m = 1, 2, ...
    m = max(2, int(np.argmin(np.abs(span - end))) + 1)
    fixed = np.sum(saccades[: m - 1]) + _loop_return(yaw, pitch, m, share[m - 1])
    durations[:m] *= max(end - fixed, 1e-3) / np.sum(durations[:m])
    saccades = np.append(saccades[: m - 1], fixed - np.sum(saccades[: m - 1]))
    first = -phase * durations[0]
    starts = first + np.concatenate([[0.0], np.cumsum(durations[:m] + saccades)])
    return starts, np.append(durations[:m], durations[0]), saccades, m + 1


def saccade_durations(amplitudes_deg: np.ndarray) -> np.ndarray:
    """Main-sequence durations (s) of saccades of ``amplitudes_deg``."""
    return MS_SLOPE_S_PER_DEG * amplitudes_deg + MS_INTERCEPT_S


def _loop_return(yaw, pitch, m: int, share: float) -> float:
    """Duration (s) of the saccade from event m - 1 back to event 0's landing point, event m - 1 having drifted
    ``share`` of the way."""
    amplitude = landing_amplitudes(np.array([yaw[m - 1], yaw[0]]), np.array([pitch[m - 1], pitch[0]]))[0]
    return float(saccade_durations(amplitude * (1.0 - share)))


def _drift(motion: MotionFit, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 2) in-fixation gaze velocity (deg/frame, yaw and pitch)."""
    spread = motion.drift_activity_log_sd
    # mean 1, so the pooled residuals keep their scale on average
    gain = np.exp(noise.slow_noise(ACTIVITY_S, spread, count, rng) - spread * spread / 2)
    columns = []
    for fit in (motion.drift_yaw, motion.drift_pitch):
        table = np.array(fit.residual_quantiles)
        innovations = np.interp(rng.random(count), np.linspace(0.0, 1.0, len(table)), table)
        columns.append(noise.ar1_filter(fit.phi, innovations * gain))
    return np.stack(columns, axis=1)


def toward_next_shares(motion: MotionFit, durations_s: np.ndarray) -> np.ndarray:
    """(n,) share of the jump to the next landing point each fixation drifts (0 without a fit)."""
    fit = motion.toward_next
    if fit is None:
        return np.zeros(len(durations_s))
    return toward_next_share(fit.gain, fit.time_constant_s, durations_s)


def render_gaze(
    events: np.ndarray,
    motion: MotionFit,
    frames: int,
    rng: np.random.Generator,
    loop: bool = False,
    held: np.ndarray | None = None,
) -> np.ndarray:
    """(frames, 2) yaw, pitch (deg) of the gaze along (n, 3) events (duration s, x, y). ``held``: (n,) True
    for a directed clip's fixations on a target (gan.events.directed): then the first event starts at
    frame 0, so the events' own timing is kept, and a held fixation drifts towards no next landing."""
    yaw, pitch = device_to_angles(events[:, 1], events[:, 2])
    phase = rng.random()
    share = toward_next_shares(motion, events[:, 0])
    if held is not None:
        phase, share = 0.0, np.where(held, 0.0, share)
    starts, durations, saccades, used = _timeline(events, yaw, pitch, frames, phase, loop, share)
    index = np.arange(used) if not loop else np.append(np.arange(used - 1), 0)
    base = np.stack([yaw, pitch], axis=1)
    # per used event: the landing point, the next one (a loop's last event heads where event 0 does) and its share
    following = np.append(index[1:], 1) if loop else np.minimum(index + 1, len(events) - 1)
    heading = (base[following] - base[index]) * share[index][:, None]  # deg drifted towards the next landing
    base = base[index]
    offset = int(np.floor(starts[0] * RATE_HZ))  # first rendered frame (<= 0)
    times = np.arange(offset, frames) / RATE_HZ
    landing = np.ceil(starts * RATE_HZ - 1e-9).astype(int) - offset  # rendered-frame index of each landing
    velocity = _drift(motion, len(times), rng)
    if loop:  # the repeated first event drifts as it did
        length = len(times) - landing[-1]
        velocity[landing[-1] :] = velocity[landing[0] : landing[0] + length]
    moved = np.cumsum(velocity, axis=0)
    event = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, used - 1)
    since = times - starts[event]
    drift = moved - moved[np.minimum(landing[event], len(times) - 1)]
    if held is not None:
        drift = _held_drift(drift, velocity, landing, event, held[index])
    pace = np.clip(since / np.maximum(durations[event], 1e-9), 0.0, 1.0)[:, None]
    gaze = base[event] + drift + heading[event] * pace
    leaving = np.minimum(np.ceil((starts + durations) * RATE_HZ - 1e-9).astype(int) - offset - 1, len(times) - 1)
    in_saccade = (since >= durations[event]) & (event < used - 1)
    if in_saccade.any():
        e = event[in_saccade]
        random = moved[np.maximum(leaving[e], 0)] - moved[np.minimum(landing[e], len(times) - 1)]
        if held is not None:
            random = np.where(held[index][e][:, None], drift[np.maximum(leaving[e], 0)], random)
        origin = base[e] + random + heading[e]
        share_done = saccade_profile((since[in_saccade] - durations[e]) / saccades[e])[:, None]
        gaze[in_saccade] = (1 - share_done) * origin + share_done * base[e + 1]
    return gaze[-offset:]


def _held_drift(drift, velocity: np.ndarray, landing: np.ndarray, event: np.ndarray, held: np.ndarray) -> np.ndarray:
    """(frames, 2) ``drift`` (deg) with the frames of held fixations (``held``, per used event) replaced by
    the motion that holds a target: ``velocity`` scaled by ``HOLD_DRIFT_SCALE`` through a leaky integral
    of time constant ``HOLD_DRIFT_S``, restarted at each landing (module docstring)."""
    leak = float(np.exp(-1.0 / (HOLD_DRIFT_S * RATE_HZ)))
    leaky = np.stack([noise.ar1_filter(leak, velocity[:, axis]) for axis in range(2)], axis=1)
    start = np.minimum(landing[event], len(leaky) - 1)
    since = np.maximum(np.arange(len(leaky)) - start, 0)
    restarted = leaky - leaky[start] * (leak**since)[:, None]
    return np.where(held[event][:, None], HOLD_DRIFT_SCALE * restarted, drift)


def render_pupil(
    pupil: PupilFit, level_mm: float, motion: MotionFit, frames: int, rng: np.random.Generator, loop: bool = False
) -> np.ndarray:
    """(frames,) pupil diameter (mm): slow level plus hippus, rate-limited (module docstring); ``level_mm``:
    the label's mean level under ``pupil`` (gan.events.sampling.pupil_offset)."""
    pad = LEVEL_MEAN_FRAMES  # the level is a 1 s mean of the pupil: smooth the AR(1) alike, away from the ends
    slow = noise.slow_noise(pupil.wander_tau_s, pupil.wander_sd_mm, frames + 2 * pad, rng)
    slow = running_mean(slow, LEVEL_MEAN_FRAMES)[pad : pad + frames] + rng.normal(0.0, pupil.clip_offset_sd_mm)
    fit = motion.hippus
    hippus = noise.hippus(np.array(fit.amplitude), fit.std_mm, fit.log_scale_sd, frames, rng)
    diameter = reflect(level_mm + slow + hippus, *pupil.range_mm)
    if loop:
        blend = np.clip((np.arange(frames) - (frames - 1 - LOOP_BLEND_S * RATE_HZ)) / (LOOP_BLEND_S * RATE_HZ), 0, 1)
        diameter = diameter + (diameter[0] - diameter[-1]) * blend * blend * (3 - 2 * blend)
    diameter = _rate_limit(diameter, PUPIL_MAX_STEP_MM)
    if loop:  # the last frame is the first; a backward pass keeps every step within the bound
        diameter[-1] = diameter[0]
        diameter = _rate_limit(diameter[::-1], PUPIL_MAX_STEP_MM)[::-1]
    return np.clip(diameter, *pupil.range_mm)


def couple_blinks(
    flags: np.ndarray, yaw: np.ndarray, pitch: np.ndarray, probability: float, rng: np.random.Generator
) -> np.ndarray:
    """Blink flags with each blink, at ``probability``, moved to start as a large saccade starts nearby."""
    directions = angles_to_directions(yaw, pitch)
    starts, stops = runs(step_speed(directions[None])[0] > SACCADE_DEG_S)  # gan.data.saccades' saccades
    landed = directions[np.minimum(stops, len(yaw) - 1)]
    shift = np.degrees(np.arccos(np.clip(np.sum(landed * directions[starts], axis=-1), -1, 1)))
    big = starts[shift > COUPLED_SHIFT_DEG]
    onsets, ends = runs(flags > 0)
    window, margin = COUPLE_WINDOW_S * RATE_HZ, int(REFRACTORY_S * RATE_HZ)
    out = np.zeros_like(flags)
    for onset, end in zip(onsets, ends):
        length = end - onset
        if len(big) and rng.random() < probability:
            nearest = int(big[np.argmin(np.abs(big - onset))])
            moved = max(0, min(nearest - 1, len(flags) - length))
            others = flags.copy()
            others[onset:end] = 0
            span = slice(max(0, moved - margin), moved + length + margin)
            if abs(nearest - onset) <= window and not others[span].any() and not out[span].any():
                onset = moved  # never onto or next to another blink: the rate stays the renewal model's
        out[onset : onset + length] = 1
    return out


def shorten_blinks(flags: np.ndarray, frames: int) -> np.ndarray:
    """Flags with each blink run ended ``frames`` earlier, at least one frame kept."""
    out = np.zeros_like(flags)
    for onset, end in zip(*runs(flags > 0)):
        out[onset : max(onset + 1, end - frames)] = 1
    return out


def reflect(values: np.ndarray, low: float = 0.0, high: float = 1.0) -> np.ndarray:
    """Values folded back into [low, high] at its ends: a process that reaches a bound bounces off it
    instead of sticking to it, as clipping would (gaze at the view's edges, the pupil at its range)."""
    width = high - low
    folded = np.abs(np.asarray(values) - low) % (2.0 * width)
    return low + np.where(folded > width, 2.0 * width - folded, folded)


def drop_edge_blinks(flags: np.ndarray) -> np.ndarray:
    """Flags without the blinks whose lid motion would cross either end of a looping clip."""
    out = flags.copy()
    before = int(np.ceil(LEAD_S * RATE_HZ)) + 1
    after = int(np.ceil(max(OPEN_S, CLOSE_S - LEAD_S) * RATE_HZ)) + 1
    for onset, end in zip(*runs(flags > 0)):
        if onset < before or end > len(flags) - 1 - after:
            out[onset:end] = 0
    return out


def render(
    events: np.ndarray,
    motion: MotionFit,
    pupil: PupilFit,
    level_mm: float,
    flags: np.ndarray,
    rng: np.random.Generator,
    loop: bool = False,
    held: np.ndarray | None = None,
    within_view: bool = True,
) -> np.ndarray:
    """(frames, 4) x, y (device space), pupil (mm), blink (0/1) for fixation events (n, 3: duration s, x, y)
    under the checkpoint's motion and pupil fits, the label's mean pupil level ``level_mm`` and renewal-model
    blink flags (frames = len(flags)); ``loop``: the last frame equals the first; ``held``: a directed clip's
    fixations on target (render_gaze); ``within_view`` False: the gaze as it is, even outside the eyes' field
    (a turning head, gan.events.head, brings it back into the eyes' range)."""
    frames = len(flags)
    gaze = render_gaze(events, motion, frames, rng, loop, held)
    diameter = render_pupil(pupil, level_mm, motion, frames, rng, loop)
    blink = couple_blinks(flags, gaze[:, 0], gaze[:, 1], motion.blink_coupling.probability, rng)
    blink = shorten_blinks(blink, int(round(covered_after_s() * RATE_HZ)))
    x, y = angles_to_device(gaze[:, 0], gaze[:, 1])
    if within_view:
        x, y = reflect(x), reflect(y)
    out = np.stack([x, y, diameter, blink.astype(np.float64)], axis=1)
    if loop:
        out[:, 3] = drop_edge_blinks(out[:, 3])
        out[-1] = out[0]
    return seen(out, loop)


def seen(frames: np.ndarray, loop: bool = False) -> np.ndarray:
    """(T, 4) rendered frames through gan.data.animation_view, the view every fit and calibration measured the
    recordings and the renderer through, so the exported file plays what they measured; ``loop``: frames whose
    last equals the first, viewed as the repeating clip they play (the view wraps around the seam)."""
    if not loop:
        return animation_view(frames)
    period = len(frames) - 1
    pad = MEDIAN_FRAMES // 2 + PUPIL_MEAN_FRAMES // 2  # how far the view reaches on either side
    wrapped = animation_view(frames[np.arange(-pad, period + pad) % period])[pad : pad + period]
    return np.concatenate([wrapped, wrapped[:1]])
