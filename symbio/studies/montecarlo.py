"""Monte Carlo study: perturb model parameters (and marker noise), solve every sample.

Any kernel parameter can be perturbed, by its kernel name (``"S1_m"``, ``"m4_A"``,
``"m4_E_c0"``, shell-style patterns such as ``"*_A"``) or its model-document key
(``"segments.S1.mass"``); ``"marker_noise"`` (std in m) re-generates the synthetic motion
with fresh noise per sample. N samples × K frames go through the *runtime* parameters of
the generated kernels (one C call with one parameter row per frame, no recompilation) and,
for the stress cost, through ONE per-frame QP batch of N·K frames.

Reproducibility: samples are drawn in fixed chunks of :data:`CHUNK` samples, chunk ``c``
from ``SeedSequence(seed).spawn(n_chunks)[c]``; frames are solved independently, so the
numbers do not depend on ``workers`` or on the scheduler (serial, local processes, Dask).

Sensitivity: the |Spearman rank correlation| between each perturbed parameter and the
time-averaged force of each muscle over the samples; a parameter's score is its largest
|ρ| over the muscles. ``marker_noise`` has no per-sample value to correlate (its samples
are noise realisations), so it is listed but not ranked.

>>> from symbio.model import load_model
>>> r = montecarlo_study(load_model("upper_limb"), "synthetic",
...                      [Perturbation("m4_A", scale=0.1)], n_samples=4, workers=1)
>>> r.bands.shape[:2], r.samples.shape
((5, 360), (4, 1))
"""

from __future__ import annotations

import fnmatch
import math
import os
import threading
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbio.formulations import formulation
from symbio.model import Model
from symbio.motion import Trajectory, load_motion
from symbio.optimize import Cost, StaticOptimization
from symbio.progress import bar as progress_bar
from symbio.progress import shown as progress_shown
from symbio.solve import build_problem
from symbio.studies.base import StudyResult
from symbio.studies.figures import figure_axes, save_figure
from symbio.studies.tables import write_table

PERCENTILES = (5, 25, 50, 75, 95)
DISTS = ("normal", "uniform", "lognormal")
MARKER_NOISE = "marker_noise"
#: Samples per RNG chunk (fixed, so the draw does not depend on the number of workers).
CHUNK = 50
#: seconds to wait for a Dask scheduler to answer
SCHEDULER_TIMEOUT = 10.0


@dataclass(frozen=True)
class Perturbation:
    """A perturbed parameter: kernel name or document key (or a pattern, or
    ``"marker_noise"``), a distribution and its scale.

    - ``normal``: x = x₀(1 + s z) if ``relative`` else x₀ + s z, z ~ N(0, 1);
    - ``uniform``: x = x₀(1 + s u) if ``relative`` else x₀ + s u, u ~ U(−1, 1);
    - ``lognormal``: x = x₀ exp(s z) (always relative; s is the std of ln x);
    - ``marker_noise``: s is the marker noise std [m] (``dist``/``relative`` unused).
    """

    name: str
    dist: str = "normal"
    scale: float = 0.1
    relative: bool = True

    def __post_init__(self):
        if self.dist not in DISTS:
            raise ValueError(f"dist must be one of {', '.join(DISTS)}, got {self.dist!r}")
        if not np.isfinite(self.scale) or self.scale < 0:
            raise ValueError(f"scale must be finite and >= 0, got {self.scale}")

    def draw(self, nominal: float, rng: np.random.Generator, n: int) -> np.ndarray:
        z = rng.uniform(-1.0, 1.0, n) if self.dist == "uniform" else rng.standard_normal(n)
        if self.dist == "lognormal":
            return nominal * np.exp(self.scale * z)
        if self.relative:
            return nominal * (1.0 + self.scale * z)
        return nominal + self.scale * z


def parse_perturbation(spec: str) -> Perturbation:
    """``NAME=SCALE`` or ``NAME=DIST:SCALE[:abs]`` (e.g. ``m4_A=normal:0.1``,
    ``S1_l=uniform:0.005:abs``, ``marker_noise=0.002``)."""
    form = (
        "expected NAME=SCALE or NAME=DIST:SCALE[:abs], DIST one of "
        f"{', '.join(DISTS)}, SCALE a number >= 0"
    )
    if "=" not in spec:
        raise ValueError(f"perturbation {spec!r}: expected NAME=SPEC ({form})")
    name, rhs = (s.strip() for s in spec.split("=", 1))
    if not name:
        raise ValueError(f"perturbation {spec!r}: no NAME before '=' ({form})")
    parts = [p.strip() for p in rhs.split(":")]
    dist = "normal"
    if parts[0] in DISTS:
        dist, parts = parts[0], parts[1:]
    if not parts or not parts[0]:
        raise ValueError(f"perturbation {spec!r}: no scale ({form})")
    if len(parts) > 2 or (len(parts) == 2 and parts[1] != "abs"):
        raise ValueError(f"perturbation {spec!r}: unexpected {':'.join(parts[1:])!r} ({form})")
    try:
        scale = float(parts[0])
    except ValueError:
        raise ValueError(
            f"perturbation {spec!r}: {parts[0]!r} is neither a distribution nor a scale ({form})"
        ) from None
    if not (math.isfinite(scale) and scale >= 0):
        raise ValueError(f"perturbation {spec!r}: the scale must be finite and >= 0 ({form})")
    return Perturbation(name, dist, scale, len(parts) == 1)


def default_perturbations(model: Model) -> list[Perturbation]:
    """±10 % (normal, relative) on every PCSA and every segment mass."""
    return [Perturbation(f"muscles.{m.name}.pcsa") for m in model.muscles] + [
        Perturbation(f"segments.{s.name}.mass") for s in model.segments
    ]


@dataclass
class MonteCarloResult(StudyResult):
    """A :class:`StudyResult` with the raw Monte Carlo arrays.

    ``bands`` (5, K, m) percentiles :data:`PERCENTILES` of F [N]; ``samples`` (N, P) the
    parameter values per sample (marker noise: the noise seed); ``mean_force`` (N, m) the
    time-averaged force of each sample; ``rho`` (P, m) Spearman correlations."""

    parameters: list[str] = field(default_factory=list)
    samples: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    bands: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    mean_force: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    rho: np.ndarray = field(default=None, repr=False)  # type: ignore[assignment]
    ranking: list[tuple[str, float]] = field(default_factory=list)

    def write_csv(self, out_dir: str | Path) -> list[Path]:
        paths = super().write_csv(out_dir)
        path = Path(out_dir) / f"{self.name}_samples.csv"
        cols = {"sample": list(range(len(self.samples)))}
        cols.update({p: self.samples[:, i] for i, p in enumerate(self.parameters)})
        cols.update({f"mean_F_{m}": self.mean_force[:, j] for j, m in enumerate(self.muscles)})
        write_table(path, cols, [f"study {self.name}: parameter samples and mean forces [N]"])
        return [*paths, path]

    @property
    def muscles(self) -> list[str]:
        return [c[2:-4] for c in self.frames if c.startswith("F_") and c.endswith("_p50")]


# ---------------------------------------------------------------- evaluation (workers)


def _resolve(pkg, perturbations: Sequence[Perturbation]) -> list[tuple[Perturbation, int]]:
    """(perturbation, parameter index or −1 for marker noise), patterns expanded."""
    names = list(pkg.PARAMETERS)
    keys = [e["key"] for e in pkg.MANIFEST["parameters"]]
    out: list[tuple[Perturbation, int]] = []
    for pert in perturbations:
        if pert.name == MARKER_NOISE:
            out.append((pert, -1))
            continue
        if pert.name in names:
            hits = [names.index(pert.name)]
        elif pert.name in keys:
            hits = [keys.index(pert.name)]
        else:
            hits = [
                i
                for i, (n, k) in enumerate(zip(names, keys, strict=True))
                if fnmatch.fnmatchcase(n, pert.name) or fnmatch.fnmatchcase(k, pert.name)
            ]
        if not hits:
            raise ValueError(
                f"unknown parameter {pert.name!r} (kernel names such as {names[1]!r}, "
                f"keys such as {keys[1]!r}, or 'marker_noise')"
            )
        out += [(Perturbation(names[i], pert.dist, pert.scale, pert.relative), i) for i in hits]
    seen = [i for _, i in out if i >= 0]
    if len(seen) != len(set(seen)):
        raise ValueError("a parameter is perturbed twice")
    return out


def _muscle_index(pkg, model: Model, field_name: str) -> np.ndarray:
    keys = [e["key"] for e in pkg.MANIFEST["parameters"]]
    return np.array([keys.index(f"muscles.{m.name}.{field_name}") for m in model.muscles])


#: Held while the kernels are imported / loaded (a generated package is not safe to import
#: from two threads at once, nor its C library to build); the solves need no lock (the
#: solvers are per thread, see symbio.optimize.backends), so Dask threads run in parallel.
_KERNELS_LOCK = threading.Lock()


def _evaluate(
    model: Model,
    traj: Trajectory | None,
    index: list[int],
    values: np.ndarray,
    noise: tuple[float, dict] | None,
    cost: Cost,
    coords: str = "absolute_angles",
) -> tuple[np.ndarray, np.ndarray]:
    """Forces (n, K, m) and statuses (n, K) of ``n`` samples (rows of ``values``)."""
    from symbio.kernels import casadi_functions, kernel_package

    fm = formulation(coords, model)
    with _KERNELS_LOCK:
        pkg = kernel_package(model, (fm.name,))
        kern = pkg.load("auto")
        # the NLP costs are built from the emitted CasADi functions, as in symbio solve
        functions = None if cost.is_linear or cost.is_quadratic else casadi_functions(pkg)
    n = len(values)
    if noise is None:
        trajs = [traj] * n
    else:
        std, opts = noise
        col = index.index(-1)
        trajs = [
            load_motion(model, "synthetic", noise_std=std, seed=int(s), **opts)
            for s in values[:, col]
        ]
    K = len(trajs[0].t)
    per_sample = np.tile(np.asarray(pkg.DEFAULT_PARAMETERS, dtype=float), (n, 1))
    for c, i in enumerate(index):
        if i >= 0:
            per_sample[:, i] = values[:, c]
    P = np.repeat(per_sample, K, axis=0)  # (n·K, k): one parameter row per frame
    A = P[:, _muscle_index(pkg, model, "pcsa")]
    smin = P[:, _muscle_index(pkg, model, "stress_min")]
    smax = P[:, _muscle_index(pkg, model, "stress_max")]
    opt = StaticOptimization(cost, form="per_frame")
    if cost.kind == "stress" or np.all(A == A[0]):
        # the stress cost does not use A (B is per unit stress and includes it): one batch
        pb = build_problem(
            model, Trajectory.stack(trajs), fm, kern, params=P, functions=functions,
            pcsa=A[0], sigma_min=smin, sigma_max=smax,
        )
        sol = opt.solve(pb)
        sigma, status = sol.sigma, sol.status
    else:  # costs in F use A: one problem per sample with its own PCSA
        sigma = np.empty((n * K, len(model.muscles)))
        status = np.empty(n * K, dtype=object)
        for j in range(n):
            sl = slice(j * K, (j + 1) * K)
            pb = build_problem(
                model, trajs[j], fm, kern, params=P[sl], functions=functions, pcsa=A[sl][0],
                sigma_min=smin[sl], sigma_max=smax[sl],
            )
            sol = opt.solve(pb)
            sigma[sl], status[sl] = sol.sigma, sol.status
    force = A * sigma  # NaN where no solution
    return force.reshape(n, K, -1), np.asarray(status, dtype=str).reshape(n, K)


def _evaluate_star(args):
    return _evaluate(*args)


# ---------------------------------------------------------------- the study


def _draw_samples(nominal, resolved, n_samples: int, seed: int) -> np.ndarray:
    n_chunks = -(-n_samples // CHUNK)
    seqs = np.random.SeedSequence(seed).spawn(n_chunks)
    out = np.empty((n_samples, len(resolved)))
    for c, ss in enumerate(seqs):
        rng = np.random.default_rng(ss)
        lo, hi = c * CHUNK, min((c + 1) * CHUNK, n_samples)
        for j, (pert, i) in enumerate(resolved):
            if i < 0:
                out[lo:hi, j] = rng.integers(0, 2**31 - 1, hi - lo)
            else:
                out[lo:hi, j] = pert.draw(float(nominal[i]), rng, hi - lo)
    return out


def _spearman(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Spearman ρ between the columns of x (N, P) and y (N, m); 0 where one is constant."""
    from scipy.stats import rankdata

    def ranks(a):
        r = rankdata(a, axis=0)
        r = r - r.mean(axis=0)
        nrm = np.sqrt((r**2).sum(axis=0))
        return np.divide(r, nrm, out=np.zeros_like(r), where=nrm > 1e-12 * len(a))

    y = np.where(np.isfinite(y), y, np.nanmean(y, axis=0))
    # forces equal to rounding (a muscle at its bound) count as constant
    spread = np.ptp(y, axis=0) <= 1e-9 * np.maximum(np.abs(y).max(axis=0), 1.0)
    ry = ranks(y)
    ry[:, spread] = 0.0
    return ranks(x).T @ ry


def montecarlo_study(
    model: Model,
    motion: Trajectory | str = "synthetic",
    perturbations: Sequence[Perturbation] | None = None,
    *,
    n_samples: int = 1000,
    seed: int = 0,
    cost: Cost | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    batch: int | None = None,
    coords: str = "absolute_angles",
    progress: bool = False,
    motion_options: dict | None = None,
) -> MonteCarloResult:
    """Monte Carlo over ``perturbations`` (default :func:`default_perturbations`);
    ``progress``: a bar with an ETA over the samples, on a terminal; ``motion_options``:
    how the synthetic motion is made (:func:`symbio.motion.load_motion`: ``task``,
    ``resample``, ``output``, …), also for the marker-noise samples.

    ``workers``: None → local processes (``ProcessPoolExecutor``, min(CPUs, 4)); 1 → serial
    in this process. ``scheduler``: a Dask scheduler address, or ``"local"`` for an
    in-process ``dask.distributed.LocalCluster`` (one thread; for tests and small runs —
    start a real cluster with process workers for speed). ``batch``: samples per task (default:
    all samples in one batch when serial, else split evenly over the workers). ``coords``:
    the coordinate set whose problem (built as by ``symbio solve``) is solved.
    """
    from symbio.kernels import kernel_package

    if isinstance(n_samples, bool) or not isinstance(n_samples, (int, np.integer)) or n_samples < 1:
        raise ValueError(f"n_samples {n_samples!r}: expected an integer of 1 or more")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed {seed!r}: expected an integer >= 0")
    if scheduler not in (None, "local"):
        _connect(scheduler).close()  # fail now, not after compiling and drawing
    cost = cost or Cost("stress", 2)
    perturbations = list(perturbations or default_perturbations(model))
    pkg = kernel_package(model, (formulation(coords, model).name,))
    resolved = _resolve(pkg, perturbations)
    nominal = np.asarray(pkg.DEFAULT_PARAMETERS, dtype=float)
    index = [i for _, i in resolved]
    names = [MARKER_NOISE if i < 0 else pert.name for pert, i in resolved]
    if names.count(MARKER_NOISE) > 1:
        raise ValueError("marker_noise given twice")
    noise = None
    if MARKER_NOISE in names:
        if not (isinstance(motion, str) and motion == "synthetic"):
            raise ValueError("marker_noise needs the synthetic motion (motion='synthetic')")
        noise = (resolved[names.index(MARKER_NOISE)][0].scale, dict(motion_options or {}))
    if isinstance(motion, str):
        traj = load_motion(model, motion, **(motion_options or {}))
    else:
        traj = motion
    samples = _draw_samples(nominal, resolved, n_samples, seed)

    n_workers = min(os.cpu_count() or 1, 4) if workers is None else int(workers)
    if scheduler is not None and workers is None:
        n_workers = 2
    size = batch or (
        n_samples if n_workers <= 1 and scheduler is None else -(-n_samples // max(n_workers, 1))
    )
    if progress_shown(progress) and batch is None:  # smaller batches: a bar that moves
        size = max(1, min(size, -(-n_samples // (8 * max(n_workers, 1)))))
    tasks = [
        (model, traj, index, samples[lo : lo + size], noise, cost, coords)
        for lo in range(0, n_samples, size)
    ]
    with progress_bar(n_samples, "Monte Carlo", enabled=progress, unit="sample") as shown:
        if scheduler is not None:
            parts, how = _run_dask(tasks, scheduler, n_workers), f"Dask ({scheduler})"
        elif n_workers <= 1 or len(tasks) == 1:
            parts, how = [], "serial"
            for t in tasks:
                parts.append(_evaluate(*t))
                shown.update(len(t[3]))
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            with ProcessPoolExecutor(n_workers, mp_context=mp.get_context("spawn")) as ex:
                parts = []
                for t, part in zip(tasks, ex.map(_evaluate_star, tasks), strict=True):
                    parts.append(part)
                    shown.update(len(t[3]))
            how = f"{n_workers} local processes"
    force = np.concatenate([f for f, _ in parts])  # (N, K, m)
    status = np.concatenate([s for _, s in parts])
    return _result(model, traj, names, resolved, pkg, samples, force, status, cost, seed, how)


def _connect(scheduler: str):
    """A Dask client of the scheduler at ``scheduler``, or a ValueError saying it cannot be
    reached (within :data:`SCHEDULER_TIMEOUT`)."""
    from dask.distributed import Client

    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except Exception as exc:  # OSError, TimeoutError, ValueError for a bad address, …
        raise ValueError(
            f"--scheduler {scheduler!r}: cannot reach a Dask scheduler there within "
            f"{SCHEDULER_TIMEOUT:g} s ({type(exc).__name__}: {exc}); start one (dask "
            "scheduler) or use 'local'"
        ) from None


def _run_dask(tasks, scheduler: str, n_workers: int):
    from dask.distributed import Client, LocalCluster

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
        )
        client = Client(cluster)
    else:
        client = _connect(scheduler)
    try:
        futures = client.map(_evaluate_star, tasks, pure=False)
        return client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _result(model, traj, names, resolved, pkg, samples, force, status, cost, seed, how):
    muscles = [m.name for m in model.muscles]
    N, K, m = force.shape
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)  # frames unsolved in every sample
        bands = np.nanpercentile(force, PERCENTILES, axis=0)  # (5, K, m)
        mean_force = np.nanmean(force, axis=1)  # (N, m)
    params = [(j, nme) for j, nme in enumerate(names) if nme != MARKER_NOISE]
    rho = np.zeros((len(names), m))
    if params:
        cols = [j for j, _ in params]
        rho[cols] = _spearman(samples[:, cols], mean_force)
    rho[[j for j, nme in enumerate(names) if nme == MARKER_NOISE]] = np.nan
    # effect in newtons: |ρ| × the spread (std over samples) of each muscle's mean force, so
    # a muscle pinned at its lower bound (force ∝ its own PCSA, ρ = 1 for a fraction of a
    # newton) does not outrank a parameter that moves the loaded muscles by tens of newtons
    spread = np.nanstd(mean_force, axis=0)
    effect = np.abs(rho) * spread[None, :]
    score = np.nanmax(effect, axis=1, initial=0.0)
    score = np.where(np.array(names) == MARKER_NOISE, np.nan, score)
    order = sorted(range(len(names)), key=lambda j: (np.isnan(score[j]), -np.nan_to_num(score[j])))
    entries = {e["name"]: e for e in pkg.MANIFEST["parameters"]}

    frames: dict[str, np.ndarray] = {"time": traj.t}
    for j, mu in enumerate(muscles):
        for b, pc in enumerate(PERCENTILES):
            frames[f"F_{mu}_p{pc}"] = bands[b, :, j]
    summary: dict[str, list] = {
        k: []
        for k in (
            "rank",
            "parameter",
            "key",
            "unit",
            "nominal",
            "dist",
            "scale",
            "relative",
            "max_effect_N",
            "max_abs_spearman",
            "most_affected_muscle",
        )
    }
    for mu in muscles:
        summary[f"spearman_{mu}"] = []
    for r, j in enumerate(order):
        pert, i = resolved[j]
        e = entries.get(names[j], {"key": "synthetic marker noise", "unit": "m", "default": 0})
        summary["rank"].append(r + 1 if np.isfinite(score[j]) else "-")
        summary["parameter"].append(names[j])
        summary["key"].append(e["key"])
        summary["unit"].append(e["unit"])
        summary["nominal"].append(float(e["default"]))
        summary["dist"].append(pert.dist if i >= 0 else "normal (per marker)")
        summary["scale"].append(float(pert.scale))
        summary["relative"].append(pert.relative if i >= 0 else False)
        summary["max_effect_N"].append(float(score[j]))
        summary["max_abs_spearman"].append(float(np.nanmax(np.abs(rho[j]), initial=0.0)))
        top = "-" if not np.isfinite(score[j]) else muscles[int(np.nanargmax(effect[j]))]
        summary["most_affected_muscle"].append(top)
        for k, mu in enumerate(muscles):
            summary[f"spearman_{mu}"].append(float(rho[j, k]))
    ranking = [(names[j], float(score[j])) for j in order if np.isfinite(score[j])]
    n_bad = int(np.sum(status != "optimal"))
    metrics = {
        "samples": (float(N), ""),
        "frames per sample": (float(K), ""),
        "frames without a solution": (float(n_bad), ""),
        "widest 5–95 % band": (float(np.nanmax(bands[4] - bands[0])), "N"),
    }
    if ranking:
        metrics[f"largest effect ({ranking[0][0]})"] = (ranking[0][1], "N")
    notes = [
        f"{N} samples x {K} frames, seed {seed}, cost {cost.kind} p {cost.p:g}, run {how}; "
        "sensitivity of muscle j to a parameter = |Spearman rank correlation| between them "
        "(time-averaged force) x the spread (std) of that force over the samples, in N; a "
        "parameter's score is its largest over muscles; marker_noise is not ranked",
        "units: time s, F N; percentiles over samples per frame",
    ]

    def draw(out: Path) -> list[Path]:
        return [_draw_bands(out, traj.t, bands, muscles, N), _draw_ranking(out, ranking)]

    return MonteCarloResult(
        name="montecarlo",
        title="Monte Carlo: percentile bands of the muscle forces and parameter ranking",
        frames=frames,
        summary=summary,
        metrics=metrics,
        conclusions=[],
        synthetic=bool(traj.synthetic),
        draw=draw,
        notes=notes,
        parameters=names,
        samples=samples,
        bands=bands,
        mean_force=mean_force,
        rho=rho,
        ranking=ranking,
    )


def _draw_bands(out: Path, t, bands, muscles, N) -> Path:
    import matplotlib

    m = len(muscles)
    ncols = 2
    nrows = -(-m // ncols)
    fig, axes = figure_axes(nrows, ncols, height=2.0, width=10.0)
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for j, (ax, mu) in enumerate(zip(axes, muscles, strict=False)):
        c = colors[j % len(colors)]
        ax.fill_between(t, bands[0, :, j], bands[4, :, j], color=c, alpha=0.2, label="5–95 %")
        ax.fill_between(t, bands[1, :, j], bands[3, :, j], color=c, alpha=0.4, label="25–75 %")
        ax.plot(t, bands[2, :, j], color=c, lw=1.2, label="median")
        ax.set_ylabel(f"F{j + 1} ({mu}) [N]")
        ax.legend(fontsize=7, loc="upper right")
    for ax in axes[m:]:
        ax.set_visible(False)
    for ax in axes[-ncols:]:
        ax.set_xlabel("time [s]")
    return save_figure(
        fig, out / "montecarlo_bands.png", f"Monte Carlo: muscle forces, {N} samples"
    )


def _draw_ranking(out: Path, ranking) -> Path:
    fig, (ax,) = figure_axes(1, 1, height=max(2.5, 0.28 * len(ranking) + 1.0), width=8.0)
    labels = [n for n, _ in ranking][::-1]
    ax.barh(labels, [s for _, s in ranking][::-1], color="tab:blue",
            label="largest over muscles of |ρ| × std of the mean force")
    ax.set_xlabel("effect on the time-averaged muscle force [N]")
    ax.set_ylabel("parameter")
    ax.legend(fontsize=8, loc="lower right")
    return save_figure(fig, out / "montecarlo_ranking.png", "Monte Carlo: parameter ranking")
