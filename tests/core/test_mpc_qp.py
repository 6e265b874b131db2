"""The MPC's QP (core/mpc_qp.py): its assembly against the dense formulas of (30), the
CoM's state and reference from the base's."""

import numpy as np

from drake_qmpc.core.friction import friction_pyramid
from drake_qmpc.core.mpc_qp import (
    MpcReference,
    assemble_qp,
    com_reference,
    com_state,
    constraint_rows,
    stance_columns,
)
from drake_qmpc.core.so3 import exp_so3, rpy_to_rotation


def test_stance_columns_pick_the_stance_feet_forces_step_by_step():
    schedule = np.array([[1, 0], [0, 1], [1, 1], [0, 0]], bool)  # (n_feet, K)
    # f is k outer, foot inner, axis innermost: step 0 feet 0, 2; step 1 feet 1, 2.
    np.testing.assert_array_equal(stance_columns(schedule),
                                  [0, 1, 2, 6, 7, 8, 15, 16, 17, 18, 19, 20])


def test_assembly_is_the_dense_qp_on_the_stance_columns():
    """H = 2 (A_s^T W A_s + W_f), g = 2 A_s^T W (b - x_ref), and (5) once per stance foot."""
    rng = np.random.default_rng(3)
    K, n_feet = 3, 4
    schedule = rng.random((n_feet, K)) < 0.6
    columns = stance_columns(schedule)
    n = len(columns) // 3
    A = rng.normal(size=(12 * K, 3 * n_feet * K))
    b, x_ref = rng.normal(size=12 * K), rng.normal(size=12 * K)
    w, w_f = rng.random(12 * K) + 0.1, np.tile([1e-4, 2e-4, 3e-4], n)
    N, bf = friction_pyramid(0.5, (0.0, 0.0, 1.0), 1.0, 160.0)
    C, d = constraint_rows(N, bf, n)
    qp = assemble_qp(A[:, columns], b, x_ref, w, w_f, C, d, columns)
    As = A[:, columns]
    np.testing.assert_allclose(qp.H, 2 * (As.T @ np.diag(w) @ As + np.diag(w_f)), rtol=1e-12)
    np.testing.assert_array_equal(qp.H, qp.H.T)
    np.testing.assert_allclose(qp.g, 2 * As.T @ np.diag(w) @ (b - x_ref), rtol=1e-12)
    f = rng.normal(size=(n, 3))
    np.testing.assert_allclose(C @ f.reshape(-1) - d, np.concatenate([N.T @ fi - bf for fi in f]))
    assert qp.columns is columns and C.shape == (6 * n, 3 * n)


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
