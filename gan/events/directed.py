"""Directed gaze: fixation events that hold look-at targets and glance away as the personality does.

Input: the targets (gazeexport.core.targets.LookAt: from each row's time to the next the eyes hold that
row's point, with the share ``attention`` of each hold on it) and the model's own fixation events for
the label (duration s, landing x, y: gan.events.sampling's scanpaths), drawn in order as they are needed.
Output: events (duration s, landing x, y) and, per event, whether it holds a target, for
gan.events.render, which adds drift, saccade profiles, blinks (coupled to large shifts) and the pupil
as for free-looking gaze. The events' own timing is kept: the first starts at frame 0 and a fixation
that holds a target drifts towards no next landing.

- Before the first target's time the eyes look about as the model's events say.
- At each target's time, after a saccadic latency, a saccade takes the eyes to the new target.
  The latency follows the LATER model (Carpenter & Williams 1995: its reciprocal is normally
  distributed): rate ``LATENCY_RATE_HZ`` (mean, standard deviation), so a median of 200 ms, held to
  ``LATENCY_BOUNDS_S``.
  A shift over ``UNDERSHOOT_MIN_DEG`` lands short by ``UNDERSHOOT_SHARE`` of its amplitude, as primary
  saccades undershoot large targets by about a tenth (Becker 1989), and a corrective saccade follows
  after a gamma-distributed ``CORRECTION_S`` (mean; 100-150 ms in Becker 1989) fixation. The fixation a
  change ends counts as held: the new target appears unannounced, so the eyes do not drift towards it.
- During a hold, fixations on the target (each as long as the model's next fixation, landing within
  ``REFIXATION_SD_DEG`` of the target, which keeps the small corrective saccades of real holds)
  alternate with glances: after each fixation on the target, with probability q, the eyes leave for
  a run of the model's own fixations (where they land and how long they stay), each followed by
  another with probability c, and come back. A hold of m fixations on target then has, on average,
  m q glance runs of 1 / (1 - c) fixations, so the share of fixations on target is
  1 / (1 + q / (1 - c)) = attention: q = (1 - attention) / attention and c = 0 down to attention 1/2;
  below it q = 1 and c = 1 - attention / (1 - attention). (Measured on rendered clips, with the
  saccades' time counted, in benchmarks/directed_gaze.py.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gazeexport.core.gaze import angles_to_device, device_to_angles
from gazeexport.core.targets import LookAt

from .fits import MotionFit
from .render import landing_amplitudes, saccade_durations, toward_next_shares
from .scanpath import RATE_HZ

LATENCY_RATE_HZ = (5.0, 1.0)
LATENCY_BOUNDS_S = (0.1, 0.5)
UNDERSHOOT_MIN_DEG = 10.0
UNDERSHOOT_SHARE = 0.1
CORRECTION_S = 0.13
CORRECTION_SHAPE = 8.0
REFIXATION_SD_DEG = 0.2
FRAME_S = 1.0 / RATE_HZ


def glance_odds(attention: float) -> tuple[float, float]:
    """(q, c): the probability of a glance after a fixation on target and of one more fixation within
    a glance, for the share ``attention`` of fixations on target (module docstring)."""
    if attention >= 0.5:
        return (1.0 - attention) / attention, 0.0
    return 1.0, 1.0 - attention / (1.0 - attention)


def latency_s(rng: np.random.Generator) -> float:
    """One saccadic latency (s) from the LATER model (module docstring)."""
    rate = rng.normal(*LATENCY_RATE_HZ)
    return float(np.clip(1.0 / max(rate, 1e-3), *LATENCY_BOUNDS_S))


@dataclass
class _Plan:
    """Events as they are laid out: landings (x, y), durations (s), whether each holds a target, and
    the start (s) of the last one, as gan.events.render will time them."""

    motion: MotionFit
    landings: list[tuple[float, float]] = field(default_factory=list)
    durations: list[float] = field(default_factory=list)
    held: list[bool] = field(default_factory=list)
    start_s: float = 0.0
    shifts_s: list[float] = field(default_factory=list)  # when each saccade to a new target starts
    shift_targets: list[int] = field(default_factory=list)  # and the target's row

    def land(self, point: tuple[float, float], held: bool) -> None:
        self.landings.append(point)
        self.held.append(held)

    def close(self, duration_s: float, next_point: tuple[float, float]) -> None:
        """Fix the last event's duration; the next one starts after the saccade towards ``next_point``."""
        self.durations.append(duration_s)
        share = 0.0 if self.held[-1] else float(toward_next_shares(self.motion, np.array([duration_s]))[0])
        yaw, pitch = device_to_angles(*np.array([self.landings[-1], next_point]).T)
        amplitude = landing_amplitudes(yaw, pitch) * (1.0 - share)
        self.start_s += duration_s + float(saccade_durations(amplitude)[0])


def _near(point: tuple[float, float], rng: np.random.Generator) -> tuple[float, float]:
    """A landing within REFIXATION_SD_DEG (per axis, Gaussian) of a device point."""
    yaw, pitch = device_to_angles(*point)
    x, y = angles_to_device(yaw + rng.normal(0.0, REFIXATION_SD_DEG), pitch + rng.normal(0.0, REFIXATION_SD_DEG))
    return float(x), float(y)  # beyond the eyes' field where the target is: the renderer or the head brings it in


def _glance(drawn: np.ndarray, headings_deg: np.ndarray | None, target: int) -> tuple[float, float]:
    """A glance's landing: the model's own (x, y), around where the head points during the hold, if it turns."""
    if headings_deg is None or target < 0:
        return float(drawn[1]), float(drawn[2])
    yaw, pitch = device_to_angles(drawn[1], drawn[2])
    x, y = angles_to_device(yaw + headings_deg[target, 0], pitch + headings_deg[target, 1])
    return float(x), float(y)


def _short_of(start: tuple[float, float], target: tuple[float, float]) -> tuple[float, float] | None:
    """The primary saccade's landing from ``start`` towards ``target``, or None when it lands on target."""
    yaw, pitch = device_to_angles(*np.array([start, target]).T)
    if landing_amplitudes(yaw, pitch)[0] <= UNDERSHOOT_MIN_DEG:
        return None
    keep = 1.0 - UNDERSHOOT_SHARE
    x, y = angles_to_device(yaw[0] + keep * (yaw[1] - yaw[0]), pitch[0] + keep * (pitch[1] - pitch[0]))
    return float(x), float(y)


@dataclass(frozen=True)
class DirectedEvents:
    """A directed clip's events for gan.events.render: ``events`` (n, 3) duration s, x, y; ``held`` (n,) True
    where an event holds a target; ``shifts_s`` (k,) when each saccade to a new target starts and
    ``shift_targets`` (k,) that target's row (gan.events.head turns the head with them); a first target held
    from the clip's start has its shift at -inf."""

    events: np.ndarray
    held: np.ndarray
    shifts_s: np.ndarray
    shift_targets: np.ndarray


def directed_events(
    model_events,
    look_at: LookAt,
    seconds: float,
    motion: MotionFit,
    rng: np.random.Generator,
    headings_deg: np.ndarray | None = None,
) -> DirectedEvents:
    """The events of a clip that holds ``look_at``'s targets for ``seconds`` (module docstring).
    ``model_events()`` gives the model's next fixation event (duration s, x, y); ``headings_deg`` (targets, 2):
    where a turning head points (yaw, pitch) during each target's hold, which its glances are around."""
    targets = look_at.targets
    points = list(zip(targets.x.tolist(), targets.y.tolist()))
    q, c = glance_odds(look_at.attention)
    plan = _Plan(motion)
    target = 0 if targets.time[0] <= 0.0 else -1
    if target == 0:  # held from before the clip: its shift began long before
        plan.shifts_s.append(-np.inf)
        plan.shift_targets.append(0)
    drawn = model_events()
    plan.land(points[0] if target == 0 else (float(drawn[1]), float(drawn[2])), target == 0)
    pending, glancing = float(drawn[0]), False  # the drawn duration of the event being laid out

    def change_time(index: int) -> float:
        return float(targets.time[index]) + latency_s(rng) if index < len(targets) else np.inf

    change_s = change_time(target + 1)
    while plan.start_s < seconds:
        if plan.start_s + pending >= change_s:  # the target changes during this fixation
            target, glancing = target + 1, False
            aim = points[target]
            short = _short_of(plan.landings[-1], aim)
            duration = max(change_s - plan.start_s, FRAME_S)
            plan.held[-1] = True  # the new target appears unannounced: no drift towards it beforehand
            plan.shifts_s.append(plan.start_s + duration)
            plan.shift_targets.append(target)
            plan.close(duration, short or aim)
            if short is not None:
                plan.land(short, False)
                plan.close(rng.gamma(CORRECTION_SHAPE, CORRECTION_S / CORRECTION_SHAPE), aim)
            plan.land(aim, True)
            pending, change_s = float(model_events()[0]), change_time(target + 1)
            continue
        drawn = model_events()
        glancing = target < 0 or rng.random() < (c if glancing else q)
        point = _glance(drawn, headings_deg, target) if glancing else _near(points[target], rng)
        plan.close(pending, point)
        plan.land(point, not glancing)
        pending = float(drawn[0])
    plan.durations.append(pending)
    events = np.column_stack([plan.durations, np.array(plan.landings)])
    return DirectedEvents(events, np.array(plan.held), np.array(plan.shifts_s), np.array(plan.shift_targets, int))
