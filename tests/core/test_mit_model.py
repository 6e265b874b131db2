"""The ``mit`` variant against independent computations of MIT Cheetah-Software's model.

The reference here is built from scratch as MIT's SolverMPC.cpp does (13 states [rpy, p,
omega, v, g_z], per-foot input columns, ``scipy.linalg.expm`` of the (25, 25) augmented
matrix, condensed by repeated products), or by integrating the continuous model with an
ODE solver, never from drake_qmpc.core.mit_model.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from drake_qmpc.core.centroidal import prediction_matrices, unpack_states
from drake_qmpc.core.mit_model import continuous_model, discretize, rpy_of
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import MpcReference, mit_rpy_reference
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.core.so3 import rotation_to_rpy, rpy_to_rotation

# Our layout [p, v, Theta, omega] from MIT's 13-state [rpy, p, omega, v, g].
MIT_TO_OURS = [3, 4, 5, 9, 10, 11, 0, 1, 2, 6, 7, 8]


def skew(r):
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def mit_ct(mass, I_body, yaw, r_feet):
    """MIT's ct_ss_mats: (13, 13) A and (13, 3n) B, r_feet relative to the CoM."""
    c, s = math.cos(yaw), math.sin(yaw)
    Ryaw = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    I_world = Ryaw @ I_body @ Ryaw.T
    A = np.zeros((13, 13))
    A[0:3, 6:9] = Ryaw.T
    A[3:6, 9:12] = np.eye(3)
    A[11, 12] = 1.0
    n = len(r_feet)
    B = np.zeros((13, 3 * n))
    for i, r in enumerate(r_feet):
        B[6:9, 3 * i:3 * i + 3] = np.linalg.solve(I_world, skew(r))
        B[9:12, 3 * i:3 * i + 3] = np.eye(3) / mass
    return A, B


def mit_condensed(mass, I_body, R0, p0, v0, w0, feet_k, dt, K, gz=-9.81):
    """MIT's c2qp with scipy's expm, one B per step (feet_k: (K, n, 3) world points)."""
    rpy = rotation_to_rpy(R0)
    x0 = np.concatenate([rpy, p0, w0, v0, [gz]])
    n = feet_k.shape[1]
    Ad, Bd = [], []
    for k in range(K):
        A, B = mit_ct(mass, I_body, rpy[2], feet_k[k] - p0)
        M = np.zeros((13 + 3 * n, 13 + 3 * n))
        M[:13, :13], M[:13, 13:] = A, B
        E = expm(dt * M)
        Ad.append(E[:13, :13])
        Bd.append(E[:13, 13:])
    Adt = Ad[0]  # A does not depend on the feet
    Aqp = np.zeros((13 * K, 13))
    Bqp = np.zeros((13 * K, 3 * n * K))
    for r in range(K):
        Aqp[13 * r:13 * r + 13] = np.linalg.matrix_power(Adt, r + 1)
        for c in range(r + 1):
            Bqp[13 * r:13 * r + 13, 3 * n * c:3 * n * (c + 1)] = \
                np.linalg.matrix_power(Adt, r - c) @ Bd[c]
    rows = (np.arange(K)[:, None] * 13 + np.array(MIT_TO_OURS)[None]).reshape(-1)
    return Bqp[rows], (Aqp @ x0)[rows]


STATE = dict(p0=np.array([0.05, -0.02, 0.31]), v0=np.array([0.3, -0.1, 0.05]),
             w0=np.array([0.4, -0.3, 0.8]))


@pytest.mark.parametrize("rpy", [[0.0, 0.0, 0.0], [0.2, -0.15, 2.9], [-0.3, 0.25, -1.2]])
def test_prediction_matches_scipy_expm_of_mits_model(robot, rpy):
    K, dt = 10, 0.05
    R0 = rpy_to_rotation(rpy)
    feet = robot["feet"] + np.array([0.0, 0.0, 0.0])
    A, b = prediction_matrices(robot["mass"], robot["inertia"], STATE["p0"], STATE["v0"], R0,
                               STATE["w0"], feet, dt, K, "mit")
    A_ref, b_ref = mit_condensed(robot["mass"], robot["inertia"], R0, STATE["p0"],
                                 STATE["v0"], STATE["w0"], np.broadcast_to(feet, (K, 4, 3)),
                                 dt, K)
    np.testing.assert_allclose(A, A_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-9)
    # Theta_1 starts from the rpy of R0.
    X = unpack_states(b, K)
    assert np.linalg.norm(X["dtheta"][0] - np.asarray(rpy)) < 0.1


def test_per_step_feet_match_one_input_matrix_per_step(robot):
    rng = np.random.default_rng(7)
    K, dt = 6, 0.04
    feet_k = robot["feet"][None] + rng.normal(scale=0.05, size=(K, 4, 3))
    R0 = rpy_to_rotation([0.1, 0.05, 0.4])
    A, b = prediction_matrices(robot["mass"], robot["inertia"], STATE["p0"], STATE["v0"], R0,
                               STATE["w0"], feet_k, dt, K, "mit")
    A_ref, b_ref = mit_condensed(robot["mass"], robot["inertia"], R0, STATE["p0"],
                                 STATE["v0"], STATE["w0"], feet_k, dt, K)
    np.testing.assert_allclose(A, A_ref, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b, b_ref, rtol=0, atol=1e-9)


def test_ode_rollout_of_the_continuous_model_with_any_gravity(robot):
    """Piecewise-constant forces through MIT's continuous model (gravity a 3-vector state),
    integrated by an ODE solver, equal the prediction; gravity= is honoured."""
    rng = np.random.default_rng(2)
    K, dt, m = 5, 0.05, robot["mass"]
    g = np.array([0.8, -0.5, -9.6])
    R0 = rpy_to_rotation([0.15, -0.1, 0.9])
    p0, v0, w0 = STATE["p0"], STATE["v0"], STATE["w0"]
    f = rng.normal(scale=15.0, size=(K, 4, 3)) + np.array([0, 0, m * 9.81 / 4])
    A, b = prediction_matrices(m, robot["inertia"], p0, v0, R0, w0, robot["feet"], dt, K,
                               "mit", gravity=g)
    X = (A @ f.reshape(-1) + b).reshape(K, 12)
    rpy = rotation_to_rpy(R0)
    c, s = math.cos(rpy[2]), math.sin(rpy[2])
    Ryaw = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    I_inv = np.linalg.inv(Ryaw @ robot["inertia"] @ Ryaw.T)
    r = robot["feet"] - p0

    def rhs(t, x, fk):
        tau = sum(np.cross(r[i], fk[i]) for i in range(4))
        return np.concatenate([Ryaw.T @ x[6:9], x[9:12], I_inv @ tau, g + fk.sum(0) / m])

    x = np.concatenate([rpy, p0, w0, v0])
    for k in range(K):
        x = solve_ivp(rhs, (0, dt), x, args=(f[k],), rtol=1e-12, atol=1e-13).y[:, -1]
        np.testing.assert_allclose(X[k], x[MIT_TO_OURS], rtol=0, atol=1e-9)


def test_discretize_is_scipy_expm():
    rng = np.random.default_rng(0)
    A, B = continuous_model(11.0, np.diag([0.07, 0.26, 0.242]), 0.7)
    B = B @ rng.normal(size=(6, 12))
    M = np.zeros((27, 27))
    M[:15, :15], M[:15, 15:] = A, B
    E = expm(0.05 * M)
    Adt, Bdt = discretize(A, B, 0.05)
    np.testing.assert_allclose(Adt, E[:15, :15], rtol=0, atol=1e-12)
    np.testing.assert_allclose(Bdt, E[:15, 15:], rtol=0, atol=1e-12)
    assert not np.any(np.linalg.matrix_power(A, 3))  # the series ends: A^3 = 0


def test_rpy_of_and_yaw_unwrapping():
    rng = np.random.default_rng(4)
    rpys = rng.uniform([-1, -1.2, -np.pi], [1, 1.2, np.pi], size=(20, 3))
    R = rpy_to_rotation(rpys)
    np.testing.assert_allclose(rpy_of(R), rpys, atol=1e-12)
    # A reference crossing +-pi, seen from a yaw near -pi: continuous, within pi of it.
    yaws = np.array([3.10, 3.13, -3.13, -3.10])
    ref = rpy_to_rotation(np.column_stack([np.zeros(4), np.zeros(4), yaws]))
    out = mit_rpy_reference(ref, rpy_to_rotation([0, 0, -3.12]))
    np.testing.assert_allclose(out[:, 2], [3.10 - 2 * np.pi, 3.13 - 2 * np.pi, -3.13, -3.10],
                               atol=1e-12)


def test_qp_cost_is_on_the_rpy_error_as_mits(robot):
    """Constraints inactive: the solver's plan is MIT's unconstrained optimum
    ``f = -(B^T S B + alpha I)^-1 B^T S (A x0 - X_d)`` built independently."""
    K, dt = 6, 0.05
    cfg = MpcConfig(variant="mit", horizon=K, dt=dt, mass=robot["mass"],
                    inertia=np.diag(robot["inertia"]).tolist(), f_min=0.0, f_max=500.0,
                    mu=5.0, backend="clarabel", w_p=[20, 20, 50], w_pdot=[1, 1, 1],
                    w_theta=[30, 30, 10], w_omega=[0.3, 0.3, 0.3], w_f=[1e-3] * 3)
    solver = CentroidalMpcSolver(cfg)
    R0 = rpy_to_rotation([0.03, -0.02, 3.1])
    p0, v0, w0 = np.array([0, 0, 0.3]), np.zeros(3), np.array([0.0, 0.0, 0.1])
    yaw_ref = 3.1 + 0.08 * np.arange(1, K + 1)  # crosses pi
    ref = MpcReference(p=np.tile([0.01, 0.0, 0.31], (K, 1)), v=np.zeros((K, 3)),
                       R=rpy_to_rotation(np.column_stack([np.full(K, 0.02), np.zeros(K),
                                                          yaw_ref])),
                       w=np.tile([0.0, 0.0, 0.08 / dt], (K, 1)))
    sol = solver.solve(p0, v0, R0, w0, robot["feet"], np.ones((4, K), bool), ref)
    assert sol.status.startswith("solved") and not sol.fallback
    Bqp, Ax0 = mit_condensed(robot["mass"], robot["inertia"], R0, p0, v0, w0,
                             np.broadcast_to(robot["feet"], (K, 4, 3)), dt, K)
    X_d = np.column_stack([ref.p, ref.v, np.full(K, 0.02), np.zeros(K), yaw_ref,
                           ref.w]).reshape(-1)
    S = np.tile(cfg.state_weights(), K)
    H = Bqp.T @ (S[:, None] * Bqp) + 1e-3 * np.eye(12 * K)
    f = -np.linalg.solve(H, Bqp.T @ (S * (Ax0 - X_d)))
    np.testing.assert_allclose(sol.forces.reshape(-1), f, atol=1e-4 * np.abs(f).max())
    np.testing.assert_allclose(sol.states.reshape(-1), Bqp @ f + Ax0, atol=1e-4)
