"""Generated benchmark models: seeded random planar chains of any length.

The upper limb of seed 004 has two segments; scaling studies (generation time, kernel
size, solver time against the number of segments) need models of any size with the same
ingredients. :func:`planar_chain` builds one, deterministically from a seed, through
:func:`~symbio.model.parse.build_model`, so it is validated exactly like a model file.

Every number is synthetic: plausible magnitudes for a limb-like chain, not anatomy.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from symbio.model.parse import build_model
from symbio.model.types import Model

#: Range of the relative joint angle θ [rad] over which every generated moment-arm
#: polynomial is positive: θ ∈ [−30°, 150°], i.e. included angle α = π − θ ∈ [30°, 210°].
POLYNOMIAL_THETA_RANGE: tuple[float, float] = (-math.pi / 6, 5 * math.pi / 6)

#: The same range as included angle α = π − θ [rad] (the polynomials' variable).
INCLUDED_ANGLE_RANGE: tuple[float, float] = (
    math.pi - POLYNOMIAL_THETA_RANGE[1],
    math.pi - POLYNOMIAL_THETA_RANGE[0],
)

#: Range of each crossed joint's relative angle θ [rad], [0°, 120°], over which the
#: moment arm of every generated ``points`` path keeps the sign of its action. (A straight
#: piece between points on two hinged bodies passes through the hinge at two angles π
#: apart, so no straight path keeps its sign over a full half turn.)
POINTS_THETA_RANGE: tuple[float, float] = (0.0, 2 * math.pi / 3)

#: The ``range`` given to every joint: where all of the above hold.
JOINT_RANGE: tuple[float, float] = POINTS_THETA_RANGE

_SIDE = {"flexor": 1.0, "extensor": -1.0}
_PATH_TYPES = ("points", "effective")


def planar_chain(
    n_segments: int,
    muscles_per_segment: int = 3,
    moving_support: bool = True,
    seed: int = 0,
    *,
    extras: bool = False,
) -> Model:
    """A planar serial chain S1…Sn hinged to the support S0, with seeded random
    (but plausible) parameters and ``muscles_per_segment`` muscles per segment.

    Bodies and joints: segment ``Sk`` (k = 1…n) hangs from joint ``Jk``; ``J1`` sits at
    the support origin, ``Jk`` (k ≥ 2) at the distal end (l, 0) of ``S(k-1)``; every
    joint's ``range`` is :data:`JOINT_RANGE` (θ ∈ [0°, 120°]). The coordinate order is
    θ_J1 … θ_Jn (relative) or φ_S1 … φ_Sn (absolute). Segment parameters: mass
    0.5–5 kg, length 0.2–0.5 m, centre of mass (ξ_C, η_C) with ξ_C ∈ [0.35, 0.6]·l and
    η_C ∈ ±[0.005, 0.05]·l (never zero), inertia about the centre of mass
    m·l²/12 × [0.7, 1.3].

    Muscles of segment ``Sk`` are named ``mk_i`` (i = 1…muscles_per_segment). In each
    group of three, the first two are monoarticular (crossing ``Jk``), one flexor and
    one extensor, one with a ``points`` path and the other with an ``effective`` path
    (the types swap from one segment to the next); the third is biarticular, crossing
    ``Jk`` and ``J(k+1)`` (for the last segment ``J(k-1)`` and ``Jk``; with a single
    segment it is monoarticular), with a ``points`` or ``effective`` path alternately.
    The next groups repeat the pattern with the actions swapped.

    - ``points`` paths: origin on the body proximal to the first crossed joint (10 cm
      or more from it; 6–10 cm on the support), an optional via point close to the joint
      (always one, on the middle body, for a biarticular path), insertion on the distal
      body. Flexor points lie anterior (η > 0; x > 0 on the support) with the insertion
      on the distal body's anterior face; extensor points lie posterior (η < 0), with
      the insertion on a 2–4 cm lever behind the joint (ξ < 0, like the olecranon). The
      moment arms are non-zero and have the sign of the action (−∂l/∂θ > 0 for a
      flexor) for every crossed joint angle in :data:`POINTS_THETA_RANGE`.
    - ``effective`` paths: origin on the first body, as above (farther from the crossed
      joint than any of its moment arms); at the base joint a constant moment arm of
      15–30 mm, elsewhere mostly a cubic in the included angle α (SI: m, rad),
      r(α) = r̄ (1 + c₁t + c₂t² + c₃t³) with t mapping :data:`INCLUDED_ANGLE_RANGE`
      onto [−1, 1], |c₁| + |c₂| + |c₃| ≤ 0.8 and r̄ ∈ [10, 40] mm, hence
      0.2 r̄ ≤ r ≤ 1.8 r̄ over :data:`POLYNOMIAL_THETA_RANGE`; sometimes a constant.
      A biarticular effective path draws each crossing's action independently.
    - PCSA 1–15 cm²; stress bounds σ ∈ [0.01, 0.75] MPa (model level), with about a
      quarter of the muscles given their own σ_max ∈ [0.5, 1.0] MPa.

    ``moving_support`` makes the support ``prescribed`` (translating) instead of
    ``fixed``. ``extras=True`` adds point masses (one on the last segment, 0.5–3 kg,
    like a weight in hand; one on S1 for n ≥ 3) and constant loads (on the last
    segment and, for n ≥ 2, on S1); the default has neither. The reference posture is
    random in θ ∈ [0.2, 0.8] rad per joint. The same arguments give an equal model.

    >>> m = planar_chain(4)
    >>> m.dof, len(m.muscles), [j.name for j in m.joints]
    (4, 12, ['J1', 'J2', 'J3', 'J4'])
    >>> sorted({mu.path.type for mu in m.muscles})
    ['effective', 'points']
    >>> m == planar_chain(4) and m != planar_chain(4, seed=1)
    True
    >>> m.crossed_joints("m2_3")
    ['J2', 'J3']
    """
    if not isinstance(n_segments, int) or n_segments < 1:
        raise ValueError(f"n_segments must be a positive integer, got {n_segments!r}")
    if not isinstance(muscles_per_segment, int) or muscles_per_segment < 0:
        raise ValueError(
            f"muscles_per_segment must be a non-negative integer, got {muscles_per_segment!r}"
        )
    rng = np.random.default_rng(seed)
    n = n_segments

    def u(lo: float, hi: float) -> float:
        return float(rng.uniform(lo, hi))

    seg = [f"S{k}" for k in range(1, n + 1)]
    joint = [f"J{k}" for k in range(1, n + 1)]
    lengths: dict[str, float] = {}
    segments: dict[str, Any] = {}
    for name in seg:
        mass, length = u(0.5, 5.0), u(0.2, 0.5)
        eta_sign = 1.0 if rng.random() < 0.5 else -1.0
        com = [u(0.35, 0.6) * length, eta_sign * u(0.005, 0.05) * length]
        segments[name] = {
            "mass": mass,
            "length": length,
            "com": com,
            "inertia": mass * length**2 / 12.0 * u(0.7, 1.3),
        }
        lengths[name] = length
    joints = {
        joint[k]: {
            "parent": "S0" if k == 0 else seg[k - 1],
            "child": seg[k],
            "range": list(JOINT_RANGE),
        }
        for k in range(n)
    }

    # -- geometry (local coordinates; on the support, global offsets from J1) -----------
    # A straight piece from a point P on the proximal body of a hinge to a point D on the
    # distal body has a moment arm of the sign of sin(θ + β + γ), where β is the angle of
    # P from the proximal direction (parent axis, pointing away from the joint) and γ the
    # angle of D from the distal body's axis, both positive anterior. Flexor pieces take
    # β + γ ∈ [4°, 50°], extensor pieces β + γ ∈ [−175°, −131°], which keeps the sign over
    # POINTS_THETA_RANGE with a margin.
    def parent_of(k: int) -> str:  # body proximal to joint index k (0-based)
        return "S0" if k == 0 else seg[k - 1]

    def above(k: int, d: float, beta: float) -> list[float]:
        """The point at distance d from joint k on its proximal body, at angle β."""
        if k == 0:
            return [d * math.sin(beta), d * math.cos(beta)]
        return [lengths[seg[k - 1]] - d * math.cos(beta), d * math.sin(beta)]

    def below(rho: float, gamma: float) -> list[float]:
        """The point at distance ρ from a body's proximal joint, at angle γ from its axis."""
        return [rho * math.cos(gamma), rho * math.sin(gamma)]

    def origin_point(k: int, side: float) -> list[float]:
        """An origin on the body proximal to joint k, at least 6 cm (support) or 10 cm
        (segment) from the joint, on the muscle's side."""
        if k == 0:
            return above(k, u(0.06, 0.1), side * math.radians(u(5.0, 25.0)))
        lp = lengths[seg[k - 1]]
        d = u(max(0.1, 0.25 * lp), 0.7 * lp)
        return above(k, d, side * math.asin(u(0.01, 0.04) / d))

    def via_near_joint(k: int, side: float) -> list[float]:
        """A via point on the proximal body close to joint k (wrapping over it)."""
        return above(k, u(0.02, 0.05), side * math.radians(u(15.0, 30.0)))

    def insertion_point(body: str, side: float) -> list[float]:
        if side > 0:  # flexor: on the anterior face of the distal body
            return below(u(0.1, 0.4) * lengths[body], math.radians(u(3.0, 15.0)))
        # extensor: on a short lever behind the joint (like the olecranon)
        return below(u(0.02, 0.04), math.radians(u(-145.0, -130.0)))

    def middle_point(body: str, side: float) -> list[float]:
        """The via point of a biarticular points path on the middle body."""
        if side > 0:
            return [u(0.3, 0.7) * lengths[body], u(0.01, 0.03)]
        return insertion_point(body, side)

    def moment_arm(k: int) -> Any:
        if k == 0 or rng.random() < 0.25:
            return {"constant": u(0.015, 0.03)}
        return {
            "variable": "included_angle",
            "degree": 3,
            "coefficients": _positive_cubic(rng, u(0.01, 0.04)),
        }

    muscles: dict[str, Any] = {}
    for k in range(n):
        for i in range(muscles_per_segment):
            group, slot = divmod(i, 3)
            action = ("flexor", "extensor")[(i + group) % 2]
            side = _SIDE[action]
            biarticular = slot == 2 and n >= 2
            if biarticular:
                kind = _PATH_TYPES[(k + group) % 2]
                first = k if k + 1 < n else k - 1  # crosses joints first, first + 1
            else:
                kind = _PATH_TYPES[(slot + k) % 2]
                first = k
            name = f"m{k + 1}_{i + 1}"
            crossed = [joint[first], joint[first + 1]] if biarticular else [joint[first]]
            if kind == "points":
                pts = [{"body": parent_of(first), "at": origin_point(first, side)}]
                if biarticular:
                    pts.append({"body": seg[first], "at": middle_point(seg[first], side)})
                elif rng.random() < 0.5:
                    pts.append({"body": parent_of(first), "at": via_near_joint(first, side)})
                distal = seg[first + 1] if biarticular else seg[first]
                pts.append({"body": distal, "at": insertion_point(distal, side)})
                path: dict[str, Any] = {"type": "points", "origin": pts[0], "insertion": pts[-1]}
                if len(pts) > 2:
                    path["via"] = pts[1:-1]
            else:
                distal = seg[first + 1] if biarticular else seg[first]
                crossings = {}
                for jk, jname in zip((first, first + 1), crossed, strict=False):
                    act = ("flexor", "extensor")[int(rng.integers(2))] if biarticular else action
                    crossings[jname] = {"action": act, "moment_arm": moment_arm(jk)}
                path = {
                    "type": "effective",
                    "origin": {"body": parent_of(first), "at": origin_point(first, side)},
                    "insertion": {"body": distal},
                    "joints": crossings,
                }
            span = "biarticular" if biarticular else "monoarticular"
            desc = action if kind == "points" or not biarticular else "mixed-action"
            md: dict[str, Any] = {
                "full_name": f"{span} {desc} over {', '.join(crossed)} ({kind} path)",
                "pcsa": u(1.0e-4, 1.5e-3),
                "path": path,
            }
            if rng.random() < 0.25:
                md["stress_max"] = u(5.0e5, 1.0e6)
            muscles[name] = md

    doc: dict[str, Any] = {
        "model": {
            "name": f"planar_chain_{n}",
            "title": f"Synthetic planar chain of {n} segments (seed {seed})",
            "gravity": "9.81 m/s^2",
            "stress_min": "0.01 MPa",
            "stress_max": "0.75 MPa",
            "reference_posture": {j: u(0.2, 0.8) for j in joint},
            "assumptions": [
                "Synthetic benchmark model generated by symbio.model.library.planar_chain("
                f"n_segments={n}, muscles_per_segment={muscles_per_segment}, "
                f"moving_support={moving_support}, seed={seed}, extras={extras}); "
                "every parameter is a seeded random draw, not anatomy.",
            ],
        },
        "support": {
            "name": "S0",
            "motion": "prescribed" if moving_support else "fixed",
            "position": [0.0, 0.0],
        },
        "segments": segments,
        "joints": joints,
        "muscles": muscles,
    }
    if extras:
        last = seg[-1]
        pms = [{"body": last, "mass": u(0.5, 3.0), "at": [0.8 * lengths[last], 0.0]}]
        if n >= 3:
            pms.append({"body": seg[0], "mass": u(0.2, 1.0), "at": [0.5 * lengths[seg[0]], 0.02]})
        loads = [{"body": last, "at": [lengths[last], 0.01], "force": [u(-10, 10), u(-20, 0)]}]
        if n >= 2:
            loads.append(
                {"body": seg[0], "at": [0.3 * lengths[seg[0]], -0.02], "force": [u(-5, 5), 0.0]}
            )
        doc["point_masses"] = pms
        doc["loads"] = loads
    return build_model(doc)


def _positive_cubic(rng: np.random.Generator, mean: float) -> list[float]:
    """Coefficients (highest power first, SI: m/radᵏ) of a cubic in the included angle α
    that stays within [0.2, 1.8]·mean over :data:`INCLUDED_ANGLE_RANGE`."""
    c = rng.uniform(-1.0, 1.0, 3)
    c *= rng.uniform(0.2, 0.8) / np.abs(c).sum()
    lo, hi = INCLUDED_ANGLE_RANGE
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    in_t = np.polynomial.Polynomial([mean, mean * c[0], mean * c[1], mean * c[2]])
    t_of_alpha = np.polynomial.Polynomial([-mid / half, 1.0 / half])
    in_alpha = in_t(t_of_alpha)  # composition: a polynomial in α, lowest power first
    coef = list(in_alpha.coef) + [0.0] * (4 - len(in_alpha.coef))
    return [float(x) for x in reversed(coef)]
