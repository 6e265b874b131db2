"""Compiled KKT solves of the MPC's QP: Cholesky, triangular solves, the active-set steps.

``min 1/2 x^T H x + g^T x  s.t.  C x <= d`` with H symmetric positive definite and C given
by its rows (:func:`sparse_rows`: each row of the MPC's friction pyramid touches the three
forces of one foot). :func:`refine_kernel` is the equality-constrained solve on a guessed
active set and its corrections (``qp_backends.refine_on_active_set`` documents the method);
:func:`hot_start_kernel` guesses that set from the previous plan first.

Plain loops, compiled by :func:`drake_qmpc.core.jit.njit` with ``fastmath={"reassoc",
"contract"}`` so that LLVM vectorizes the dot products of the factorization (at n = 120,
the standing QP of K = 10, about three times faster than in IEEE order, and LAPACK's
speed there).
No BLAS or LAPACK call: a multi-threaded BLAS costs more than the work on matrices this
small, and far more on a busy machine (one update took 50 ms instead of 0.5 ms).
"""

from __future__ import annotations

import math

import numpy as np

from drake_qmpc.core.jit import njit

# Reassociation and fused multiply-adds: the dot products vectorize (module docstring).
_REASSOC = {"reassoc", "contract"}


def sparse_rows(C: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nonzeros of ``C`` row by row (compressed sparse rows).

    Returns:
        indptr: (m + 1,) int64, row i's entries are ``indptr[i]:indptr[i + 1]``.
        indices: (nnz,) int64 column of each entry.
        values: (nnz,) float64 its value.
    """
    C = np.asarray(C, dtype=float)
    rows, cols = np.nonzero(C)
    indptr = np.zeros(C.shape[0] + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=C.shape[0]), out=indptr[1:])
    return indptr, cols.astype(np.int64), np.ascontiguousarray(C[rows, cols])


def cholesky(A, L):
    """The lower Cholesky factor of the symmetric ``A`` (n, n) into ``L`` (its lower
    triangle; the upper one is left as it was), row by row (Cholesky-Banachiewicz), four
    entries of a row at a time (their dot products share the loads of row i).

    Returns:
        False if a pivot is not positive (``A`` is not positive definite, or NaN).
    """
    n = A.shape[0]
    for i in range(n):
        j0 = 0
        while j0 <= i:
            j1 = min(j0 + 4, i + 1)
            s0 = s1 = s2 = s3 = 0.0
            if j1 - j0 == 4:
                for k in range(j0):
                    lik = L[i, k]
                    s0 += lik * L[j0, k]
                    s1 += lik * L[j0 + 1, k]
                    s2 += lik * L[j0 + 2, k]
                    s3 += lik * L[j0 + 3, k]
            else:
                for k in range(j0):
                    lik = L[i, k]
                    s0 += lik * L[j0, k]
                    if j0 + 1 < j1:
                        s1 += lik * L[j0 + 1, k]
                    if j0 + 2 < j1:
                        s2 += lik * L[j0 + 2, k]
            for j in range(j0, j1):
                s = s0 if j == j0 else (s1 if j == j0 + 1 else (s2 if j == j0 + 2 else s3))
                for k in range(j0, j):
                    s += L[i, k] * L[j, k]
                s = A[i, j] - s
                if i == j:
                    if not s > 0.0:
                        return False
                    L[i, i] = math.sqrt(s)
                else:
                    L[i, j] = s / L[j, j]
            j0 = j1
    return True


def solve_lower(L, y, start):
    """``y <- L^-1 y`` in place, for a ``y`` whose entries before ``start`` are zero."""
    n = L.shape[0]
    for i in range(start, n):
        s = 0.0
        for k in range(start, i):
            s += L[i, k] * y[k]
        y[i] = (y[i] - s) / L[i, i]


def solve_upper(L, y):
    """``y <- L^-T y`` in place (``L`` lower triangular)."""
    for i in range(L.shape[0] - 1, -1, -1):
        yi = y[i] / L[i, i]
        y[i] = yi
        for k in range(i):
            y[k] -= L[i, k] * yi


def row_dot(indptr, indices, values, i, x):
    """``C[i] @ x`` of a row of :func:`sparse_rows`."""
    s = 0.0
    for p in range(indptr[i], indptr[i + 1]):
        s += values[p] * x[indices[p]]
    return s


def matvec_kernel(indptr, indices, values, x, m):
    """``C x`` (m,) of the rows of :func:`sparse_rows`."""
    out = np.empty(m)
    for i in range(m):
        out[i] = row_dot(indptr, indices, values, i, x)
    return out


def max_violation_kernel(indptr, indices, values, d, x):
    """``max(C x - d)`` (NaN if any entry is NaN; -inf without rows)."""
    worst = -math.inf
    for i in range(d.shape[0]):
        e = row_dot(indptr, indices, values, i, x) - d[i]
        if math.isnan(e):
            return math.nan
        worst = max(worst, e)
    return worst


def refine_kernel(H, g, indptr, indices, values, d, active, max_passes, feas_tol, dual_tol):
    """The KKT point of the QP on the active set ``active`` (m,) bool (changed in place),
    corrected one row in, one row out per pass: ``refine_on_active_set``'s steps.

    Returns:
        (x, ok): the solution (n,) and True, or an empty array and False if H is not
        positive definite, the active rows are dependent, or no pass met the KKT
        conditions.
    """
    n, m = g.shape[0], d.shape[0]
    fail = np.empty(0)
    L = np.zeros((n, n))
    if not cholesky(H, L):
        return fail, False
    x_free = -g.copy()
    solve_lower(L, x_free, 0)
    solve_upper(L, x_free)
    tol = np.empty(m)
    for i in range(m):
        tol[i] = feas_tol * max(1.0, abs(d[i]))
    x = np.empty(n)
    for _ in range(max_passes + 1):
        idx = np.flatnonzero(active)
        na = idx.shape[0]
        lam = np.zeros(na)
        x[:] = x_free
        if na > 0:
            # Y = L^-1 C_A^T (a row per active row), S = Y Y^T = C_A H^-1 C_A^T.
            Y = np.zeros((na, n))
            first = np.empty(na, dtype=np.int64)
            for a in range(na):
                r = idx[a]
                start = n
                for p in range(indptr[r], indptr[r + 1]):
                    Y[a, indices[p]] = values[p]
                    start = min(start, indices[p])
                first[a] = min(start, n)
                solve_lower(L, Y[a], first[a])
            S = np.empty((na, na))
            for a in range(na):
                for b in range(a + 1):
                    s = 0.0
                    for k in range(max(first[a], first[b]), n):
                        s += Y[a, k] * Y[b, k]
                    S[a, b] = s
                    S[b, a] = s
            for a in range(na):
                lam[a] = row_dot(indptr, indices, values, idx[a], x_free) - d[idx[a]]
            LS = np.zeros((na, na))
            if not cholesky(S, LS):  # dependent active rows
                return fail, False
            solve_lower(LS, lam, 0)
            solve_upper(LS, lam)
            # dx = H^-1 C_A^T lam = L^-T Y^T lam.
            dx = np.zeros(n)
            for a in range(na):
                la = lam[a]
                for k in range(first[a], n):
                    dx[k] += la * Y[a, k]
            solve_upper(L, dx)
            for k in range(n):
                x[k] = x_free[k] - dx[k]
        worst, worst_excess = 0, -math.inf
        for i in range(m):
            e = row_dot(indptr, indices, values, i, x) - d[i] - tol[i]
            if e > worst_excess:
                worst, worst_excess = i, e
        primal_ok = not worst_excess > 0.0
        low, low_lam = 0, math.inf
        for a in range(na):
            if lam[a] < low_lam:
                low, low_lam = a, lam[a]
        dual_ok = not (na > 0 and low_lam < -dual_tol)
        if primal_ok and dual_ok:
            for k in range(n):
                if not math.isfinite(x[k]):
                    return fail, False
            return x, True
        if not dual_ok:
            active[idx[low]] = False
        if not primal_ok:
            active[worst] = True
    return fail, False


def hot_start_kernel(H, g, indptr, indices, values, d, guess, tight_tol, max_passes,
                     feas_tol, dual_tol):
    """:func:`refine_kernel` from the rows the warm start ``guess`` (n,) holds at their
    bound (within ``tight_tol`` relative to ``max(1, |d|)``), leaving out the rows of the
    forces it has no value for (zero: a foot that was not in stance at that step).

    Returns:
        (x, ok) as :func:`refine_kernel`.
    """
    m = d.shape[0]
    active = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        s, size = 0.0, 0.0
        for p in range(indptr[i], indptr[i + 1]):
            s += values[p] * guess[indices[p]]
            size += abs(values[p]) * abs(guess[indices[p]])
        active[i] = s - d[i] >= -tight_tol * max(1.0, abs(d[i])) and size > 0.0
    return refine_kernel(H, g, indptr, indices, values, d, active, max_passes, feas_tol,
                         dual_tol)


cholesky = njit(cholesky, fastmath=_REASSOC)
solve_lower = njit(solve_lower, fastmath=_REASSOC)
solve_upper = njit(solve_upper, fastmath=_REASSOC)
row_dot = njit(row_dot, fastmath=_REASSOC)
matvec_kernel = njit(matvec_kernel, fastmath=_REASSOC)
max_violation_kernel = njit(max_violation_kernel, fastmath=_REASSOC)
refine_kernel = njit(refine_kernel, fastmath=_REASSOC)
hot_start_kernel = njit(hot_start_kernel, fastmath=_REASSOC)
