"""The ``symbio`` command. Each subcommand is a thin layer over the Python API."""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from symbio import __version__
from symbio import formulations as sets
from symbio.geometry.summary import summary
from symbio.model import ModelError, load_model
from symbio.model.bundled import resolve_model_file

EXIT_MODEL_ERROR = 2


class UsageError(Exception):
    """A bad command-line value (exit status 2, like argparse)."""


def _sets_help() -> str:
    return ", ".join(
        f"{c.name}" + (f" (or {'/'.join(c.aliases)})" if c.aliases else "")
        for c in sets.FORMULATIONS.values()
    )


def _posture(items: list[str] | None, model=None, file: str = "") -> dict[str, float]:
    """``--posture JOINT=DEG`` values [rad] by joint; with ``model``, every joint must be
    one of its joints."""
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"--posture expects JOINT=DEGREES, got {item!r}")
        try:
            out[name.strip()] = math.radians(float(value))
        except ValueError:
            raise UsageError(f"--posture {item!r}: {value!r} is not a number") from None
        if not math.isfinite(out[name.strip()]):
            raise UsageError(f"--posture {item!r}: expected a finite angle in degrees")
    if model is not None:
        unknown = [j for j in out if j not in {j.name for j in model.joints}]
        if unknown:
            raise ModelError(f"--posture names unknown joint(s) {', '.join(unknown)}", file=file)
    return out


def _need_muscles(model, what: str) -> None:
    """A model without muscles is valid (``check``, ``equations``: inverse dynamics) but
    has nothing for static optimization to solve."""
    if not model.muscles:
        raise ModelError(
            f"model '{model.name}' has no muscles: {what} needs at least one "
            "[muscles.NAME] (symbio check and symbio equations work without)",
            file=model.source,
        )


def cmd_check(args: argparse.Namespace) -> int:
    from symbio.formulations.identifiers import check_identifiers

    model = load_model(args.file)
    check_identifiers(model)  # two names making one kernel identifier
    posture = _posture(args.posture, model, args.file)
    for joint in model.joints:
        lo, hi = joint.range
        if joint.name in posture and not lo <= posture[joint.name] <= hi:
            raise UsageError(
                f"--posture {joint.name}={math.degrees(posture[joint.name]):g}: outside the "
                f"joint's range {math.degrees(lo):g}..{math.degrees(hi):g} deg (moment arms "
                "there would be extrapolated)"
            )
    print(summary(model, posture))
    if any(m.physiology is not None for m in model.muscles):
        from symbio.geometry.fibres import check_fibres

        print("\nHill-type units (rigid tendon): fibre length l/l_opt over the crossed "
              "joints' ranges")
        for name, r in check_fibres(model).items():
            print(f"  {name:<8} {r.l_tilde_min:.3f} .. {r.l_tilde_max:.3f}")
    print(f"\nOK: {args.file} is a valid model.")
    return 0


def cmd_equations(args: argparse.Namespace) -> int:
    from symbio.formulations import derive
    from symbio.formulations.printing import format_equations

    model = load_model(args.file)
    eq = derive(model, args.coords)
    try:
        text = format_equations(eq, latex=args.latex, only=args.matrix)
    except ValueError as exc:
        print(f"symbio: error: --matrix: {exc}", file=sys.stderr)
        return EXIT_MODEL_ERROR
    print(text)
    return 0


def _csv_list(value: str, allowed: tuple[str, ...], flag: str) -> list[str]:
    items = [v.strip() for v in value.split(",") if v.strip()]
    bad = [v for v in items if v not in allowed]
    if bad or not items:
        raise UsageError(
            f"{flag} {value!r}: expected a comma-separated list of {', '.join(allowed)}"
        )
    return items


def cmd_compile(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from symbio.codegen.options import TARGETS
    from symbio.model.names import identifier

    model = load_model(args.file)
    _need_muscles(model, "symbio compile (the kernels include the muscles' matrix B)")
    if any(m.physiology is not None for m in model.muscles):
        from symbio.geometry.fibres import check_fibres

        check_fibres(model)  # a Hill unit's fibre over the joints' ranges (ModelError: exit 2)
    try:
        coords = sets.select(args.coords)
    except ValueError as exc:
        raise UsageError(f"--coords {args.coords!r}: {exc}") from None
    targets = _csv_list(args.targets, TARGETS, "--targets")
    out = Path(args.output) if args.output else Path("generated") / identifier(model.name)
    why = _package_up_to_date(model, out, coords, targets, args)
    if why:
        from symbio.atomic import sweep

        sweep(out)  # what an interrupted compile left beside it
        print(f"{out}/ is up to date ({why}); nothing to do (--force derives it again)")
        return 0
    from symbio.codegen import compile_model
    from symbio.progress import bar

    t0 = time.perf_counter()
    steps = bar(len(coords) + (0 if args.no_build or "c" not in targets else 1), "compile",
                enabled=not args.quiet, unit="step")

    started = [0]

    def progress(msg: str) -> None:
        if args.verbose:  # every step, timed
            print(f"[{time.perf_counter() - t0:7.2f} s] {msg}", file=sys.stderr, flush=True)
        if msg.startswith(("deriving", "compiling")):  # a step begins: the last one is done
            if started[0]:
                steps.update(1)
            started[0] += 1
        steps.set_postfix_str(msg.strip())

    try:
        with steps:
            report = compile_model(
                model, out, coords, targets, bake=args.bake, build_c=not args.no_build,
                progress=progress,
            )
    except OSError as exc:
        raise UsageError(f"cannot write the kernels to {out}: {exc}") from None
    if args.verbose:
        print(report.table())
        print()
    if not args.quiet:
        for c, sec in report.derive_seconds.items():
            print(f"derivation ({c}): {sec:.2f} s")
        print(f"CSE and emission: {report.emit_seconds:.2f} s")
        if report.c_build_seconds is not None:
            print(f"C compile (-O2): {report.c_build_seconds:.2f} s -> {report.c_library}")
    if report.c_error:
        print(
            f"symbio: warning: C library not built ({report.c_error}); "
            "the NumPy kernels work without it",
            file=sys.stderr,
        )
    print(f"wrote {len(report.files)} files to {out}/")
    return 0


def _package_up_to_date(model, out, coords, targets, args: argparse.Namespace) -> str | None:
    """Why the kernel package in ``out`` already is what ``symbio compile`` would write —
    generated by this symbio version and generator (its sources' digest: an edited
    checkout derives anew) from a model of the same content hash and the same
    model files (a comment edited counts), the same coordinate sets and targets, not
    baked, every file as its manifest records it, and (unless --no-build) its C library
    built by this user from these sources (built now if it is missing) — or None when it
    must be written."""
    if args.force or args.bake:
        return None
    try:
        if not (out / "manifest.json").is_file():
            return None
    except OSError:  # e.g. a name too long: the compile says so, naming the output
        return None
    from symbio.kernels.store import package_problem, read_manifest

    if package_problem(out, model, coords) is not None:
        return None
    manifest = read_manifest(out) or {}
    have = {c.get("name") for c in manifest.get("coordinate_sets", [])}
    if have != set(coords) or set(manifest.get("targets", [])) != set(targets):
        return None
    from symbio.codegen.sources import generator_fingerprint, source_files

    if manifest.get("source_files") != source_files(model, out):  # an edited model file
        return None
    if manifest.get("generator_fingerprint") != generator_fingerprint():  # another generator
        return None
    if "c" in targets and not args.no_build:
        import importlib.util

        spec = importlib.util.spec_from_file_location(f"_symbio_c_{os.getpid()}", out / "_c.py")
        module = importlib.util.module_from_spec(spec)
        try:
            spec.loader.exec_module(module)
            module.build(out, manifest["prefix"])  # reused when trusted, else compiled
        except Exception:  # noqa: BLE001 - any failure: write the package again
            return None
    return f"model content {manifest['model_hash'][:12]}…, {len(have)} coordinate set(s)"


def _note_stale_package(model, args: argparse.Namespace) -> None:
    """Say so when generated/<model> exists but does not match the model (then the kernel
    cache serves instead)."""
    from symbio.formulations import canonical
    from symbio.kernels.store import local_package, package_problem

    local = local_package(model)
    if args.kernels is None and local.is_dir():
        problem = package_problem(local, model, (canonical(args.coords),))
        if problem:
            print(
                f"symbio: note: {local} is not used ({problem}); kernels from the cache",
                file=sys.stderr,
            )


def _motion_options(args: argparse.Namespace) -> dict:
    """The keyword arguments of :func:`symbio.motion.load_motion` that the motion options
    of the command line give (``_add_motion_arguments``)."""
    from symbio.motion import parse_frames

    options: dict = {"allow_out_of_range": args.allow_out_of_range}
    synthetic = args.motion == "synthetic"
    if synthetic:
        options["task"] = args.task
        if hasattr(args, "noise"):  # symbio solve: marker noise on the synthetic task
            options["noise_std"] = args.noise
            options["seed"] = args.seed
    else:
        if args.task is not None:
            raise UsageError("--task names a synthetic task: give it with --motion synthetic")
        if args.in_degrees is not None:
            options["in_degrees"] = args.in_degrees
        if args.ignore:
            options["ignore"] = tuple(args.ignore)
        if args.map:
            from symbio.motion.formats.angles import parse_map

            try:
                options["names"] = dict(parse_map(m) for m in args.map)
            except ValueError as exc:
                raise UsageError(str(exc)) from None
        if args.axes:
            axes = tuple(a.strip() for a in args.axes.split(","))
            if len(axes) != 2 or not all(
                a.lstrip("+-").upper() in ("X", "Y", "Z") and a for a in axes
            ):
                raise UsageError(
                    f"--axes {args.axes}: expected the file's two axes that hold the model's "
                    "x and y, such as X,Y or X,-Z or Z,Y"
                )
            options["axes"] = axes
    # the paper's K' = 4K for the synthetic task (it stands in for the paper's recording);
    # a file keeps its own frames
    spec = args.frames or ("refit:4" if synthetic else "input")
    try:
        options["resample"], options["output"] = parse_frames(spec)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.lowpass is not None:
        if not (math.isfinite(args.lowpass) and args.lowpass > 0):
            raise UsageError(f"--lowpass {args.lowpass:g}: expected a cut-off frequency > 0 Hz")
        options["lowpass"] = args.lowpass
    if getattr(args, "spline", None):
        options["spline"] = args.spline
    if getattr(args, "filter", None):
        if args.lowpass is None:
            raise UsageError(f"--filter {args.filter} needs --lowpass HZ")
        options["filter"] = args.filter
    return options


def _load_motion(model, args: argparse.Namespace):
    """The trajectory the motion options give, and a UsageError when ``--frames`` asks for
    other frames than an exact motion's own (a file with rate columns, formulas)."""
    from symbio.motion import load_motion

    traj = load_motion(model, args.motion, **_motion_options(args))
    if traj.exact and args.frames is not None and args.frames.strip() != "input":
        raise UsageError(
            f"--frames {args.frames}: {args.motion} gives velocities and accelerations, so "
            "it is used exactly at its own frames (leave out --frames, or the rate columns "
            "with --ignore)"
        )
    return traj


def _with_loads(model, traj, args: argparse.Namespace):
    """``traj`` with the external loads of ``--loads FILE`` (an OpenSim ExternalLoads XML)
    at its frames, when given."""
    if not getattr(args, "loads", None):
        return traj
    from symbio.motion.formats.external_loads import read_external_loads

    return traj.with_loads(*read_external_loads(args.loads, model, traj.t))


def _add_loads_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--loads", metavar="FILE",
        help="external loads (an OpenSim ExternalLoads .xml and its data file): applied to "
        "the model's [external_loads.NAME], interpolated at the motion's frames",
    )


def _no_reading_options(args: argparse.Namespace, why: str) -> None:
    """A UsageError when options that read a motion file are given without one."""
    given = [flag for flag, on in (
        ("--frames", args.frames is not None), ("--lowpass", args.lowpass is not None),
        ("--spline", getattr(args, "spline", None) is not None),
        ("--in-degrees/--in-radians", args.in_degrees is not None), ("--ignore", args.ignore),
        ("--map", args.map), ("--axes", args.axes),
    ) if on]
    if given:
        raise UsageError(f"{', '.join(given)} without a motion file: {why}")


def _add_motion_arguments(p: argparse.ArgumentParser, motion: bool = True) -> None:
    """The options that say which motion (``motion``: also ``--motion``), and how a
    motion file is read and sampled."""
    if motion:
        p.add_argument(
            "--motion",
            default="synthetic",
            help="marker file (CSV, TRC, C3D), angle file (CSV, .mot, .sto) or 'synthetic' "
            "(a synthetic task of the model file, --task; default)",
        )
    p.add_argument("--lowpass", type=float, help="Butterworth low-pass cutoff [Hz]")
    p.add_argument(
        "--filter", choices=("butterworth", "opensim"), default=None,
        help="the low-pass: butterworth (zero-lag, order 4; default) or opensim (what "
        "OpenSim's ID and SO tools do: 3rd-order IIR forward and backward after padding "
        "half the samples by odd reflection)",
    )
    p.add_argument(
        "--spline", choices=("cubic", "quintic"), default=None,
        help="splines through the samples that give q, q' and q'': cubic (the paper's, "
        "default) or quintic (natural, as OpenSim's GCVSpline fits coordinates)",
    )
    p.add_argument(
        "--allow-out-of-range",
        action="store_true",
        help="warn, instead of stopping, when the motion leaves a joint's range (moment arms "
        "are then extrapolated) or its angles do not look like the unit its file declares",
    )
    p.add_argument(
        "--frames",
        metavar="SPEC",
        help="where the motion is evaluated: 'input' (the file's own frames; default for "
        "files), 'refit:N' (the paper's K' = N*K points; default refit:4 for the "
        "synthetic task) or 'rate:HZ'",
    )
    unit = p.add_mutually_exclusive_group()
    unit.add_argument(
        "--in-degrees", dest="in_degrees", action="store_const", const=True, default=None,
        help="the angle file's angles are in degrees (when its header does not say)",
    )
    unit.add_argument(
        "--in-radians", dest="in_degrees", action="store_const", const=False,
        help="the angle file's angles are in radians (when its header does not say)",
    )
    p.add_argument(
        "--ignore", action="append", metavar="COL", default=[],
        help="a column of the angle file to leave out (repeat for several)",
    )
    p.add_argument(
        "--map", action="append", metavar="NAME=JOINT[:SIGN[:OFFSET_DEG]]", default=[],
        help="read the angle file's column NAME as joint JOINT's angle, theta = SIGN * value "
        "+ OFFSET_DEG (repeatable; a joint's 'coordinates' in the model file do the same "
        "for good)",
    )
    p.add_argument(
        "--axes", metavar="A,B",
        help="the marker file's axes that hold the model's x and y (default X,Y; e.g. X,Z "
        "for a Z-up recording, a sign flips an axis: X,-Z)",
    )


def cmd_solve(args: argparse.Namespace) -> int:
    from symbio.motion import MotionError
    from symbio.solve import ResultWriter, RunTally, SolveError, solve_chunks

    if not (math.isfinite(args.p) and args.p >= 1):
        raise UsageError(f"--p {args.p:g}: expected a power p >= 1")
    if not (math.isfinite(args.regularization) and args.regularization >= 0):
        raise UsageError(f"--regularization {args.regularization:g}: expected a number >= 0")

    if not (math.isfinite(args.noise) and args.noise >= 0) or (
        args.lowpass is not None and not (math.isfinite(args.lowpass) and args.lowpass > 0)
    ):
        raise UsageError("--noise must be >= 0 and --lowpass > 0")
    if args.reserve is not None and not (math.isfinite(args.reserve) and args.reserve > 0):
        raise UsageError(
            f"--reserve {args.reserve:g}: expected the reserve actuators' cost weight, a "
            "positive number (leave --reserve out for none)"
        )
    if args.seed < 0:
        raise UsageError(f"--seed {args.seed}: expected an integer >= 0")
    if args.output and Path(args.output).suffix.lower() not in (".csv", ".sto"):
        suffix = Path(args.output).suffix or "no extension"
        raise UsageError(
            f"-o {args.output}: results are written as .csv (with a .json sidecar) or "
            f"OpenSim .sto, not {suffix}"
        )
    model = load_model(args.file)
    _need_muscles(model, "symbio solve (static optimization shares torques among muscles)")
    _note_stale_package(model, args)
    try:
        traj = _with_loads(model, _load_motion(model, args), args)
        cost = args.cost
        if args.regularization:
            if cost != "power":
                raise UsageError("--regularization applies to --cost power only")
            from symbio.optimize import Cost

            cost = Cost("power", args.p, regularization=args.regularization)
        chunks = solve_chunks(
            model,
            traj,
            cost=cost,
            p=args.p,
            coords=args.coords,
            form=args.form,
            reserve=args.reserve,
            progress=not args.quiet,
            kernels_dir=args.kernels,
            muscles=args.muscle_model,
            solver=args.solver,
        )
        # a long motion is solved and written chunk by chunk: one chunk in memory at a time
        with contextlib.ExitStack() as stack:
            writer = stack.enter_context(ResultWriter(args.output)) if args.output else None
            tally = writer.tally if writer is not None else RunTally()
            first = None
            for part in chunks:
                if writer is not None:
                    writer.add(part)
                else:
                    tally.add(part)
                if first is None:
                    first = dataclasses.replace(part, problem=None)
    except (MotionError, SolveError) as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        if args.output is None:
            raise
        raise _cannot_write(exc, args.output) from None
    print(first.summary(tally))
    if writer is not None:
        print("wrote " + ", ".join(str(w) for w in writer.written))
    ok = tally.counts["optimal"] == tally.frames
    return 0 if ok or args.allow_infeasible else 3


def cmd_id(args: argparse.Namespace) -> int:
    import numpy as np

    from symbio.dynamics import inverse_dynamics
    from symbio.motion import MotionError

    if args.output and Path(args.output).suffix.lower() not in (".csv", ".sto"):
        suffix = Path(args.output).suffix or "no extension"
        raise UsageError(f"-o {args.output}: inverse dynamics is written as OpenSim .sto or "
                         f".csv (with a .json sidecar), not {suffix}")
    if not (math.isfinite(args.noise) and args.noise >= 0) or args.seed < 0:
        raise UsageError("--noise must be >= 0 and --seed an integer >= 0")
    model = load_model(args.file)
    try:
        traj = _with_loads(model, _load_motion(model, args), args)
        res = inverse_dynamics(model, traj, kernels_dir=args.kernels)
    except MotionError as exc:
        raise UsageError(str(exc)) from None
    peak = np.max(np.abs(res.tau), axis=0)
    print(f"{res.model}: inverse dynamics of {len(res.time)} frames (joint torques, N m)"
          + (" — SYNTHETIC motion" if res.synthetic else ""))
    for name, joint, value in zip(res.names, res.joints, peak, strict=True):
        print(f"  peak |{name}_moment| {value:.4g} N m (joint {joint})")
    if args.output:
        try:
            if Path(args.output).suffix.lower() == ".sto":
                written = [res.to_sto(args.output)]
            else:
                written = [Path(args.output), res.to_csv(args.output)]
        except OSError as exc:
            raise _cannot_write(exc, args.output) from None
        print("wrote " + ", ".join(str(w) for w in written))
    return 0


STUDIES = ("coordinates", "paths", "decomposition", "costs", "montecarlo", "all")
#: symbio.solve.MUSCLE_MODEL_NAMES, written out so that the parser imports no solver
MUSCLE_MODEL_CHOICES = ("ideal", "phys2", "phys3")
#: symbio.optimize.static.SOLVERS, written out so that the parser imports no solver
SOLVER_CHOICES = ("auto", "simplex", "newton", "daqp", "qpoases", "proxqp", "osqp", "highs",
                  "ipqp", "ipopt", "sqpmethod")
#: symbio.studies.figures.FIGURE_FORMATS (parsing the command line imports no plotting)
FIGURE_CHOICES = ("png", "pdf", "svg")
#: symbio.solve.COSTS, spelled here so that parsing the command line imports no solver
SOLVE_COSTS = (
    "stress", "force", "power", "relative", "volume", "minmax", "pseudoinverse",
    "pseudoinverse_release",
)


def _print_conclusions(results) -> None:
    from symbio.studies.report import _final_conclusions

    items = list(results.values()) if isinstance(results, dict) else list(results)
    final = _final_conclusions({r.name: r for r in items})
    for c in [c for r in items for c in r.conclusions] + final:
        print(f"  {c.section} {c.verdict}: {c.claim} ({c.evidence})")


def _print_task_verdicts(by_task) -> None:
    """Each claim with its verdict on every task (the numbers are in report.md)."""
    from symbio.studies.report import _final_conclusions

    rows: dict[tuple[str, str], list[str]] = {}
    claims: dict[tuple[str, str], str] = {}
    for task, results in by_task.items():
        items = list(results.values())
        for c in [c for r in items for c in r.conclusions] + _final_conclusions(results):
            k = (c.section, c.key or c.claim)
            claims.setdefault(k, f"{c.section} {c.claim}")
            rows.setdefault(k, []).append(f"{task}: {c.verdict.split(':')[0]}")
    for k, verdicts in rows.items():
        print(f"  {claims[k]}")
        print("      " + "; ".join(verdicts))


def _cannot_write(exc: OSError, default: str) -> UsageError:
    """The error of an output that could not be written, naming the file."""
    if exc.errno is None:  # a message of symbio's own (e.g. a CacheError)
        return UsageError(str(exc))
    where = exc.filename if exc.filename is not None else default
    return UsageError(f"cannot write {where}: {exc.strerror or exc}")


def cmd_study(args: argparse.Namespace) -> int:
    from symbio.motion import MotionError
    from symbio.solve import SolveError
    from symbio.studies import (
        CoordinatesStudy,
        CostsStudy,
        DecompositionStudy,
        PathsStudy,
        oi_variant_path,
        write_report,
    )
    from symbio.studies.figures import figure_format

    model = load_model(args.file)
    _need_muscles(model, "symbio study (every study compares muscle forces)")
    synthetic = args.motion == "synthetic"
    try:
        traj = _with_loads(model, _load_motion(model, args), args)
    except MotionError as exc:
        raise UsageError(str(exc)) from None
    which = (
        ("coordinates", "paths", "decomposition", "costs") if args.study == "all" else (args.study,)
    )
    if args.muscle_model == "phys3" and "costs" in which:
        # the costs study compares the regularized power cost, which takes its scale from the
        # whole motion: Phys. 3 solves frame after frame
        if args.study == "costs":
            raise UsageError("--muscle-model phys3: the costs study compares the regularized "
                             "power cost, which Phys. 3 cannot take (its scale is the whole "
                             "motion's); study costs with phys2")
        which = tuple(w for w in which if w != "costs")
        print("note: --muscle-model phys3: the costs study is left out (it compares the "
              "regularized power cost, which Phys. 3 cannot take)", file=sys.stderr)
    results: list = []
    studies: list = []
    for name in which:
        if name == "montecarlo":
            from symbio.studies.montecarlo import montecarlo_study, parse_perturbation

            if args.muscle_model != "ideal":
                raise UsageError(f"--muscle-model {args.muscle_model}: the montecarlo study "
                                 "samples ideal muscles only (for now)")

            if args.samples < 1:
                raise UsageError(f"--samples {args.samples}: expected 1 or more")
            if args.seed < 0:
                raise UsageError(f"--seed {args.seed}: expected an integer >= 0")
            try:
                perts = [parse_perturbation(x) for x in args.perturb] if args.perturb else None
                # the synthetic task by name and options (marker noise re-makes it), else
                # the motion read
                res = montecarlo_study(
                    model, "synthetic" if synthetic else traj, perts, n_samples=args.samples,
                    seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                    progress=not args.quiet,
                    motion_options=_motion_options(args) if synthetic else None,
                )
            except ValueError as exc:
                raise UsageError(str(exc)) from exc
            results.append(res)
            print(
                "parameter ranking (effect on the time-averaged muscle force: largest over "
                "muscles of |Spearman rho| x the std of that force over the samples):"
            )
            for pname, score in res.ranking[:10]:
                print(f"  {pname:<12} {score:.3g} N")
            continue
        if name == "coordinates":
            study = CoordinatesStudy()
        elif name == "paths":
            oi_file = args.oi or oi_variant_path(args.file)
            if not os.path.exists(oi_file):
                raise UsageError(
                    f"the paths study needs an origin-insertion variant: {oi_file} does not "
                    "exist (give one with --oi FILE)"
                )
            study = PathsStudy(load_model(oi_file))
        elif name == "decomposition":
            if args.muscle is not None and args.muscle not in {m.name for m in model.muscles}:
                names = ", ".join(m.name for m in model.muscles)
                raise UsageError(f"--muscle {args.muscle!r}: no such muscle; the model has {names}")
            if args.into < 2:
                raise UsageError(f"--into {args.into}: expected 2 or more sub-muscles")
            study = DecompositionStudy(args.muscle, args.into, args.pcsa)
        else:
            if args.P < 1:
                raise UsageError(f"--p {args.P}: expected a highest power of 1 or more")
            if args.joint is not None and args.joint not in {j.name for j in model.joints}:
                raise UsageError(f"--joint {args.joint!r}: the model has no such joint")
            study = CostsStudy(args.P, args.joint)
        studies.append(study)
    # with physiology, every study runs twice: with ideal muscles and with the Hill units,
    # and the report shows each verdict under both
    muscle_models = ["ideal"] + ([args.muscle_model] if args.muscle_model != "ideal" else [])
    by_muscles: dict[str, list] = {}
    for muscles in muscle_models if studies else []:
        try:
            by_muscles[muscles] = [
                study.run(model, traj, kernels_dir=args.kernels, muscles=muscles)
                for study in studies
            ]
        except (SolveError, MotionError) as exc:
            raise UsageError(str(exc)) from None
    results += by_muscles.get(args.muscle_model, [])
    try:
        with figure_format(args.figures):
            if len(by_muscles) > 1:
                from symbio.studies.report import TaskReport, verdict_changes

                changes = verdict_changes(by_muscles["ideal"], by_muscles[args.muscle_model])
                tasks = [
                    TaskReport("ideal", {r.name: r for r in by_muscles["ideal"]}, traj,
                               "ideal force generators, F = A sigma (the paper's muscles)"),
                    TaskReport(args.muscle_model,
                               {r.name: r for r in by_muscles[args.muscle_model]}, traj,
                               f"Hill-type units ({args.muscle_model}) where the model file "
                               "gives them"),
                ]
                report = write_report(tasks, args.output, notes=[changes.summary()])
            else:
                report = write_report(results, args.output,
                                      traj=traj if args.study == "all" else None)
    except OSError as exc:  # a full disk, ...: the old report, if any, is left whole
        raise _cannot_write(exc, args.output) from None
    if traj.synthetic:  # the synthetic task, or a file made from it (its header says so)
        print("SYNTHETIC motion (stands in for the paper's unavailable recording)")
    if len(by_muscles) > 1:
        _print_task_verdicts({k: {r.name: r for r in v} for k, v in by_muscles.items()})
        print(changes.summary())
    else:
        _print_conclusions(results)
    print(f"wrote {report} and its CSV and figure files to {args.output}/")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from symbio.motion import MotionError
    from symbio.progress import bar
    from symbio.studies import reproduce
    from symbio.studies.figures import figure_format

    model = load_model(resolve_model_file(args.model))
    _need_muscles(model, "symbio reproduce")
    runs = (len(args.task) if args.task else (0 if args.motion else max(len(model.tasks), 1)))
    runs += 1 if args.motion else 0
    steps = bar(runs, "reproduce", enabled=not args.quiet, unit="task")
    started = [0]

    def progress(text: str) -> None:  # a task (or the motion) begins: the last one is done
        if started[0]:
            steps.update(1)
        started[0] += 1
        steps.set_postfix_str(text)
        if args.verbose:
            print(f"  {text}", file=sys.stderr, flush=True)

    options = {}
    if args.motion is not None:  # how the file is read (the tasks are the model's own)
        options = _motion_options(argparse.Namespace(**{**vars(args), "task": None}))
    else:
        _no_reading_options(args, "reproduce runs the model's synthetic tasks the paper's way")
    try:
        with steps, figure_format(args.figures):
            results = reproduce(
                args.output, args.model, oi_path=args.oi, tasks=args.task, motion=args.motion,
                progress=None if args.quiet else progress, **options,
            )
    except MotionError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:  # a full disk, ...: the old report, if any, is left whole
        raise _cannot_write(exc, args.output) from None
    report = os.path.join(args.output, "report.md")
    if args.motion is None or args.task:
        print("SYNTHETIC tasks (stand in for the paper's unavailable recording)")
    _print_task_verdicts(results)
    print(f"wrote {report} and its CSV and figure files to {args.output}/")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from symbio.studies.plot import PlotError, plot_results

    out = args.output or str(Path(args.file).with_suffix(".png"))
    try:
        written = plot_results(args.file, out)
    except PlotError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise _cannot_write(exc, out) from None
    print(f"wrote {written}")
    return 0


def cmd_draw(args: argparse.Namespace) -> int:
    from symbio.motion import MotionError
    from symbio.studies.draw import DrawError, draw_model

    model = load_model(args.file)
    posture = _posture(args.posture, model, args.file)
    out = args.output or f"{model.name}.{'gif' if args.motion else 'png'}"
    traj = None
    if not args.motion:
        if args.task is not None:
            raise UsageError("--task names the synthetic task to animate: give --motion synthetic")
        _no_reading_options(args, "they read a motion: give --motion")
    else:
        if posture:
            raise UsageError("--posture draws one posture; --motion animates a motion: give one")
        try:
            traj = _load_motion(model, args)
        except MotionError as exc:
            raise UsageError(str(exc)) from None
    try:
        written = draw_model(model, out, posture, motion=traj)
    except DrawError as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:
        raise _cannot_write(exc, out) from None
    print(f"wrote {written}")
    return 0


def cmd_cache(args: argparse.Namespace) -> int:
    from symbio.kernels import cache_root, clean, entries

    if args.action == "list":
        items = entries()
        print(f"kernel cache {cache_root()}: {len(items)} package(s)")
        for e in items:
            print("  " + e.describe())
        total = sum(e.size for e in items)
        print(f"total {total / 1e6:.2f} MB")
        return 0
    n, freed = clean(args.model)
    print(f"removed {n} package(s), freed {freed / 1e6:.2f} MB from {cache_root()}")
    return 0


def _output_file(path: str, flag: str = "-o") -> None:
    """A file to write must go into an existing folder and must not be a folder."""
    folder = os.path.dirname(path) or "."
    if os.path.isdir(path):
        raise UsageError(f"{flag} {path}: is a folder; expected a file name")
    if not os.path.isdir(folder):
        raise UsageError(f"{flag} {path}: no such folder {folder}/ (create it first)")


def cmd_export_osim(args: argparse.Namespace) -> int:
    import subprocess

    load_model(args.file)  # report model errors here, cleanly
    _output_file(args.output)
    # OpenSim bundles its own CasADi and clashes with ours: export in a fresh process
    cmd = [sys.executable, "-m", "symbio.opensim.export", args.file, args.output,
           "--muscle-kind", args.muscle_kind]
    try:
        return subprocess.run(cmd).returncode
    except OSError as exc:
        print(f"symbio: error: cannot run OpenSim export: {exc}", file=sys.stderr)
        return 1


def cmd_import_osim(args: argparse.Namespace) -> int:
    import subprocess

    if not os.path.isfile(args.file):
        what = "is not a file" if os.path.exists(args.file) else "no such file"
        raise UsageError(f"{args.file}: {what} (expected an OpenSim model, .osim)")
    _output_file(args.output)
    if not (math.isfinite(args.sigma_max) and args.sigma_max > 0):
        raise UsageError(f"--sigma-max {args.sigma_max:g}: expected a stress > 0 [MPa]")
    # OpenSim bundles its own CasADi and clashes with ours: import in a fresh process
    cmd = [sys.executable, "-m", "symbio.opensim.importer", args.file, args.output,
           "--sigma-max", repr(args.sigma_max), "--support-name", args.support_name]
    if args.fit_moment_arms:
        cmd.append("--fit-moment-arms")
    if args.loads is not None:
        if not os.path.isfile(args.loads):
            raise UsageError(f"--loads {args.loads}: no such file (expected an OpenSim "
                             "ExternalLoads .xml)")
        cmd += ["--loads", args.loads]
    try:
        return subprocess.run(cmd).returncode
    except OSError as exc:
        print(f"symbio: error: cannot run OpenSim import: {exc}", file=sys.stderr)
        return 1


#: commands whose FILE argument is a model file (or a bundled model's name)
FILE_COMMANDS = ("check", "equations", "compile", "solve", "id", "study", "export-osim")

COMMANDS: dict[str, Callable[[argparse.Namespace], int]] = {
    "check": cmd_check,
    "equations": cmd_equations,
    "compile": cmd_compile,
    "solve": cmd_solve,
    "id": cmd_id,
    "study": cmd_study,
    "reproduce": cmd_reproduce,
    "plot": cmd_plot,
    "draw": cmd_draw,
    "cache": cmd_cache,
    "export-osim": cmd_export_osim,
    "import-osim": cmd_import_osim,
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="symbio",
        description="Symbolic model generation and kernels for planar musculoskeletal models.",
    )
    parser.add_argument("--version", action="version", version=f"symbio {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    # -q and -v mean the same on every command
    common = argparse.ArgumentParser(add_help=False)
    level = common.add_mutually_exclusive_group()
    level.add_argument(
        "-q", "--quiet", action="store_true",
        help="only the results, warnings and errors: no progress messages or details",
    )
    level.add_argument(
        "-v", "--verbose", action="store_true",
        help="details too (compile: the operation counts of every kernel)",
    )

    def add(name: str, **kw) -> argparse.ArgumentParser:
        return sub.add_parser(name, parents=[common], **kw)

    p = add("check", help="validate a model file and print a summary")
    p.add_argument("file", help="model file (TOML)")
    p.add_argument(
        "--posture",
        action="append",
        metavar="JOINT=DEG",
        help="relative joint angle for the moment-arm report (repeatable); "
        "default: the model's reference_posture",
    )
    p = add("equations", help="derive and print the equations of motion")
    p.add_argument("file", help="model file (TOML)")
    p.add_argument(
        "--coords",
        choices=sets.spellings(),
        default="absolute_angles",
        metavar="SET",
        help=f"coordinate set: {_sets_help()} (default: absolute_angles)",
    )
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")
    p.add_argument(
        "--matrix",
        action="append",
        metavar="NAME",
        help="print only this matrix (repeatable): mass_matrix, velocity_terms, gravity, B, "
        "constraints, constraint_jacobian, constraint_rhs, D, gamma, E_star",
    )
    p = add("compile", help="derive the equations and emit C, NumPy and CasADi kernels")
    p.add_argument("file", help="model file (TOML)")
    p.add_argument("-o", "--output", help="output package directory (default generated/<model>)")
    p.add_argument(
        "--coords",
        default="all",
        metavar="SETS",
        help=f"comma-separated coordinate sets, or all (default): {_sets_help()}",
    )
    p.add_argument(
        "--targets", default="c,python,casadi", help="comma-separated targets (default: all)"
    )
    p.add_argument(
        "--bake", action="store_true", help="bake the parameter values into the code (faster)"
    )
    p.add_argument("--no-build", action="store_true", help="do not compile the C library now")
    p.add_argument(
        "--force", action="store_true",
        help="derive and write the package again even when the one in the output folder is "
        "up to date (same model content, symbio version and generator, coordinate sets and "
        "targets)",
    )

    p = add("solve", help="muscle forces from motion by static optimization")
    p.add_argument("file", help="model file (TOML)")
    _add_motion_arguments(p)
    _add_loads_argument(p)
    p.add_argument(
        "--cost",
        default="stress",
        choices=SOLVE_COSTS,
        help="stress (eq. 22), force (23), power (24), relative F/F_max, volume (stress "
        "weighted by muscle volume: decomposition-invariant), minmax, or the pseudoinverse "
        "(25) with the paper's post-processing, or with clipped muscles released "
        "(pseudoinverse_release: the p = 2 optimum); default stress",
    )
    p.add_argument("--p", type=float, default=2.0, help="power of the cost (default 2)")
    p.add_argument(
        "--regularization",
        type=float,
        default=0.0,
        metavar="EPS",
        help="power cost only: weights A (|v| + EPS max|v|), which determine the forces where "
        "v = 0 (default 0: eq. 24 as written)",
    )
    p.add_argument(
        "--coords",
        default="absolute_angles",
        choices=sets.spellings(),
        metavar="SET",
        help=f"coordinate set: {_sets_help()} (default: absolute_angles)",
    )
    p.add_argument("--form", default="per_frame", choices=("per_frame", "trajectory"))
    p.add_argument(
        "--solver", default="auto", choices=SOLVER_CHOICES, metavar="SOLVER",
        help="auto (default): the simplex method for p = 1 and min-max, the active-set "
        "method for p = 2, Newton steps of exact QPs for other p; or one of "
        f"{', '.join(SOLVER_CHOICES[1:])} (ipopt: the NLP from the emitted CasADi functions)",
    )
    p.add_argument("--reserve", type=float, help="add reserve actuators with this cost weight")
    p.add_argument(
        "--muscle-model", default="ideal", choices=MUSCLE_MODEL_CHOICES,
        help="ideal: F = A sigma (default); phys2: Hill-type units with a rigid tendon "
        "(the model file's [muscles.NAME.physiology]), activations a in [a_min, 1]; "
        "phys3: phys2 with activation dynamics between frames (seed 001 eqs. 12-17)",
    )
    p.add_argument(
        "--task", help="with --motion synthetic: the model file's task (default: its first)"
    )
    p.add_argument("--noise", type=float, default=0.0, help="synthetic marker noise std [m]")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic noise")
    p.add_argument(
        "-o",
        "--output",
        help=(
            "results file: .csv (plain, with a <file>.json sidecar of metadata and "
            "units) or OpenSim .sto (forces, and <stem>_activation.sto)"
        ),
    )
    p.add_argument(
        "--kernels",
        metavar="DIR",
        help="kernel package to use (as written by `symbio compile -o DIR`); default: "
        "generated/<model> if it matches the model, else the cache (compiled if needed)",
    )
    p.add_argument(
        "--allow-infeasible", action="store_true", help="exit 0 even if some frames are infeasible"
    )

    p = add("id", help="inverse dynamics: the joint torques of a motion (OpenSim's layout)")
    p.add_argument("file", help="model file (TOML)")
    _add_motion_arguments(p)
    _add_loads_argument(p)
    p.add_argument(
        "--task", help="with --motion synthetic: the model file's task (default: its first)"
    )
    p.add_argument("--noise", type=float, default=0.0, help="synthetic marker noise std [m]")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic noise")
    p.add_argument(
        "-o", "--output",
        help="results file: OpenSim .sto (<coordinate>_moment columns, N m, as OpenSim's "
        "InverseDynamicsTool writes them) or .csv (with a <file>.json sidecar)",
    )
    p.add_argument("--kernels", metavar="DIR", help="kernel package to use (as `symbio "
                   "compile -o DIR` wrote it, with the joint_angles set); default: the cache")

    p = add(
        "study", help="a sensitivity study of seed 004 §6 on a synthetic task or your motion, "
        "with a report"
    )
    p.add_argument(
        "study",
        choices=STUDIES,
        help="which comparison (all: the four of §6 and Fig. 9; montecarlo is not part of all)",
    )
    p.add_argument("file", help="model file (TOML)")
    p.add_argument("-o", "--output", default="report", help="output directory (default report/)")
    p.add_argument(
        "--oi", help="origin-insertion variant for the paths study (default <stem>_oi.toml)"
    )
    p.add_argument(
        "--task", help="the model file's synthetic task to study (default: its first task)"
    )
    _add_motion_arguments(p)
    _add_loads_argument(p)
    p.add_argument(
        "--muscle-model", default="ideal", choices=MUSCLE_MODEL_CHOICES,
        help="the muscles of every run: ideal (default), phys2 or phys3 (Hill-type units of "
        "the model file's [muscles.NAME.physiology]; see symbio solve --help): each study "
        "then runs with ideal muscles and with these, and the report says which conclusions "
        "change (the costs study leaves out the pseudoinverse, and phys3 the costs study); "
        "not for montecarlo",
    )
    p.add_argument(
        "--muscle",
        help="muscle to decompose (default: the one crossing the most joints, largest PCSA "
        "among those: m4 for the upper limb)",
    )
    p.add_argument("--into", type=int, default=2, help="number of sub-muscles (default 2)")
    p.add_argument(
        "--pcsa", default="divide", choices=("divide", "copy"), help="PCSA sharing (default divide)"
    )
    p.add_argument(
        "--p",
        "--P",
        dest="P",
        type=int,
        default=3,
        help="costs study: the highest power p of the stress cost, p = 1..P (default 3)",
    )
    p.add_argument(
        "--joint",
        help="costs study: the joint whose reaction is compared (default: the joint most "
        "muscles cross)",
    )
    p.add_argument("--samples", type=int, default=1000, help="Monte Carlo samples (default 1000)")
    p.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (default 0)")
    p.add_argument(
        "--perturb",
        action="append",
        metavar="NAME=SPEC",
        help="Monte Carlo perturbation (repeatable): NAME is a kernel parameter (m4_A, S1_m, "
        "patterns like '*_A') or key (segments.S1.mass) or marker_noise; SPEC is SCALE or "
        "DIST:SCALE[:abs], DIST normal|uniform|lognormal, relative unless :abs (marker_noise: "
        "std in m). Default: normal 10 %% on every PCSA and segment mass",
    )
    p.add_argument(
        "--workers", type=int, help="Monte Carlo local processes (default min(CPUs, 4); 1 serial)"
    )
    p.add_argument(
        "--scheduler", metavar="ADDRESS", help="Dask scheduler address, or 'local' (LocalCluster)"
    )
    p.add_argument(
        "--kernels",
        metavar="DIR",
        help="kernel package of the model for its own runs (as written by `symbio compile`)",
    )
    p.add_argument("--figures", choices=FIGURE_CHOICES, default="png",
                   help="format of the figures (default png)")

    p = add("reproduce", help="run all four studies of seed 004 §6 and write a report")
    p.add_argument("-o", "--output", default="report", help="output directory (default report/)")
    p.add_argument(
        "--model",
        default="upper_limb",
        help="model file or bundled model name (default: the bundled upper_limb)",
    )
    p.add_argument("--oi", help="origin-insertion variant (default <stem>_oi.toml)")
    p.add_argument(
        "--task",
        action="append",
        metavar="NAME",
        help="a synthetic task of the model file (repeat for several; default: every task)",
    )
    p.add_argument(
        "--motion",
        help="also (or, without --task, only) run on this marker or angle file",
    )
    _add_motion_arguments(p, motion=False)
    p.add_argument("--figures", choices=FIGURE_CHOICES, default="png",
                   help="format of the figures (default png)")

    p = add("plot", help="draw a results file's forces, activations and reactions against time")
    p.add_argument("file", help="results CSV written by `symbio solve -o` (with its .json sidecar)")
    p.add_argument(
        "-o", "--output",
        help="figure to write: .png, .pdf or .svg (default: the results file's name, .png)",
    )

    p = add("draw", help="a picture of the model at a posture, or a GIF of it over a motion")
    p.add_argument("file", help="model file (TOML)")
    p.add_argument(
        "--posture", action="append", metavar="JOINT=DEG",
        help="relative joint angle (repeatable); default: the model's reference_posture",
    )
    p.add_argument(
        "-o", "--output",
        help="picture to write: .png, .pdf, .svg, or .gif with --motion (default <model>.png "
        "or <model>.gif)",
    )
    p.add_argument("--task", help="with --motion synthetic: the model file's task")
    _add_motion_arguments(p)
    p.set_defaults(motion=None)

    p = add("cache", help="show or free the kernel cache")
    p.add_argument(
        "action", choices=("list", "clean"), help="list the cached packages, or remove them"
    )
    p.add_argument("--model", help="clean: only the packages of this model (by name)")

    p = add(
        "export-osim",
        help="write the model as an OpenSim .osim file (needs the 'opensim' extra)",
        description="Write the model as an OpenSim model: the support becomes ground (a "
        "prescribed support is fixed at its nominal position), joints PinJoints with "
        "relative-angle coordinates, points-path muscles PathActuators (or rigid-tendon "
        "muscles); effective-path muscles are skipped with a warning.",
    )
    p.add_argument("file", help="model file (TOML)")
    p.add_argument("-o", "--output", required=True, help="OpenSim model to write (.osim)")
    p.add_argument(
        "--muscle-kind",
        choices=("path_actuator", "rigid_tendon"),
        default="path_actuator",
        help="OpenSim actuator for a muscle (default path_actuator: force = control A sigma_max)",
    )

    p = add(
        "import-osim",
        help="read a planar OpenSim model (.osim) into a model file (needs the 'opensim' extra)",
        description="Read the planar subset of an OpenSim model: bodies, PinJoints and "
        "CustomJoints about z (a knee whose centre moves with its angle through SimmSplines; "
        "a planar free joint on ground as a floating base: its translations are the "
        "support's motion), WeldJoints (lumped into the parent), PathActuators/Muscles with "
        "path points, conditional and moving path points (with their out-of-plane offsets), "
        "markers. Anything else (wrapping surfaces, rotations out of the plane) is rejected "
        "naming the component (exit 2). With --fit-moment-arms, muscles get effective paths "
        "with cubic moment-arm polynomials fitted to OpenSim's moment arms. With --loads, "
        "the ExternalForces of an OpenSim ExternalLoads file are declared as the model's "
        "external loads.",
    )
    p.add_argument("file", help="OpenSim model (.osim)")
    p.add_argument("-o", "--output", required=True, help="model file to write (TOML)")
    p.add_argument(
        "--fit-moment-arms",
        action="store_true",
        help="write effective paths with cubic moment arms r(alpha) fitted to OpenSim's",
    )
    p.add_argument(
        "--sigma-max", type=float, default=0.75, help="sigma_max [MPa]: pcsa = F_max/sigma_max"
    )
    p.add_argument("--support-name", default="ground", help="name of the support (ground)")
    p.add_argument("--loads", default=None, metavar="XML",
                   help="declare the external loads of this OpenSim ExternalLoads file")
    return parser


def _run(args: argparse.Namespace) -> int:
    """Run the command; a motion used despite a failed check (``--allow-out-of-range``)
    is reported as ``symbio: warning: …`` on stderr, like symbio's other warnings."""
    import warnings

    from symbio.motion import MotionWarning

    default = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, MotionWarning):
            print(f"symbio: warning: {message}", file=sys.stderr)
        else:
            default(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", MotionWarning)
        warnings.showwarning = show
        return COMMANDS[args.command](args)


#: the other errors that mean bad input or an unusable folder (exit 2), as (module, class):
#: looked up only in the modules a command imported (an exception of a class can only be
#: raised once its module is loaded), so that ``symbio solve`` imports no study, report
#: or code generator just to name their errors
USER_ERRORS: tuple[tuple[str, str], ...] = (
    ("symbio.kernels.store", "KernelsError"),
    ("symbio.kernels.cache", "CacheError"),
    ("symbio.codegen.options", "PackageFolderError"),
    ("symbio.studies.paths", "PathsError"),
    ("symbio.studies.report", "ReportFolderError"),
)


def _loaded_error_classes() -> tuple[type[BaseException], ...]:
    """The classes of :data:`USER_ERRORS` whose modules are loaded."""
    found = []
    for module, name in USER_ERRORS:
        loaded = sys.modules.get(module)
        if loaded is not None:
            found.append(getattr(loaded, name))
    return tuple(found)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        if args.command in FILE_COMMANDS:
            args.file = str(resolve_model_file(args.file))
        return _run(args)
    except (ModelError, UsageError) as exc:
        print(f"symbio: error: {exc}", file=sys.stderr)
        return EXIT_MODEL_ERROR
    except KeyboardInterrupt:
        print("symbio: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader (e.g. `| head`) stopped reading: stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141
    except Exception as exc:  # never show a user a traceback unless asked to
        if isinstance(exc, _loaded_error_classes()):
            print(f"symbio: error: {exc}", file=sys.stderr)
            return EXIT_MODEL_ERROR
        if os.environ.get("SYMBIO_DEBUG"):
            raise
        print(
            f"symbio: internal error: {type(exc).__name__}: {exc} "
            "(set SYMBIO_DEBUG=1 for a traceback, and please report it)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":
    sys.exit(main())
