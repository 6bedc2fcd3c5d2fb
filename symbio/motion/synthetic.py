"""A SYNTHETIC flexion–extension task standing in for the recorded motion of seed 004.

The paper's recording (markers S, E, W at 50 Hz; K = 90 frames over t_K = 1.79 s; 2.5 kg
carried in hand) is not available. :func:`synthetic_task` makes up a smooth motion with
the same description — the elbow flexes from near full extension (θ_E = 10°) to 120° and
back, the shoulder flexes a little (0° → 30° → 0°), the shoulder S drifts by a few mm —
and returns the markers by forward kinematics, always labelled ``synthetic``.
The 2.5 kg in hand is part of the model's S2 already (Table 2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from symbio.geometry.motion import body_motions, point_motion
from symbio.geometry.tree import absolute_from_relative
from symbio.model import Model, Task
from symbio.motion.data import MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.trajectory import Trajectory

SYNTHETIC_NOTE = "SYNTHETIC: stands in for the recorded motion of seed 004, which is not available"

#: seed 004's flexion–extension task: joint name → (start/end θ, peak θ) [rad]
SEED004_PROFILES: dict[str, tuple[float, float]] = {
    "S": (0.0, math.radians(30.0)),  # shoulder: flexes a little
    "E": (math.radians(10.0), math.radians(120.0)),  # elbow: near full extension → 120°
}

#: shoulder (support origin) drift: peak x and y displacement [m] (a few mm)
SUPPORT_DRIFT: tuple[float, float] = (0.004, 0.002)


def joint_profiles(
    model: Model, profiles: Mapping[str, tuple[float, float]] | None = None
) -> dict[str, tuple[float, float]]:
    """(start, peak) θ [rad] of every joint: from ``profiles`` (default: the model's
    ``synthetic_task``, e.g. :data:`SEED004_PROFILES` in the upper limb's file) when given for
    the joint and inside its ``range``; otherwise a generic excursion inside the range: start
    at the point of [lo + m, hi − m] nearest 0 (m = 10 % of the range), peak halfway from
    there to the farther end of that interval."""
    given = dict(model.synthetic_task) if profiles is None else dict(profiles)
    out: dict[str, tuple[float, float]] = {}
    for j in model.joints:
        lo, hi = (max(j.range[0], -math.pi), min(j.range[1], math.pi))
        if j.name in given:
            start, peak = given[j.name]
            if lo <= min(start, peak) and max(start, peak) <= hi:
                out[j.name] = (float(start), float(peak))
                continue
            if profiles is not None:
                raise ValueError(
                    f"profile of joint '{j.name}' ({math.degrees(start):g}°, "
                    f"{math.degrees(peak):g}°) leaves its range "
                    f"({math.degrees(lo):g}°, {math.degrees(hi):g}°)"
                )
        m = 0.1 * (hi - lo)
        a, b = lo + m, hi - m
        start = min(max(0.0, a), b)
        far = b if (b - start) >= (start - a) else a
        out[j.name] = (start, start + 0.5 * (far - start))
    return out


def _raised_cosine(t: np.ndarray, duration: float) -> tuple[np.ndarray, ...]:
    """c = (1 − cos ωt)/2 with ω = 2π/T, and its first two derivatives."""
    w = 2 * math.pi / duration
    return (1 - np.cos(w * t)) / 2, w / 2 * np.sin(w * t), w**2 / 2 * np.cos(w * t)


def synthetic_motion(
    model: Model,
    t: np.ndarray,
    *,
    profiles: Mapping[str, tuple[float, float]] | None = None,
    support_drift: tuple[float, float] = SUPPORT_DRIFT,
) -> tuple[np.ndarray, ...]:
    """The analytic synthetic motion at times ``t`` over one cycle [t₀, t_end]:
    ``(phi, phi_d, phi_dd, r_S, r_S_d, r_S_dd)``, exact.

    Each joint follows θ(t) = start + (peak − start)·(1 − cos 2πτ)/2, τ = (t − t₀)/T,
    out and back; a prescribed support drifts by ``support_drift`` = (Δx, Δy): its origin
    moves by (Δx·(1 − cos 2πτ)/2, Δy·sin 2πτ). A fixed support stays at its position."""
    t = np.asarray(t, float)
    t0, T = t[0], t[-1] - t[0]
    c, cd, cdd = _raised_cosine(t - t0, T)
    prof = joint_profiles(model, profiles)
    names = [model.parent_joint(s.name).name for s in model.segments]
    amp = np.array([prof[n][1] - prof[n][0] for n in names])
    start = np.array([prof[n][0] for n in names])
    theta = start + np.outer(c, amp)
    theta_d, theta_dd = np.outer(cd, amp), np.outer(cdd, amp)
    phi, phi_d, phi_dd = (absolute_from_relative(model, a) for a in (theta, theta_d, theta_dd))
    K = t.size
    r = np.tile(np.asarray(model.support.position, float), (K, 1))
    rd, rdd = np.zeros((K, 2)), np.zeros((K, 2))
    if model.support.motion == "prescribed":
        w = 2 * math.pi / T
        dx, dy = support_drift
        s = np.sin(w * (t - t0))
        r = r + np.column_stack([dx * c, dy * s])
        rd = np.column_stack([dx * cd, dy * w * np.cos(w * (t - t0))])
        rdd = np.column_stack([dx * cdd, -dy * w**2 * s])
    return phi, phi_d, phi_dd, r, rd, rdd


def resolve_task(model: Model, task: str | Task | None) -> Task | None:
    """The model's task ``task`` (a name, or a :class:`~symbio.model.Task` as it is; None:
    the model's first task, or None if it declares none)."""
    if isinstance(task, Task):
        return task
    if task is None:
        return model.tasks[0] if model.tasks else None
    try:
        return model.task(task)
    except KeyError:
        names = ", ".join(t.name for t in model.tasks) or "none"
        raise MotionError(
            f"model '{model.name}' has no task '{task}' (its tasks: {names})",
            file=model.source,
        ) from None


def task_options(
    model: Model, task: str | Task | None, duration, rate, frames, profiles
) -> tuple[Task | None, float, float, int | None, Mapping | None]:
    """(task, duration, rate, frames, profiles): a task's own values where the caller gave
    none (a given value wins)."""
    t = resolve_task(model, task)
    if t is None:
        return None, duration or 1.79, rate or 50.0, frames, profiles
    return (
        t,
        t.duration if duration is None else duration,
        t.rate if rate is None else rate,
        t.frames if frames is None else frames,
        dict(t.angles) if profiles is None else profiles,
    )


def _times(duration: float, rate: float, frames: int) -> np.ndarray:
    # seed 004 gives K = 90 frames at 50 Hz for t_K = 1.79 s; 90 frames at exactly 50 Hz
    # would span 1.78 s. We follow the paper's t_K = 1.79 s with K = 90, i.e.
    # np.linspace(0, 1.79, 90): a step of 1.79/89 s = 20.1 ms (49.7 Hz); ``rate`` is then
    # only the nominal camera rate recorded in the notes.
    return np.linspace(0.0, duration, int(frames))


def _notes(
    model: Model, duration: float, rate: float, t: np.ndarray, noise_std: float, seed: int,
    profiles, task: Task | None = None,
) -> str:
    prof = joint_profiles(model, profiles)
    moves = ", ".join(
        f"theta_{n} {math.degrees(a):.0f}->{math.degrees(b):.0f}->{math.degrees(a):.0f} deg"
        for n, (a, b) in prof.items()
    )
    drift = ""
    if model.support.motion == "prescribed":
        drift = f"; shoulder drift {SUPPORT_DRIFT[0] * 1e3:g}/{SUPPORT_DRIFT[1] * 1e3:g} mm x/y"
    what = f"task '{task.name}'" if task is not None else "flexion-extension task"
    return (
        f"{SYNTHETIC_NOTE}. Synthetic {what} of model '{model.name}': {moves} "
        f"(raised cosine){drift}; K = {t.size} frames on linspace(0, {duration:g} s) "
        f"(nominal {rate:g} Hz); marker noise std {noise_std:g} m, seed {seed}"
    )


def synthetic_trajectory(
    model: Model,
    *,
    task: str | Task | None = None,
    duration: float | None = None,
    rate: float | None = None,
    frames: int | None = None,
    profiles: Mapping[str, tuple[float, float]] | None = None,
) -> Trajectory:
    """The exact (analytic φ, φ̇, φ̈, r_S, …) trajectory of a synthetic task at its K
    sample times — the ground truth behind :func:`synthetic_task`. Labelled synthetic."""
    task, duration, rate, frames, profiles = task_options(
        model, task, duration, rate, frames, profiles
    )
    t = _times(duration, rate, frames if frames is not None else 90)
    motion = synthetic_motion(model, t, profiles=profiles)
    return Trajectory.from_angles(
        model,
        t,
        *motion,
        synthetic=True,
        source="synthetic",
        notes=_notes(model, duration, rate, t, 0.0, 0, profiles, task) + " (exact, no smoothing)",
    )


def synthetic_task(
    model: Model,
    *,
    task: str | Task | None = None,
    duration: float | None = None,
    rate: float | None = None,
    frames: int | None = None,
    noise_std: float = 0.0,
    seed: int = 0,
    profiles: Mapping[str, tuple[float, float]] | None = None,
) -> MarkerData:
    """SYNTHETIC marker trajectories of a task (stands in for the unavailable recording of
    seed 004): ``task`` names one of the model's ``[tasks.NAME]`` (default: its first; a
    model without tasks gets the generic one), whose angles, duration, frames and rate
    apply where not given here. The model's markers by forward kinematics of
    :func:`synthetic_motion` at ``frames`` times np.linspace(0, duration, frames), plus
    Gaussian measurement noise of std ``noise_std`` [m] (seeded by ``seed``,
    reproducible). Works for any model whose markers give every segment's angle; joints a
    task does not list move smoothly inside their ``range``."""
    if noise_std < 0:
        raise ValueError(f"noise_std must be >= 0, got {noise_std!r}")
    task, duration, rate, frames, profiles = task_options(
        model, task, duration, rate, frames, profiles
    )
    t = _times(duration, rate, frames if frames is not None else 90)
    bodies = body_motions(model, *synthetic_motion(model, t, profiles=profiles))
    rng = np.random.default_rng(seed)
    markers = {}
    for m in model.markers:
        pos = point_motion(bodies[m.body], m.at)[0]
        if noise_std > 0:
            pos = pos + rng.normal(0.0, noise_std, size=pos.shape)
        markers[m.name] = pos
    return MarkerData(
        t=t,
        markers=markers,
        synthetic=True,
        source="synthetic",
        notes=_notes(model, duration, rate, t, noise_std, seed, profiles, task),
    )
