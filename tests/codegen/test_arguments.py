"""Kernel arguments are checked, the same way in the C and the NumPy kernels (issue 11).

Output buffers given with ``out=`` are checked for shape, dtype float64, C-contiguity,
alignment, writability and overlap (before: SIGSEGV, heap corruption or silently wrong
values in C); a one-frame argument beside batched ones applies to every frame in both
targets (before: NumPy returned frame 0 only); a parameter vector of the wrong length is
a ValueError naming ``params`` and the length (before: IndexError in NumPy); complex input
is refused (before: silently dropped to its real part in both).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from symbio.model import load_model
from tests.codegen._packages import compiled

ROOT = Path(__file__).resolve().parents[2]

MASS = "absolute_angles_mass_matrix"
STATIC = "absolute_angles_static_terms"


@pytest.fixture(scope="module")
def targets(tmp_path_factory):
    """The C and NumPy kernels of the upper limb (absolute angles)."""
    out = tmp_path_factory.mktemp("args") / "ul"
    _, pkg = compiled(load_model("upper_limb"), out, coords=["joint"], targets=["c", "python"])
    kernels = {"c": pkg.load("c"), "numpy": pkg.load("numpy")}
    assert kernels["c"].backend == "c"
    return pkg, kernels


BACKENDS = ["c", "numpy"]
RNG = np.random.default_rng(3)
Q = RNG.uniform(0.1, 1.4, (5, 2))
QD, QDD, S = RNG.normal(size=(5, 2)), RNG.normal(size=(5, 2)), RNG.normal(size=(5, 6))


def _error(fn, *args, **kw) -> BaseException:
    with pytest.raises((TypeError, ValueError)) as err:
        fn(*args, **kw)
    return err.value


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_good_out_buffer_is_filled_and_returned(targets, backend):
    _, k = targets
    ref = k["c"].absolute_angles_mass_matrix(Q)
    out = np.full((5, 2, 2), np.nan)
    got = getattr(k[backend], MASS)(Q, out=[out])
    assert got is out
    np.testing.assert_allclose(out, ref, rtol=1e-13, atol=1e-14)
    tau, B = np.empty((5, 2, 1)), np.empty((5, 2, 8))
    r = getattr(k[backend], STATIC)(Q, QD, QDD, S, out=(tau, B))
    assert r[0] is tau and r[1] is B
    np.testing.assert_allclose(B, k["c"].absolute_angles_static_terms(Q, QD, QDD, S)[1],
                               rtol=1e-13, atol=1e-14)
    one = np.empty((2, 2))  # one frame: the output's shape alone
    assert getattr(k[backend], MASS)(Q[0], out=one) is one
    np.testing.assert_allclose(one, ref[0], rtol=1e-13, atol=1e-14)


def _buffers():
    read_only = np.empty((5, 2, 2))
    read_only.flags.writeable = False
    big = np.empty((5, 2, 4))
    misaligned = np.frombuffer(bytearray(5 * 2 * 2 * 8 + 1), dtype=np.uint8)[1:].view(np.float64)
    return {
        "too small": (np.empty((4, 2, 2)), ValueError, "expected shape (5, 2, 2)"),
        "too big": (np.empty((6, 2, 2)), ValueError, "expected shape (5, 2, 2)"),
        "flat": (np.empty(20), ValueError, "expected shape"),
        "float32": (np.empty((5, 2, 2), np.float32), TypeError, "float64"),
        "int": (np.empty((5, 2, 2), np.int64), TypeError, "float64"),
        "big-endian": (np.empty((5, 2, 2), ">f8"), TypeError, "float64"),
        "complex": (np.empty((5, 2, 2), complex), TypeError, "float64"),
        "read-only": (read_only, ValueError, "read-only"),
        "non-contiguous": (big[:, :, ::2], ValueError, "C-contiguous"),
        "transposed": (np.empty((2, 2, 5)).T, ValueError, "C-contiguous"),
        "misaligned": (misaligned.reshape(5, 2, 2), ValueError, "C-contiguous"),
        "a list": ([[[0.0] * 2] * 2] * 5, TypeError, "numpy array"),
    }


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", list(_buffers()))
def test_a_bad_out_buffer_is_refused_with_a_clear_error(targets, backend, case):
    _, k = targets
    buf, kind, phrase = _buffers()[case]
    before = np.array(buf, copy=True) if isinstance(buf, np.ndarray) else None
    err = _error(getattr(k[backend], MASS), Q, out=[buf])
    assert type(err) is kind and phrase in str(err) and "out M" in str(err), str(err)
    if before is not None:  # untouched
        np.testing.assert_array_equal(np.asarray(buf), before)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_wrong_number_of_out_buffers_or_overlapping_ones_are_refused(targets, backend):
    _, k = targets
    fn = getattr(k[backend], STATIC)
    err = _error(fn, Q, QD, QDD, S, out=[np.empty((5, 2, 1))])
    assert isinstance(err, TypeError) and "expected 2 arrays (tau, B)" in str(err)
    err = _error(fn, Q, QD, QDD, S, out=5)
    assert isinstance(err, TypeError)
    flat = np.empty(5 * 2 * 1 + 5 * 2 * 8)
    tau, B = flat[:10].reshape(5, 2, 1), flat[5:85].reshape(5, 2, 8)  # overlapping
    err = _error(fn, Q, QD, QDD, S, out=[tau, B])
    assert isinstance(err, ValueError) and "out tau shares memory with B" in str(err)


@pytest.mark.parametrize("backend", BACKENDS)
def test_out_sharing_memory_with_an_input_is_refused(targets, backend):
    _, k = targets
    block = np.empty(4)
    block[:2] = Q[0]
    err = _error(getattr(k[backend], MASS), block[:2], out=block.reshape(2, 2))
    assert isinstance(err, ValueError) and "shares memory with q" in str(err)


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_frame_arguments_apply_to_every_frame_like_c(targets, backend):
    """A 1-D first argument with batched others: every frame, as in C (NumPy returned
    frame 0 only)."""
    _, k = targets
    fn = getattr(k[backend], STATIC)
    tau, B = fn(Q[0], QD, QDD, S)
    assert tau.shape == (5, 2, 1) and B.shape == (5, 2, 8)
    for i in range(5):
        t_i, B_i = k["c"].absolute_angles_static_terms(Q[0], QD[i], QDD[i], S[i])
        np.testing.assert_allclose(tau[i], t_i, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(B[i], B_i, rtol=1e-12, atol=1e-12)
    t1, _ = fn(Q[0], QD[0], QDD[0], S[0])
    assert t1.shape == (2, 1)
    pkg, _ = targets
    P = np.tile(pkg.DEFAULT_PARAMETERS, (5, 1))
    assert fn(Q[0], QD[0], QDD[0], S[0], params=P)[0].shape == (5, 2, 1)
    assert getattr(k[backend], MASS)(Q[:1]).shape == (1, 2, 2)  # (1, k): a frame axis
    assert getattr(k[backend], MASS)(np.empty((0, 2))).shape == (0, 2, 2)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("length", [0, 3, 86, 88])
def test_a_parameter_vector_of_the_wrong_length_names_params(targets, backend, length):
    pkg, k = targets
    n = len(pkg.DEFAULT_PARAMETERS)
    assert n == 87
    err = _error(getattr(k[backend], MASS), Q, params=np.ones(length))
    assert isinstance(err, ValueError), repr(err)
    assert "params" in str(err) and f"expected {n} parameters" in str(err)
    err = _error(getattr(k[backend], MASS), Q, params=np.ones((5, length)))
    assert isinstance(err, ValueError) and "params" in str(err)


@pytest.mark.parametrize("backend", BACKENDS)
def test_argument_shapes_are_checked_alike(targets, backend):
    _, k = targets
    fn = getattr(k[backend], STATIC)
    messages = []
    for args in (
        (Q[:, :1], QD, QDD, S),
        (Q, QD, QDD, S[:, :5]),
        (Q[None], QD, QDD, S),
        (Q, QD[:3], QDD, S),
        (1.0, QD, QDD, S),
    ):
        err = _error(fn, *args)
        assert isinstance(err, ValueError), repr(err)
        messages.append(str(err))
    assert "q: expected 2 columns" in messages[0] and "s: expected 6 columns" in messages[1]
    assert "different numbers of frames (q 5, qd 3" in messages[3]
    with pytest.raises(TypeError):
        fn(Q, QD, QDD)


def test_both_targets_give_the_same_messages(targets):
    _, k = targets
    for args, kw in (
        ((Q[:, :1],), {}),
        ((Q,), {"params": np.ones(3)}),
        ((Q + 1j,), {}),
        ((Q,), {"out": [np.empty((5, 2, 2), np.float32)]}),
        ((Q,), {"out": [np.empty((4, 2, 2))]}),
    ):
        c = _error(getattr(k["c"], MASS), *args, **kw)
        n = _error(getattr(k["numpy"], MASS), *args, **kw)
        assert type(c) is type(n) and str(c) == str(n)


@pytest.mark.parametrize("backend", BACKENDS)
def test_complex_input_is_refused(targets, backend):
    pkg, k = targets
    fn = getattr(k[backend], MASS)
    for kw in ({}, {"params": pkg.DEFAULT_PARAMETERS + 0j}):
        q = Q + 1e-3j if not kw else Q
        err = _error(fn, q, **kw)
        assert isinstance(err, TypeError) and "complex" in str(err)
    err = _error(fn, Q.astype(complex))  # zero imaginary parts too: the type is refused
    assert "complex" in str(err)
    err = _error(fn, np.array([["a", "b"]]))
    assert isinstance(err, TypeError) and "real numbers" in str(err)
    np.testing.assert_allclose(fn(Q.astype(np.float32)), fn(Q.astype(np.float32).astype(float)))
    np.testing.assert_allclose(fn([[0.1, 0.2]]), fn(np.array([[0.1, 0.2]])))


def test_casadi_kernels_called_by_keyword_need_every_argument():
    """CasADi fills a missing keyword argument with zeros: params = 0 would zero every
    model constant (τ = 0). The emitted functions refuse the call instead."""
    import casadi as ca

    from symbio.kernels import import_package

    pkg = import_package(ROOT / "generated" / "upper_limb", fresh=True)
    f = pkg.load("casadi")["absolute_angles_inverse_dynamics"]
    assert isinstance(f, ca.Function)
    q, z = [0.3, 1.2], [0.0, 0.0]
    params = pkg.DEFAULT_PARAMETERS
    with pytest.raises(TypeError, match="missing argument.*params"):
        f(q=q, qd=z, qdd=z, s=[0.0] * 6)
    whole = f(q=q, qd=z, qdd=z, s=[0.0] * 6, params=params)["tau"]
    positional = f(q, z, z, [0.0] * 6, params)
    np.testing.assert_array_equal(np.array(whole), np.array(positional))
    assert float(np.abs(np.array(whole)).max()) > 1.0  # gravity: not the zero of params = 0
