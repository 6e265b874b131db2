"""The MPC's QP (core/mpc_qp.py): its assembly against the dense formulas of (30), the
CoM's state and reference from the base's."""

import numpy as np
import pytest

from drake_qmpc.core import jit
from drake_qmpc.core.centroidal import condensed_matrix, prediction_factors
from drake_qmpc.core.friction import friction_pyramid
from drake_qmpc.core.mpc_qp import (
    MpcReference,
    assemble_qp,
    com_reference,
    com_shift_kernel,
    com_state,
    constraint_rows,
    qp_kernel,
    reference_kernel,
    stance_columns,
)
from drake_qmpc.core.so3 import exp_so3, log_so3, rpy_to_rotation


def test_stance_columns_pick_the_stance_feet_forces_step_by_step():
    schedule = np.array([[1, 0], [0, 1], [1, 1], [0, 0]], bool)  # (n_feet, K)
    # f is k outer, foot inner, axis innermost: step 0 feet 0, 2; step 1 feet 1, 2.
    np.testing.assert_array_equal(stance_columns(schedule),
                                  [0, 1, 2, 6, 7, 8, 15, 16, 17, 18, 19, 20])


@pytest.mark.parametrize("variant", ["proposed", "convex", "mit"])
def test_assembly_is_the_dense_qp_on_the_stance_columns(variant):
    """H = 2 (A_s^T W A_s + W_f), g = 2 A_s^T W (b - x_ref), and (5) once per stance foot."""
    rng = np.random.default_rng(3)
    K, n_feet = 4, 4
    schedule = rng.random((n_feet, K)) < 0.6
    schedule[:, 1] = False  # a step without stance feet
    columns = stance_columns(schedule)
    n = len(columns) // 3
    p0 = np.array([0.02, -0.01, 0.3])
    feet_k = np.array([[0.19, 0.15, 0], [0.19, -0.15, 0], [-0.19, 0.15, 0], [-0.19, -0.15, 0]]
                      ) + rng.normal(scale=0.03, size=(K, n_feet, 3))
    R, b = prediction_factors(12.4, np.diag([0.067, 0.272, 0.324]), p0, rng.normal(size=3),
                              rpy_to_rotation(0.2 * rng.normal(size=3)), rng.normal(size=3),
                              0.05, K, variant, np.array([0.0, 0.0, -9.81]))
    A = condensed_matrix(R, feet_k - p0)
    x_ref = rng.normal(size=12 * K)
    w, w_f = rng.random(12) + 0.1, np.array([1e-4, 2e-4, 3e-4])
    N, bf = friction_pyramid(0.5, (0.0, 0.0, 1.0), 1.0, 160.0)
    C, d = constraint_rows(N, bf, n)
    qp = assemble_qp(R, b, feet_k, p0, schedule, x_ref, w, w_f, C, d, columns)
    As, W = A[:, columns], np.diag(np.tile(w, K))
    np.testing.assert_allclose(qp.H, 2 * (As.T @ W @ As + np.diag(np.tile(w_f, n))),
                               rtol=1e-12, atol=1e-12 * np.abs(qp.H).max())
    np.testing.assert_array_equal(qp.H, qp.H.T)
    np.testing.assert_allclose(qp.g, 2 * As.T @ W @ (b - x_ref), rtol=1e-12,
                               atol=1e-12 * np.abs(qp.g).max())
    f = rng.normal(size=(n, 3))
    np.testing.assert_allclose(C @ f.reshape(-1) - d, np.concatenate([N.T @ fi - bf for fi in f]))
    assert qp.columns is columns and C.shape == (6 * n, 3 * n)
    # ... and a stance foot moved is seen (the test can fail).
    moved = feet_k.copy()
    i, j = np.argwhere(schedule)[-1]
    moved[j, i, 0] += 0.05
    assert not np.allclose(assemble_qp(R, b, moved, p0, schedule, x_ref, w, w_f, C, d,
                                       columns).H, qp.H)


def test_the_compiled_kernels_equal_their_python_source():
    rng = np.random.default_rng(5)
    K, n_feet = 5, 4
    schedule = rng.random((n_feet, K)) < 0.7
    p0 = np.array([0.0, 0.0, 0.3])
    feet_k = rng.normal(scale=0.2, size=(K, n_feet, 3))
    R, b = prediction_factors(12.4, np.diag([0.067, 0.272, 0.324]), p0, rng.normal(size=3),
                              rpy_to_rotation([0.1, 0.2, 0.3]), rng.normal(size=3), 0.05, K,
                              "proposed", np.array([0.0, 0.0, -9.81]))
    args = (R, b, feet_k, p0, schedule, rng.normal(size=12 * K), rng.random(12) + 0.1,
            np.array([1e-4, 1e-4, 2e-4]))
    for got, want in zip(qp_kernel(*args), _py(qp_kernel)(*args)):
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13 * np.abs(want).max())
    ref = (rng.normal(size=(K, 3)), rng.normal(size=(K, 3)),
           np.array([exp_so3(rng.normal(size=3)) for _ in range(K)]), rng.normal(size=(K, 3)),
           rpy_to_rotation([0.3, -0.2, 2.0]))
    (x, ok), (x_py, ok_py) = reference_kernel(*ref), _py(reference_kernel)(*ref)
    assert ok and ok_py
    np.testing.assert_allclose(x, x_py, rtol=1e-14, atol=1e-14)
    shift = (ref[0], ref[1], ref[2], ref[3], np.array([0.01, -0.02, -0.05]))
    for got, want in zip(com_shift_kernel(*shift), _py(com_shift_kernel)(*shift)):
        np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)


def _py(kernel):
    """The plain-Python source of a compiled kernel (the kernel itself without numba)."""
    return kernel.py_func if jit.COMPILED else kernel


def test_reference_is_the_log_of_the_relative_rotation_and_flags_nonfinite_input():
    rng = np.random.default_rng(6)
    K = 3
    Rs = np.array([exp_so3(rng.normal(size=3)) for _ in range(K)])
    R0 = exp_so3(rng.normal(size=3))
    p, v, w = rng.normal(size=(K, 3)), rng.normal(size=(K, 3)), rng.normal(size=(K, 3))
    x, ok = reference_kernel(p, v, Rs, w, R0)
    assert ok
    X = x.reshape(K, 4, 3)
    np.testing.assert_array_equal(X[:, 0], p)
    np.testing.assert_array_equal(X[:, 1], v)
    np.testing.assert_array_equal(X[:, 3], w)
    np.testing.assert_allclose(X[:, 2], log_so3(Rs @ R0.T), rtol=1e-12, atol=1e-12)
    v[1, 2] = np.nan
    assert not reference_kernel(p, v, Rs, w, R0)[1]


def test_com_state_and_reference_of_a_point_fixed_in_the_base():
    R = rpy_to_rotation([0.2, -0.1, 0.7])
    c_B = np.array([0.01, -0.02, -0.05])
    w = np.array([0.3, -0.2, 0.5])
    p, v = com_state([1.0, 2.0, 0.3], [0.1, 0.0, 0.0], R, w, c_B)
    np.testing.assert_allclose(p, [1.0, 2.0, 0.3] + R @ c_B)
    # The velocity is the derivative of p_WB + R c_B along R' = hat(w) R.
    h = 1e-7
    p_h, _ = com_state(np.array([1.0, 2.0, 0.3]) + h * np.array([0.1, 0.0, 0.0]), [0, 0, 0],
                       exp_so3(h * w) @ R, w, c_B)
    np.testing.assert_allclose(v, (p_h - p) / h, atol=1e-6)
    K = 4
    ref = MpcReference(p=np.tile([0.0, 0.0, 0.3], (K, 1)), v=np.zeros((K, 3)),
                       R=np.tile(R, (K, 1, 1)), w=np.tile(w, (K, 1)))
    shifted = com_reference(ref, c_B)
    for k in range(K):
        pk, vk = com_state(ref.p[k], ref.v[k], ref.R[k], ref.w[k], c_B)
        np.testing.assert_allclose(shifted.p[k], pk)
        np.testing.assert_allclose(shifted.v[k], vk)
    assert shifted.R is ref.R and shifted.w is ref.w
