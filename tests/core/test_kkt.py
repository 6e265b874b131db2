"""The compiled KKT solves (core/kkt.py) against numpy and against their Python source."""

import numpy as np
import pytest

from drake_qmpc.core import jit
from drake_qmpc.core.kkt import (
    cholesky,
    hot_start_kernel,
    matvec_kernel,
    max_violation_kernel,
    refine_kernel,
    solve_lower,
    solve_upper,
    sparse_rows,
)


def _py(kernel):
    """The plain-Python source of a compiled kernel (the kernel itself without numba)."""
    return kernel.py_func if jit.COMPILED else kernel


def spd(n, seed=0):
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    return M @ M.T + n * np.eye(n)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 6, 9, 30, 61])
def test_cholesky_and_the_triangular_solves_equal_numpy(n):
    A = spd(n, n)
    for chol in (cholesky, _py(cholesky)):
        L = np.zeros((n, n))
        assert chol(A, L)
        np.testing.assert_allclose(L, np.linalg.cholesky(A), rtol=1e-12, atol=1e-12)
    rhs = np.arange(1.0, n + 1.0)
    y = rhs.copy()
    solve_lower(L, y, 0)
    np.testing.assert_allclose(L @ y, rhs, rtol=1e-12)
    solve_upper(L, y)
    np.testing.assert_allclose(A @ y, rhs, rtol=1e-10)
    # A right-hand side that starts with zeros may start late.
    z = np.zeros(n)
    z[n // 2:] = 1.0
    full, late = z.copy(), z.copy()
    solve_lower(L, full, 0)
    solve_lower(L, late, n // 2)
    np.testing.assert_allclose(late, full, rtol=1e-14, atol=1e-14)


def test_cholesky_refuses_what_is_not_positive_definite():
    assert not cholesky(-np.eye(3), np.zeros((3, 3)))
    assert not cholesky(np.array([[1.0, 2.0], [2.0, 1.0]]), np.zeros((2, 2)))
    assert not cholesky(np.full((5, 5), np.nan), np.zeros((5, 5)))


def test_sparse_rows_are_the_rows_of_c():
    rng = np.random.default_rng(1)
    C = rng.normal(size=(7, 5)) * (rng.random((7, 5)) < 0.4)
    C[3] = 0.0  # an empty row
    rows = sparse_rows(C)
    x = rng.normal(size=5)
    np.testing.assert_allclose(matvec_kernel(*rows, x, 7), C @ x, rtol=1e-14, atol=1e-15)
    d = rng.normal(size=7)
    assert max_violation_kernel(*rows, d, x) == pytest.approx(np.max(C @ x - d), rel=1e-14)
    x[np.flatnonzero(C[0])[0]] = np.nan
    assert np.isnan(max_violation_kernel(*rows, d, x))


def box_qp(n=6, seed=2):
    """``min 1/2 x^T H x + g^T x  s.t.  -1 <= x <= 1`` with an optimum on some bounds."""
    rng = np.random.default_rng(seed)
    H = spd(n, seed)
    g = 6.0 * n * rng.normal(size=n)
    C = np.vstack([np.eye(n), -np.eye(n)])
    d = np.ones(2 * n)
    return H, g, C, d


def reference_optimum(H, g, C, d):
    """By enumeration of the active sets (small n): the KKT point."""
    from itertools import product

    n = len(g)
    for signs in product((-1, 0, 1), repeat=n):
        active = [i if s > 0 else n + i for i, s in enumerate(signs) if s]
        CA, dA = C[active], d[active]
        K = np.block([[H, CA.T], [CA, np.zeros((len(active), len(active)))]])
        sol = np.linalg.solve(K, np.concatenate([-g, dA]))
        x, lam = sol[:n], sol[n:]
        if np.all(C @ x <= d + 1e-9) and np.all(lam >= -1e-9):
            return x
    raise AssertionError("no KKT point")


def test_refinement_finds_the_optimum_compiled_and_in_python():
    H, g, C, d = box_qp()
    truth = reference_optimum(H, g, C, d)
    assert np.sum(np.abs(truth) > 1 - 1e-9) >= 2  # some bounds are active
    rows = sparse_rows(C)
    for kernel in (refine_kernel, _py(refine_kernel)):
        x, ok = kernel(H, g, *rows, d, np.zeros(len(d), bool), 50, 1e-7, 1e-9)
        assert ok
        np.testing.assert_allclose(x, truth, rtol=1e-9, atol=1e-9)
    # Too few passes from an empty guess: no answer rather than a wrong one.
    x, ok = refine_kernel(H, g, *rows, d, np.zeros(len(d), bool), 0, 1e-7, 1e-9)
    assert not ok and x.size == 0


def test_hot_start_takes_the_guess_tight_rows():
    H, g, C, d = box_qp()
    truth = reference_optimum(H, g, C, d)
    rows = sparse_rows(C)
    # From the optimum itself no correction is needed: zero passes suffice.
    x, ok = hot_start_kernel(H, g, *rows, d, truth, 1e-6, 0, 1e-7, 1e-9)
    assert ok
    np.testing.assert_allclose(x, truth, rtol=1e-9, atol=1e-9)
    x_py, ok_py = _py(hot_start_kernel)(H, g, *rows, d, truth, 1e-6, 0, 1e-7, 1e-9)
    assert ok_py
    np.testing.assert_allclose(x_py, x, rtol=1e-12, atol=1e-12)
    # A zero guess has no tight row it can vouch for: with no pass left, no answer.
    assert not hot_start_kernel(H, g, *rows, d, np.zeros(len(g)), 1e-6, 0, 1e-7, 1e-9)[1]
