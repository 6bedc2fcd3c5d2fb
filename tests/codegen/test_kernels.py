"""Emitted C, NumPy and CasADi kernels agree with direct SymPy evaluation (lambdify of
the uncompressed expressions, without CSE) to 2e-12 relative, on 10,000 random states,
batched and one frame at a time, for every function and coordinate set (the worst,
matrix-R's acceleration right-hand side through CasADi, is about 1e-12: rounding in its
cancelling terms, which depends on the order CSE writes them in)."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
import sympy as sp

from symbio.codegen.functions import kernels_for
from symbio.formulations.numeric import Evaluator
from symbio.model import load_model
from tests.codegen._packages import compiled
from tests.formulations._states import AllSets, random_angles

N_STATES = 10_000
TOL = 2e-12


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    model = load_model("upper_limb_oi")  # effective and points paths
    out = tmp_path_factory.mktemp("gen") / "upper_limb_oi"
    report, pkg = compiled(model, out)
    sets = AllSets.of(model, matrix_r=True)
    rng = np.random.default_rng(99)
    phi = np.array([random_angles(model, rng) for _ in range(N_STATES)])
    n = model.dof
    states = {
        "phi": phi,
        "phid": rng.normal(0, 2, (N_STATES, n)),
        "phidd": rng.normal(0, 5, (N_STATES, n)),
        "s": np.hstack([rng.normal(0, 0.05, (N_STATES, 2)), rng.normal(0, 1, (N_STATES, 4))]),
        "sigma": rng.uniform(0, 7.5e5, (N_STATES, len(model.muscles))),
    }
    return model, report, pkg, sets, states


def _inputs(sets: AllSets, coords: str, st: dict, rng) -> dict[str, np.ndarray]:
    """Argument arrays of a coordinate set, consistent with the joint-angle states."""
    s = st["s"]
    sup = {"r": s[:, 0:2], "rd": s[:, 2:4], "rdd": s[:, 4:6]}
    if not sets.eqs["joint"].support.inputs:  # a fixed support has no inputs
        sup = {}
    if coords == "joint":
        q, qd, qdd = st["phi"], st["phid"], st["phidd"]
    elif coords == "relative":
        T = sets.relative_matrix()
        q, qd, qdd = st["phi"] @ T.T, st["phid"] @ T.T, st["phidd"] @ T.T
    else:
        J = sets.ev["joint"]
        x, xd, xdd = sets.maps[coords]
        kw = dict(q=st["phi"], qd=st["phid"], qdd=st["phidd"], **sup)
        q = J.batch(x, **kw)[:, :, 0]
        qd = J.batch(xd, **kw)[:, :, 0]
        qdd = J.batch(xdd, **kw)[:, :, 0]
    n_lam = len(sets.eqs[coords].multipliers)
    return {
        "q": q,
        "qd": qd,
        "qdd": qdd,
        "s": s,
        "sigma": st["sigma"],
        "lam": rng.normal(0, 100, (q.shape[0], n_lam)),
    }


def _relerr(a, b) -> float:
    a = np.asarray(a, float).reshape(b.shape)
    assert np.isfinite(b).all()
    scale = np.maximum(np.abs(b).reshape(b.shape[0], -1).max(axis=1), 1e-300)
    diff = np.abs(a - b).reshape(b.shape[0], -1).max(axis=1)
    return float((diff / scale).max())


@pytest.mark.parametrize("coords", ["joint", "relative", "natural", "absolute", "matrix_r"])
def test_all_targets_agree_with_sympy(setup, coords):
    model, report, pkg, sets, st = setup
    eq = sets.eqs[coords]
    ref = Evaluator(eq, cse=False)
    rng = np.random.default_rng(5)
    inp = _inputs(sets, coords, st, rng)
    sup = {"r": inp["s"][:, 0:2], "rd": inp["s"][:, 2:4], "rdd": inp["s"][:, 4:6]}
    c = pkg.load("c")
    npk = pkg.load("numpy")
    cas = pkg.load("casadi")
    worst: dict[str, float] = {}
    for k in kernels_for(eq):
        spec = next(f for f in pkg.MANIFEST["functions"] if f["name"] == k.name)
        kin = dict(inp)
        if k.name.endswith("_constraints"):
            # Φ vanishes on consistent states; test it off the constraint manifold
            kin["q"] = inp["q"] + rng.normal(0, 1e-2, inp["q"].shape)
        args = [kin[a["name"]] for a in spec["args"] if a["name"] != "params"]
        state = {n: kin[n] for n in ("q", "qd", "qdd", "sigma", "lam")}
        # structured kernels (composite bodies, recursive Newton–Euler, named forces) are
        # checked against the expanded equations (M̄ = DᵀMD, M̄q̈ + d̄ − f̄_g, …), an
        # independent derivation
        refs = [k.references[o.name]() if o.name in k.references else o.matrix
                for o in k.outputs]
        assert not k.intermediates or k.references, k.name
        expect = [ref.batch(m, **state, **sup) for m in refs]
        for target, kern in (("c", c), ("numpy", npk)):
            got = getattr(kern, k.name)(*args)
            got = got if isinstance(got, tuple) else (got,)
            for g, e in zip(got, expect, strict=True):
                worst[f"{target}:{k.name}"] = _relerr(g, e)
        # CasADi, mapped over all frames in one call
        F = cas[k.name].map(N_STATES)
        res = F(*[a.T for a in args], pkg.DEFAULT_PARAMETERS)
        res = res if isinstance(res, tuple) else (res,)
        for r, e in zip(res, expect, strict=True):
            rows, cols = e.shape[1:]
            arr = np.array(r).reshape(rows, N_STATES, cols).transpose(1, 0, 2)
            worst[f"casadi:{k.name}"] = _relerr(arr, e)
        # one frame at a time: NumPy and CasADi on 200 frames, C single-frame symbol below
        for i in range(0, N_STATES, 50):
            one = [a[i] for a in args]
            got = getattr(npk, k.name)(*one)
            got = got if isinstance(got, tuple) else (got,)
            for g, e in zip(got, expect, strict=True):
                worst[f"numpy1:{k.name}"] = max(
                    worst.get(f"numpy1:{k.name}", 0.0), _relerr(g[None], e[i : i + 1])
                )
            res = cas[k.name](*one, pkg.DEFAULT_PARAMETERS)
            res = res if isinstance(res, tuple) else (res,)
            for r, e in zip(res, expect, strict=True):
                worst[f"casadi1:{k.name}"] = max(
                    worst.get(f"casadi1:{k.name}", 0.0),
                    _relerr(np.array(r)[None], e[i : i + 1]),
                )
        _check_c_single_frame(c, pkg, k.name, spec, args, expect, worst)
    bad = {k: v for k, v in worst.items() if not v < TOL}
    print(f"{coords}: worst relative error {max(worst.values()):.2e} over {len(worst)} checks")
    assert not bad, bad


def _check_c_single_frame(c, pkg, name, spec, args, expect, worst):
    """The unbatched C entry point, called frame by frame through ctypes."""
    P = ctypes.POINTER(ctypes.c_double)
    fn = getattr(c._lib, f"{pkg.MANIFEST['prefix']}_{name}")
    fn.restype = None
    p = np.ascontiguousarray(pkg.DEFAULT_PARAMETERS)
    outs = [np.empty(o["shape"]) for o in spec["outputs"]]
    rows = [np.ascontiguousarray(a) for a in args]
    err = 0.0
    for i in range(N_STATES):
        fn(
            *[r[i].ctypes.data_as(P) for r in rows],
            p.ctypes.data_as(P),
            *[o.ctypes.data_as(P) for o in outs],
        )
        for o, e in zip(outs, expect, strict=True):
            err = max(err, _relerr(o[None], e[i : i + 1]))
    worst[f"c1:{name}"] = err


def test_reference_lambdify_matches_exact_evaluation(setup):
    """The reference itself: lambdify agrees with SymPy's exact evaluation (evalf)."""
    model, report, pkg, sets, st = setup
    eq = sets.eqs["joint"]
    ref = Evaluator(eq, cse=False)
    expr = eq.inverse_dynamics().col_join(eq.B.reshape(eq.B.shape[0] * eq.B.shape[1], 1))
    args = ref.args()
    for i in range(5):
        vals = ref.values(
            q=st["phi"][i],
            qd=st["phid"][i],
            qdd=st["phidd"][i],
            r=st["s"][i, :2],
            rd=st["s"][i, 2:4],
            rdd=st["s"][i, 4:],
        )
        exact = np.array(expr.evalf(30, subs=dict(zip(args, vals, strict=True))), dtype=float)
        got = ref(
            expr,
            q=st["phi"][i],
            qd=st["phid"][i],
            qdd=st["phidd"][i],
            r=st["s"][i, :2],
            rd=st["s"][i, 2:4],
            rdd=st["s"][i, 4:],
        )
        np.testing.assert_allclose(got, exact, rtol=1e-13, atol=1e-13 * np.abs(exact).max())


def test_op_counts_reported(setup):
    model, report, pkg, sets, st = setup
    for f in pkg.MANIFEST["functions"]:
        assert f["ops_cse"] <= f["ops"]
    assert "ops after CSE" in report.table()
    big = [f for f in pkg.MANIFEST["functions"] if f["ops"] > 1000]
    assert big and all(f["ops_cse"] < f["ops"] for f in big)


def test_changed_parameter_equals_recompiled_model(setup, tmp_path):
    """A kernel evaluated with a changed parameter equals one compiled from a model
    file with that value (no recompilation needed for studies)."""
    from symbio.model import set_parameter

    model, report, pkg, sets, st = setup
    changed = set_parameter(model, "segments.S1.mass", "3.5 kg")
    changed = set_parameter(changed, "muscles.m4.pcsa", "800 mm^2")
    changed = set_parameter(
        changed, "muscles.m4.path.joints.E.moment_arm.coefficients[3]", "-50 mm"
    )
    _, pkg2 = compiled(
        changed, tmp_path / "changed", coords=["joint", "natural"], targets=["c", "python"]
    )
    c0 = changed.muscle("m4").path.crossing("E").moment_arm.coefficients[3]
    p = pkg.parameters(S1_m=3.5, m4_A=changed.muscle("m4").pcsa, m4_E_c0=c0)
    assert c0 == pytest.approx(-0.05) and changed.muscle("m4").pcsa == pytest.approx(8e-4)
    np.testing.assert_array_equal(p, pkg2.DEFAULT_PARAMETERS)
    c1, c2 = pkg.load("c"), pkg2.load("c")
    args = (st["phi"][:500], st["phid"][:500], st["phidd"][:500], st["s"][:500])
    for name in ("absolute_angles_static_terms", "absolute_angles_reactions"):
        extra = (st["sigma"][:500],) if name.endswith("_reactions") else ()
        a = getattr(c1, name)(*args, *extra, params=p)
        b = getattr(c2, name)(*args, *extra)
        a, b = (a if isinstance(a, tuple) else (a,)), (b if isinstance(b, tuple) else (b,))
        for x, y in zip(a, b, strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-14, atol=1e-12)
    default = c1.absolute_angles_static_terms(*args)
    assert not np.allclose(default[1], c1.absolute_angles_static_terms(*args, params=p)[1])
    # per-frame parameters (Monte Carlo): frame i uses row i of p
    P = np.tile(pkg.DEFAULT_PARAMETERS, (500, 1))
    P[::2] = p
    mixed = c1.absolute_angles_static_terms(*args, params=P)[1]
    np.testing.assert_allclose(
        mixed[::2], c1.absolute_angles_static_terms(*args, params=p)[1][::2]
    )
    np.testing.assert_allclose(mixed[1::2], default[1][1::2])


def test_c_printer_keeps_powers_in_denominators():
    """a/b**2 must print as a/(b*b), not a/b*b (which C reads as (a/b)*b)."""
    from symbio.codegen.printers import KernelCPrinter

    a, b, c = sp.symbols("a b c")
    pr = KernelCPrinter({})
    vals = {"a": 1.7, "b": 0.3, "c": -2.2}
    for e in [a / b**2, a / b**3, a * b**2 / c, (a + b) ** 2 / c, a / (b**2 * c), -a / b**4,
              a / b ** sp.Rational(1, 2), a * b**-2]:
        text = pr.doprint(e)
        got = eval(text.replace("sqrt", "__import__('math').sqrt"), {}, dict(vals))
        assert got == pytest.approx(float(e.subs(vals)), rel=1e-14), (e, text)


def test_kernels_with_point_masses_loads_and_an_off_distal_joint(tmp_path):
    """Every target on a model with point masses (lumped masses divide by m²), loads, a
    fixed support and a joint off its parent's distal end."""
    from tests.formulations.test_consistency import _off_distal

    model = _off_distal()
    _, pkg = compiled(model, tmp_path / "odd", coords=["joint", "natural"],
                      targets=["c", "python"])
    sets = AllSets.of(model)
    rng = np.random.default_rng(3)
    n = 2000
    st = {
        "phi": np.array([random_angles(model, rng) for _ in range(n)]),
        "phid": rng.normal(0, 2, (n, model.dof)),
        "phidd": rng.normal(0, 5, (n, model.dof)),
        "s": np.zeros((n, 6)),
        "sigma": rng.uniform(0, 7.5e5, (n, len(model.muscles))),
    }
    c, npk = pkg.load("c"), pkg.load("numpy")
    for coords in ("joint", "natural"):
        eq = sets.eqs[coords]
        ref = Evaluator(eq, cse=False)
        inp = _inputs(sets, coords, st, rng)
        for k in kernels_for(eq):
            spec = next(f for f in pkg.MANIFEST["functions"] if f["name"] == k.name)
            if k.name.endswith("_constraints"):
                continue
            args = [inp[a["name"]] for a in spec["args"] if a["name"] != "params"]
            refs = [k.references[o.name]() if o.name in k.references else o.matrix
                    for o in k.outputs]
            state = {nm: inp[nm] for nm in ("q", "qd", "qdd", "sigma", "lam")}
            expect = [ref.batch(mat, **state) for mat in refs]
            for kern in (c, npk):
                got = getattr(kern, k.name)(*args)
                got = got if isinstance(got, tuple) else (got,)
                for g, e in zip(got, expect, strict=True):
                    assert _relerr(g, e) < TOL, (kern.backend, k.name)
