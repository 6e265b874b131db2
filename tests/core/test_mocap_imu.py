"""The mocap_imu estimator's fusion (core/mocap_imu.py): motion capture and IMU."""

import math

import numpy as np

from drake_qmpc.core import jit
from drake_qmpc.core.estimation import contact_points_world
from drake_qmpc.core.layout import STATE, state_block_starts
from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, nominal_joint_positions
from drake_qmpc.core.mocap_imu import (
    MocapImuConfig,
    _fusion_kernel,
    estimator_step,
    fusion_initial,
    fusion_params,
    fusion_step,
)
from drake_qmpc.core.so3 import (
    quat_exp,
    quat_log,
    quat_mul,
    quat_rotate,
    quat_wxyz_to_rotation,
    rotation_to_quat_wxyz,
    rpy_to_rotation,
)

DT, TM, G = 0.002, 1.0 / 120.0, -9.81


def _step(s, accel, gyro, pose, valid=True, latency=0.0, cfg=None):
    return fusion_step(s, accel, gyro, pose, valid, dt=DT, gravity_z=G, capture_period=TM,
                       latency=latency, cfg=cfg or MocapImuConfig())


def _angle(qa, qb) -> float:
    return float(np.linalg.norm(quat_log(quat_mul((qa[0], -qa[1], -qa[2], -qa[3]), qb))))


def test_quaternion_helpers():
    q = quat_exp(0.1, -0.2, 0.3)
    np.testing.assert_allclose(quat_log(q), [0.1, -0.2, 0.3], atol=1e-15)
    R = quat_wxyz_to_rotation(np.array(q))
    np.testing.assert_allclose(quat_rotate(q, (1.0, 2.0, 3.0)), R @ [1, 2, 3], atol=1e-15)
    np.testing.assert_allclose(quat_wxyz_to_rotation(np.array(quat_mul(q, q))), R @ R,
                               atol=1e-15)


def test_fusion_converges_to_the_captured_pose_and_learns_the_gyro_bias():
    # A still robot, tilted, a biased gyro; the estimate starts level, 5 cm off.
    R = rpy_to_rotation(np.array([0.1, -0.05, 0.3]))
    q_true = tuple(rotation_to_quat_wxyz(R))
    p_true = (0.2, -0.1, 0.3)
    bias = np.array([0.01, -0.02, 0.005])
    s = np.array(fusion_initial((0.25, -0.1, 0.3), (1.0, 0.0, 0.0, 0.0)))
    accel = R.T @ [0.0, 0.0, -G]
    n_per_capture = round(TM / DT)
    # (The default bias gain learns over ~40 s, which a trot's transients need; 10x
    # faster here, to converge within the test's 20 s.)
    cfg = MocapImuConfig(gyro_bias_gain=5.0)
    for k in range(20 * 500):
        pose = np.array([*p_true, *q_true]) + (k // n_per_capture) * 1e-12  # new captures
        s, w_B = _step(s, accel, bias, pose, cfg=cfg)
    assert _angle(s[0:4], q_true) < 1e-4
    np.testing.assert_allclose(s[7:10], p_true, atol=1e-5)
    np.testing.assert_allclose(s[10:13], 0.0, atol=1e-4)
    np.testing.assert_allclose(s[4:7], bias, atol=5e-4)  # the bias, learned (10 %)
    np.testing.assert_allclose(w_B, 0.0, atol=5e-4)


def test_a_repeated_or_invalid_capture_is_not_fused_again():
    s0 = np.array(fusion_initial((0.0, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)))
    far = np.array([1.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0])
    accel = np.array([0.0, 0.0, -G])
    s1, _ = _step(s0, accel, np.zeros(3), far)
    assert s1[7] > 0.1  # pulled toward the capture
    s2, _ = _step(s1, accel, np.zeros(3), far)  # the same capture: prediction only
    assert abs(s2[7] - (s1[7] + DT * s1[10])) < 1e-12
    assert s2[13] > s1[13]  # the position's variance grows (no update)
    s3, _ = _step(s0, accel, np.zeros(3), far, valid=False)
    assert abs(s3[7]) < 1e-9


def test_latency_compensation_removes_the_lag_of_a_moving_base():
    # The base moves at 1 m/s in x; captures arrive 20 ms late.
    latency, v = 0.02, 1.0
    errors = {}
    for compensate in (0.0, latency):
        s = np.array(fusion_initial((0.0, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)))
        s[10] = v
        pose = None
        for k in range(1000):
            t = k * DT
            if k % 4 == 0:  # a capture of the position latency ago
                pose = np.array([v * (t - latency), 0.0, 0.3, 1.0, 0.0, 0.0, 0.0])
            s, _ = _step(s, np.array([0.0, 0.0, -G]), np.zeros(3), pose, latency=compensate)
        errors[compensate] = abs(s[7] - v * (1000 - 1) * DT)
    assert errors[latency] < 0.002 < 0.01 < errors[0.0]


def test_the_compiled_estimator_equals_its_python_source_and_contact_points_world():
    rng = np.random.default_rng(4)
    cfg = MocapImuConfig()
    prm = fusion_params(dt=DT, gravity_z=G, capture_period=TM, latency=0.005, cfg=cfg)
    lay = state_block_starts(STATE)
    s = np.array(fusion_initial((0.0, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)))
    prev = np.zeros(STATE.size)
    prev[STATE.quat] = 1.0
    q0 = np.asarray(nominal_joint_positions())
    for k in range(50):
        accel = np.array([0.0, 0.0, -G]) + 0.5 * rng.standard_normal(3)
        gyro = 0.1 * rng.standard_normal(3)
        pose = np.concatenate([[0.0, 0.0, 0.3] + 0.01 * rng.standard_normal(3),
                               quat_exp(*(0.05 * rng.standard_normal(3)))])
        q, qd = q0 + 0.05 * rng.standard_normal(12), rng.standard_normal(12)
        est, feet = np.zeros(STATE.size), np.zeros(12)
        s_new = estimator_step(s, accel, gyro, pose, k % 3 != 0, q, qd, prev, prm, 0.5, lay,
                               np.array(DEFAULT_GEOMETRY._fk), DEFAULT_GEOMETRY.foot_radius,
                               est, feet)
        f_py = (_fusion_kernel.py_func if jit.COMPILED else _fusion_kernel)
        want, w_B = f_py(s, accel, gyro, pose, k % 3 != 0, prm)
        np.testing.assert_allclose(s_new, want, rtol=1e-12, atol=1e-14)
        x = np.zeros(STATE.size)
        x[STATE.quat], x[STATE.p], x[STATE.v] = want[0:4], want[7:10], want[10:13]
        x[STATE.q], x[STATE.qd] = q, qd
        x[STATE.w] = quat_rotate(tuple(want[0:4]), w_B)
        v = slice(STATE.w.start, STATE.size)
        x[v] = prev[v] + 0.5 * (x[v] - prev[v])
        np.testing.assert_allclose(est, x, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(feet, contact_points_world(est, DEFAULT_GEOMETRY).reshape(-1),
                                   atol=1e-15)
        s, prev = s_new, est
    assert math.isfinite(s.sum())
