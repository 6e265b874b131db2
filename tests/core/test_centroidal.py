"""The prediction matrices against closed forms, a hand derivation and nonlinear rollouts."""

import numpy as np
import pytest

from drake_qmpc.core.centroidal import (
    coupling_matrices,
    prediction_matrices,
    unpack_states,
    yaw_only_rotation,
)
from drake_qmpc.core.rigid_body import srb_rollout
from drake_qmpc.core.so3 import exp_so3, hat, rpy_to_rotation

G = np.array([0.0, 0.0, -9.81])


def balanced_forces(mass, feet, K, rng=None, noise=0.0):
    """Vertical forces carrying the weight evenly, optionally perturbed."""
    f = np.zeros((K, len(feet), 3))
    f[:, :, 2] = mass * 9.81 / len(feet)
    if rng is not None:
        f += noise * rng.normal(size=f.shape)
    return f


def wrench_balanced_forces(mass, feet, p0, K, rng, spread=5.0):
    """Forces with net force m g and zero net torque about p0 (the body stays balanced),
    a random member of that 6-dimensional affine family."""
    n = len(feet)
    G_map = np.vstack([np.tile(np.eye(3), n), np.hstack([hat(r - p0) for r in feet])])
    target = np.concatenate([-mass * G, np.zeros(3)])
    f_part = np.linalg.lstsq(G_map, target, rcond=None)[0]
    null = np.linalg.svd(G_map)[2][6:].T  # basis of forces with zero net wrench
    f = f_part + null @ rng.normal(scale=spread, size=null.shape[1])
    return np.tile(f.reshape(n, 3), (K, 1, 1))


def test_shapes_and_layout(robot):
    K = 7
    A, b = prediction_matrices(robot["mass"], robot["inertia"], np.zeros(3), np.zeros(3),
                               np.eye(3), np.zeros(3), robot["feet"], 0.05, K)
    assert A.shape == (12 * K, 12 * K) and b.shape == (12 * K,)
    # x_k depends only on forces of steps j < k (causality): block (k, j) is zero for j >= k.
    for k in range(1, K + 1):
        rows = slice(12 * (k - 1), 12 * k)
        assert np.all(A[rows, 12 * k:] == 0.0)
        assert np.any(A[rows, 12 * (k - 1): 12 * k] != 0.0)


@pytest.mark.parametrize("variant", ["proposed", "convex"])
def test_linear_motion_equals_exact_integration(robot, variant):
    rng = np.random.default_rng(3)
    K, dt, m = 8, 0.04, robot["mass"]
    p0, v0 = np.array([0.1, -0.2, 0.3]), np.array([0.4, 0.1, -0.2])
    f = rng.normal(scale=20.0, size=(K, 4, 3))
    A, b = prediction_matrices(m, robot["inertia"], p0, v0, rpy_to_rotation([0.1, 0.2, 0.3]),
                               np.array([0.3, -0.2, 0.5]), robot["feet"], dt, K, variant)
    X = unpack_states(A @ f.reshape(-1) + b, K)
    # Exact integration of piecewise-constant acceleration.
    p, v = p0.copy(), v0.copy()
    for k in range(K):
        a = f[k].sum(axis=0) / m + G
        p = p + v * dt + 0.5 * a * dt**2
        v = v + a * dt
        np.testing.assert_allclose(X["p"][k], p, atol=1e-12)
        np.testing.assert_allclose(X["v"][k], v, atol=1e-12)


def test_proposed_angular_entries_derived_by_hand(robot):
    """K = 2 written out from Eqs. (9)-(11), (18), (21), (26) step by step."""
    rng = np.random.default_rng(4)
    m, IB, feet = robot["mass"], robot["inertia"], robot["feet"] + rng.normal(scale=0.02, size=(4, 3))
    dt, K = 0.05, 2
    p0, v0 = np.array([0.02, 0.01, 0.31]), np.array([0.3, -0.1, 0.05])
    R0 = rpy_to_rotation([0.2, -0.1, 0.7])
    w0 = np.array([0.4, -0.6, 0.9])
    f = balanced_forces(m, feet, K, rng, noise=5.0)
    A, b = prediction_matrices(m, IB, p0, v0, R0, w0, feet, dt, K, "proposed")
    X = unpack_states(A @ f.reshape(-1) + b, K)

    I0 = R0 @ IB @ R0.T
    Q = hat(w0) @ I0 - hat(I0 @ w0)
    P = hat(w0) @ Q.T
    tau = [sum(np.cross(feet[i] - p0, f[k, i]) for i in range(4)) for k in range(K)]
    pdd0 = f[0].sum(0) / m + G
    wd0 = np.linalg.solve(I0, tau[0] - hat(w0) @ I0 @ w0)  # (26) at k = 0
    dp1 = 0.5 * dt**2 * pdd0 + dt * v0  # (11)
    dw1 = dt * wd0  # (19)
    dth1 = 0.5 * dt**2 * wd0 + dt * w0  # (21)
    wd1 = np.linalg.solve(I0, tau[1] - m * hat(G) @ dp1 - Q @ dw1 + P @ dth1
                          - hat(w0) @ I0 @ w0)  # (25) solved for wdot_1
    # Also the closed form (26) exactly as printed, for k = 1, j = 0:
    wd1_26 = np.linalg.solve(
        I0,
        tau[1]
        + (0.5 - 1) * dt**2 * m * hat(G) @ pdd0
        + ((1 - 0.5) * dt**2 * P - dt * Q) @ wd0
        - m * 1 * dt * hat(G) @ v0
        - (np.eye(3) + 1 * dt * hat(w0)) @ hat(w0) @ I0 @ w0,
    )
    np.testing.assert_allclose(wd1, wd1_26, atol=1e-12)
    np.testing.assert_allclose(X["omega"][0], w0 + dt * wd0, atol=1e-12)
    np.testing.assert_allclose(X["omega"][1], w0 + dt * (wd0 + wd1), atol=1e-12)
    np.testing.assert_allclose(X["dtheta"][0], dth1, atol=1e-12)
    np.testing.assert_allclose(X["dtheta"][1], dt**2 * (1.5 * wd0 + 0.5 * wd1) + 2 * dt * w0,
                               atol=1e-12)


def test_convex_uses_yaw_only_inertia_and_no_coupling(robot):
    m, IB, feet = robot["mass"], robot["inertia"], robot["feet"]
    R0 = rpy_to_rotation([0.3, -0.2, 0.9])
    w0 = np.array([1.0, 0.5, -0.4])
    p0 = np.array([0.0, 0.0, 0.3])
    f = balanced_forces(m, feet, 1, np.random.default_rng(5), noise=10.0)
    A, b = prediction_matrices(m, IB, p0, np.zeros(3), R0, w0, feet, 0.05, 1, "convex")
    X = unpack_states(A @ f.reshape(-1) + b, 1)
    Rz = yaw_only_rotation(R0)
    np.testing.assert_allclose(Rz, rpy_to_rotation([0, 0, 0.9]), atol=1e-12)
    tau = np.cross(feet - p0, f[0]).sum(0)
    wd = np.linalg.solve(Rz @ IB @ Rz.T, tau)
    np.testing.assert_allclose(X["omega"][0], w0 + 0.05 * wd, atol=1e-12)


def test_proposed_is_closer_to_nonlinear_rollout_than_convex(robot):
    """Standing with moderate tilt and spin: the paper's claim that retaining terms helps."""
    m, IB, feet = robot["mass"], robot["inertia"], robot["feet"]
    K, dt = 10, 0.05
    rng = np.random.default_rng(6)
    errs = {"proposed": [], "convex": []}
    for trial in range(6):
        R0 = rpy_to_rotation(rng.uniform(-0.3, 0.3, size=3) + [0, 0, rng.uniform(-3, 3)])
        w0 = rng.uniform(-1.2, 1.2, size=3)
        p0 = np.array([0.0, 0.0, 0.3]) + rng.normal(scale=0.01, size=3)
        f = wrench_balanced_forces(m, feet, p0, K, rng)
        truth = srb_rollout(m, IB, p0, np.zeros(3), R0, w0, f, feet, dt, substeps=20)
        for variant in errs:
            A, b = prediction_matrices(m, IB, p0, np.zeros(3), R0, w0, feet, dt, K, variant)
            X = unpack_states(A @ f.reshape(-1) + b, K)
            rms = lambda e: float(np.sqrt(np.mean(np.sum(e**2, axis=1))))
            errs[variant].append((rms(X["dtheta"] - truth["dtheta"]), rms(X["omega"] - truth["w"])))
    e_prop, e_conv = np.array(errs["proposed"]), np.array(errs["convex"])
    # dtheta closer on every trial (RMS over the horizon); both clearly closer on average.
    # (omega is not closer on every trial: with ~1 rad/s spin about all axes the linearized
    # gyroscopic term Q dw - P dtheta drifts by the end of a 0.5 s horizon.)
    assert np.all(e_prop[:, 0] < e_conv[:, 0])
    assert np.mean(e_prop[:, 1] < e_conv[:, 1]) >= 0.8
    assert e_prop.mean(axis=0)[0] < 0.6 * e_conv.mean(axis=0)[0]
    assert e_prop.mean(axis=0)[1] < 0.6 * e_conv.mean(axis=0)[1]


def test_one_step_error_shrinks_with_dt(robot):
    m, IB, feet = robot["mass"], robot["inertia"], robot["feet"]
    R0 = rpy_to_rotation([0.2, -0.15, 0.5])
    w0 = np.array([1.0, -1.5, 1.0])
    p0 = np.array([0.0, 0.0, 0.3])
    f = balanced_forces(m, feet, 1)
    errors = []
    for dt in (0.04, 0.02, 0.01, 0.005):
        A, b = prediction_matrices(m, IB, p0, np.zeros(3), R0, w0, feet, dt, 1)
        X = unpack_states(A @ f.reshape(-1) + b, 1)
        truth = srb_rollout(m, IB, p0, np.zeros(3), R0, w0, f, feet, dt, substeps=40)
        errors.append(np.abs(X["omega"][0] - truth["w"][0]).max())
    errors = np.array(errors)
    # Forward Euler: local error O(dt^2), so halving dt divides it by ~4.
    assert np.all(errors[1:] < errors[:-1])
    assert np.all(errors[:-1] / errors[1:] > 3.0)


def omitted_inertia_term(I0, dtheta, wdot):
    """The term ``(dtheta^ I_0 - I_0 dtheta^) wdot`` that (23) drops to reach (24): the only
    product of two unknowns in (23)."""
    return (hat(dtheta) @ I0 - I0 @ hat(dtheta)) @ wdot


def test_isotropic_inertia_omitted_term_vanishes():
    """The paper's claim: the dropped term vanishes when I_x = I_y = I_z, or when dtheta and
    wdot are along the same principal axis."""
    rng = np.random.default_rng(7)
    R0 = exp_so3(rng.normal(size=3))
    I0_iso = R0 @ (0.2 * np.eye(3)) @ R0.T
    I0_aniso = R0 @ np.diag([0.067, 0.272, 0.324]) @ R0.T
    for _ in range(10):
        dth, wd = rng.normal(size=3), rng.normal(size=3)
        np.testing.assert_allclose(omitted_inertia_term(I0_iso, dth, wd), 0.0, atol=1e-14)
    assert np.linalg.norm(omitted_inertia_term(I0_aniso, rng.normal(size=3),
                                               rng.normal(size=3))) > 1e-3
    # Rotation about a single body axis (the paper's second case, r_x of R0).
    rx = R0[:, 0]
    np.testing.assert_allclose(omitted_inertia_term(I0_aniso, 0.3 * rx, -2.0 * rx), 0.0,
                               atol=1e-14)


def test_coupling_matrices_linearize_gyroscopic_term():
    """Q and -P are the Jacobians of w^ I(dtheta) w at (dtheta, dw) = 0 (independent check)."""
    rng = np.random.default_rng(8)
    R0 = exp_so3(rng.normal(size=3))
    I0 = R0 @ np.diag([0.067, 0.272, 0.324]) @ R0.T
    w0 = rng.normal(size=3)
    Q, P = coupling_matrices(I0, w0)

    def gyro(dth, dw):
        E = exp_so3(dth)
        w = w0 + dw
        return np.cross(w, E @ I0 @ E.T @ w)

    h = 1e-6
    J_w = np.column_stack([(gyro(np.zeros(3), h * e) - gyro(np.zeros(3), -h * e)) / (2 * h)
                           for e in np.eye(3)])
    J_th = np.column_stack([(gyro(h * e, np.zeros(3)) - gyro(-h * e, np.zeros(3))) / (2 * h)
                            for e in np.eye(3)])
    np.testing.assert_allclose(J_w, Q, atol=1e-7)
    np.testing.assert_allclose(J_th, -P, atol=1e-7)
    Q0, P0 = coupling_matrices(I0, np.zeros(3))
    assert np.all(Q0 == 0.0) and np.all(P0 == 0.0)


def test_zero_spin_level_support_proposed_equals_convex(robot):
    """w0 = 0 gives Q = P = 0; with zero roll/pitch and dp = 0 the two models coincide."""
    m, IB, feet = robot["mass"], robot["inertia"], robot["feet"]
    K = 6
    R0 = rpy_to_rotation([0.0, 0.0, 0.8])
    p0 = np.array([0.0, 0.0, 0.3])
    rng = np.random.default_rng(9)
    f = balanced_forces(m, feet, K)
    # Redistribute forces so the sum stays m g (dp = 0) but they create torques.
    f[:, :, 2] += rng.normal(scale=5.0, size=(K, 4)) @ np.diag([1, 1, 1, 1])
    f[:, :, 2] -= f[:, :, 2].mean(axis=1, keepdims=True) - m * 9.81 / 4
    out = {}
    for variant in ("proposed", "convex"):
        A, b = prediction_matrices(m, IB, p0, np.zeros(3), R0, np.zeros(3), feet, 0.05, K,
                                   variant)
        out[variant] = A @ f.reshape(-1) + b
    np.testing.assert_allclose(out["proposed"], out["convex"], atol=1e-12)


def test_per_step_feet_with_equal_rows_match_constant_feet(robot):
    args = (robot["mass"], robot["inertia"], np.array([0, 0, 0.3]), np.array([0.2, 0, 0]),
            rpy_to_rotation([0.1, 0.1, 0.1]), np.array([0.2, 0.3, -0.1]))
    K = 5
    A1, b1 = prediction_matrices(*args, robot["feet"], 0.05, K)
    A2, b2 = prediction_matrices(*args, np.tile(robot["feet"], (K, 1, 1)), 0.05, K)
    np.testing.assert_array_equal(A1, A2)
    np.testing.assert_array_equal(b1, b2)
    moved = np.tile(robot["feet"], (K, 1, 1))
    moved[3:, 0, 0] += 0.1  # a foot landing further forward at step 3
    A3, _ = prediction_matrices(*args, moved, 0.05, K)
    assert np.all(A3[:, :36] == A1[:, :36]) and not np.allclose(A3, A1)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"variant": "linear"}, "variant"),
        ({"horizon": 0}, "horizon"),
        ({"dt": -0.1}, "dt"),
        ({"mass": 0.0}, "mass"),
        ({"inertia_body": np.diag([0.1, -0.2, 0.3])}, "inertia_body"),
        ({"inertia_body": np.array([[1, 0.5, 0], [0, 1, 0], [0, 0, 1.0]])}, "inertia_body"),
        ({"p0": np.array([0, np.nan, 0])}, "p0"),
        ({"w0": np.zeros(4)}, "w0"),
        ({"R0": 2 * np.eye(3)}, "R0"),
        ({"feet": np.zeros((4, 2))}, "feet"),
        ({"feet": np.full((4, 3), np.inf)}, "feet"),
        ({"gravity": (0, 0)}, "gravity"),
    ],
)
def test_bad_input_raises_value_error_naming_argument(robot, kwargs, match):
    args = dict(mass=robot["mass"], inertia_body=robot["inertia"], p0=np.zeros(3),
                v0=np.zeros(3), R0=np.eye(3), w0=np.zeros(3), feet=robot["feet"], dt=0.05,
                horizon=4)
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        prediction_matrices(**args)


def _linearized_rollout(m, IB, p0, v0, R0, w0, feet_k, f, dt, g=G):
    """Step-by-step Eqs. (9)-(11), (18), (21) and (26) (the proposed model), one k at a
    time: an independent check of the condensed, block-Toeplitz implementation."""
    I0 = R0 @ IB @ R0.T
    Q = hat(w0) @ I0 - hat(I0 @ w0)
    P = hat(w0) @ Q.T
    dp, dv, dth, dw = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)
    out = []
    for k in range(len(f)):
        tau = sum(np.cross(r - p0, fi) for r, fi in zip(feet_k[k], f[k]))
        wdot = np.linalg.solve(I0, tau - m * hat(g) @ dp - Q @ dw + P @ dth
                               - hat(w0) @ I0 @ w0)
        pdd = f[k].sum(axis=0) / m + g
        dp = dp + dt * (v0 + dv) + 0.5 * dt**2 * pdd
        dv = dv + dt * pdd
        dth = dth + dt * (w0 + dw) + 0.5 * dt**2 * wdot
        dw = dw + dt * wdot
        out.append(np.concatenate([p0 + dp, v0 + dv, dth, w0 + dw]))
    return np.concatenate(out)


@pytest.mark.parametrize("K", [1, 7, 25, 40])
def test_long_horizons_equal_the_step_by_step_recursion(robot, K):
    rng = np.random.default_rng(10 + K)
    m, IB = robot["mass"], robot["inertia"]
    p0, v0 = np.array([0.05, -0.02, 0.3]), np.array([0.4, 0.1, -0.05])
    R0 = rpy_to_rotation([0.15, -0.1, 0.8])
    w0 = np.array([0.5, -0.4, 0.7])
    feet_k = robot["feet"] + rng.normal(scale=0.03, size=(K, 4, 3))
    f = balanced_forces(m, robot["feet"], K, rng, noise=8.0)
    A, b = prediction_matrices(m, IB, p0, v0, R0, w0, feet_k, 0.05, K, "proposed")
    X = A @ f.reshape(-1) + b
    np.testing.assert_allclose(X, _linearized_rollout(m, IB, p0, v0, R0, w0, feet_k, f, 0.05),
                               rtol=1e-10, atol=1e-10)


def test_factors_give_the_columns_of_the_prediction(robot):
    from drake_qmpc.core.centroidal import condensed_matrix, prediction_factors

    K = 6
    args = (robot["mass"], robot["inertia"], np.array([0.0, 0.0, 0.3]), np.array([0.2, 0, 0]),
            rpy_to_rotation([0.1, 0.1, 0.1]), np.array([0.2, 0.3, -0.1]))
    feet_k = np.tile(robot["feet"], (K, 1, 1))
    for variant in ("proposed", "convex"):
        A, b = prediction_matrices(*args, feet_k, 0.05, K, variant)
        R, b2 = prediction_factors(*args, 0.05, K, variant, G)
        np.testing.assert_array_equal(condensed_matrix(R, feet_k - args[2]), A)
        np.testing.assert_array_equal(b2, b)
        cols = np.array([0, 1, 2, 9, 10, 11, 30, 31, 32, 70])
        np.testing.assert_array_equal(condensed_matrix(R, feet_k - args[2], cols), A[:, cols])


@pytest.mark.parametrize("variant", ["proposed", "convex", "mit"])
def test_predicted_states_are_a_f_plus_b(robot, variant):
    from drake_qmpc.core.centroidal import predicted_states_kernel, prediction_factors

    rng = np.random.default_rng(12)
    K = 7
    p0 = np.array([0.01, 0.0, 0.3])
    args = (robot["mass"], robot["inertia"], p0, rng.normal(size=3),
            rpy_to_rotation([0.2, -0.1, 0.4]), rng.normal(size=3))
    feet_k = robot["feet"] + rng.normal(scale=0.03, size=(K, 4, 3))
    f = rng.normal(scale=30.0, size=(K, 4, 3))
    A, b = prediction_matrices(*args, feet_k, 0.05, K, variant)
    R, b = prediction_factors(*args, 0.05, K, variant, G)
    X = predicted_states_kernel(R, b, feet_k, p0, f)
    np.testing.assert_allclose(X.reshape(-1), A @ f.reshape(-1) + b, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(_py(predicted_states_kernel)(R, b, feet_k, p0, f), X,
                               rtol=1e-14, atol=1e-12)


def test_the_compiled_prediction_equals_its_python_source(robot):
    from drake_qmpc.core.centroidal import _inverse, _responses_kernel, valid_state_kernel

    rng = np.random.default_rng(13)
    IB = robot["inertia"]
    for proposed in (True, False):
        args = (robot["mass"], IB, _inverse(IB), rng.normal(size=3), rng.normal(size=3),
                rpy_to_rotation(rng.normal(size=3)), rng.normal(size=3), G, 0.05, 9, proposed)
        for got, want in zip(_responses_kernel(*args), _py(_responses_kernel)(*args)):
            np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    state = (np.zeros(3), np.zeros(3), rpy_to_rotation([0.1, 0.2, 0.3]), np.zeros(3),
             np.tile(robot["feet"], (3, 1, 1)))
    assert valid_state_kernel(*state) and _py(valid_state_kernel)(*state)
    bad = (state[0], state[1], 1.01 * state[2], state[3], state[4])
    assert not valid_state_kernel(*bad) and not _py(valid_state_kernel)(*bad)
    state[4][1, 2, 0] = np.inf
    assert not valid_state_kernel(*state) and not _py(valid_state_kernel)(*state)


def _py(kernel):
    """The plain-Python source of a compiled kernel (the kernel itself without numba)."""
    from drake_qmpc.core import jit

    return kernel.py_func if jit.COMPILED else kernel


@pytest.mark.parametrize("variant", ["proposed", "convex", "mit"])
def test_position_and_velocity_respond_to_the_force_sum_alone(robot, variant):
    """Eqs. (10)-(11) in every variant: the p and pdot rows of the responses are zero but
    for (d + 1/2) dt^2 / m and dt / m on the force sum's diagonal (the QP's assembly reads
    only those entries)."""
    from drake_qmpc.core.centroidal import prediction_factors

    K, dt, m = 6, 0.05, robot["mass"]
    R, _ = prediction_factors(m, robot["inertia"], np.zeros(3), np.array([0.3, 0, 0]),
                              rpy_to_rotation([0.2, -0.1, 0.5]), np.array([0.4, 0.2, -0.3]),
                              dt, K, variant, G)
    want = np.zeros((K, 6, 6))
    d = np.arange(K)[:, None]
    want[:, [0, 1, 2], [3, 4, 5]] = (d + 0.5) * dt**2 / m
    want[:, [3, 4, 5], [3, 4, 5]] = dt / m
    np.testing.assert_allclose(R[:, :6], want, rtol=1e-14, atol=0)
