"""The kinematic_inertial estimator's math (core/kinematic_inertial.py)."""

import math

import numpy as np
import pytest

from drake_qmpc.core.constants import GRAVITY
from drake_qmpc.core.kinematic_inertial import (
    FILTER_STATE,
    KinematicInertialFilter,
    Measurements,
    fused_contact_probability,
)
from drake_qmpc.core.kinematic_inertial_config import KinematicInertialConfig
from drake_qmpc.core.layout import STATE
from drake_qmpc.core.leg_kinematics import (
    DEFAULT_GEOMETRY,
    LegGeometry,
    foot_positions,
    foot_positions_and_jacobians,
    leg_ik,
    nominal_joint_positions,
)
from drake_qmpc.core.so3 import quat_wxyz_to_rotation, rotation_to_rpy, rpy_to_rotation

DT = 0.002


def standing_state(p=(0.0, 0.0, 0.3), v=(0.0, 0.0, 0.0)) -> np.ndarray:
    x = np.zeros(STATE.size)
    x[STATE.quat] = [1.0, 0.0, 0.0, 0.0]
    x[STATE.p] = p
    x[STATE.v] = v
    x[STATE.q] = nominal_joint_positions()
    return x


def stance_torques(q12, R_WB, f_z) -> np.ndarray:
    """The joint torques of feet pushing down with a vertical ground force f_z [N] each
    (per foot, or one for all): tau = -J^T R^T f."""
    _, J = foot_positions_and_jacobians(q12)
    f_z = np.broadcast_to(np.asarray(f_z, dtype=float), (4,))
    return np.concatenate([-np.array(Ji).reshape(3, 3).T @ (R_WB.T @ [0.0, 0.0, fz])
                           for Ji, fz in zip(J, f_z)])


def rpy_of(s) -> np.ndarray:
    return rotation_to_rpy(quat_wxyz_to_rotation(s[FILTER_STATE.quat]))


def make_filter(**overrides) -> KinematicInertialFilter:
    return KinematicInertialFilter(KinematicInertialConfig(**overrides), DEFAULT_GEOMETRY, DT)


def test_attitude_converges_on_a_static_tilted_robot_and_learns_the_gyro_bias():
    # The estimate starts level; the robot stands still, tilted, with a biased gyro.
    # (Gains faster than the defaults, which are slow for trotting, to learn the bias
    # within the test's 30 s.)
    filt = make_filter(leg_gravity=False, attitude_kp=1.0, attitude_ki=0.2)
    x0 = standing_state()
    s = filt.initial_state(x0)
    rpy = np.array([0.12, -0.08, 0.3])
    R = rpy_to_rotation(rpy)
    bias = np.array([0.004, -0.003, 0.0])
    m = Measurements(accel=R.T @ [0.0, 0.0, GRAVITY], gyro=bias, joint_q=x0[STATE.q],
                     joint_v=np.zeros(12), joint_tau=stance_torques(x0[STATE.q], R, 30.0),
                     stance=np.ones(4))
    start_error = np.abs(rpy_of(s)[:2] - rpy[:2])
    for k in range(15000):  # 30 s
        s = filt.step(s, m, k * DT)
    err = np.abs(rpy_of(s)[:2] - rpy[:2])
    assert np.all(start_error > 0.07)
    assert np.all(err < 2e-3), err
    # The bias across gravity is learned; the one along it (yaw) is not observable.
    b = s[FILTER_STATE.gyro_bias]
    up_B = R.T @ [0.0, 0.0, 1.0]
    b_perp, bias_perp = b - (b @ up_B) * up_B, bias - (bias @ up_B) * up_B
    np.testing.assert_allclose(b_perp, bias_perp, atol=3e-4)


def test_attitude_ignores_the_accelerometer_away_from_one_g():
    # A 2 g reading (a landing) does not move the attitude when the gate closes.
    filt = make_filter(accel_gate=0.1)
    x0 = standing_state()
    s0 = filt.initial_state(x0)
    R = rpy_to_rotation([0.3, 0.0, 0.0])
    m = Measurements(accel=R.T @ [0.0, 0.0, 2 * GRAVITY], gyro=np.zeros(3),
                     joint_q=x0[STATE.q], joint_v=np.zeros(12),
                     joint_tau=stance_torques(x0[STATE.q], np.eye(3), 30.0), stance=np.ones(4))
    s = s0
    for k in range(100):
        s = filt.step(s, m, k * DT)
    np.testing.assert_allclose(s[FILTER_STATE.quat], s0[FILTER_STATE.quat], atol=1e-12)


def test_kf_tracks_a_constant_velocity_with_perfect_kinematics():
    # The base moves at a constant velocity over four point feet fixed on the ground
    # (z = 0); the estimate starts at rest and must find the velocity from the legs.
    filt = KinematicInertialFilter(KinematicInertialConfig(), LegGeometry(foot_radius=0.0),
                                   DT)
    v = np.array([0.1, -0.05, 0.02])
    p0 = np.array([0.0, 0.0, 0.28])
    x0 = standing_state(p=p0)
    p_WF = p0 + np.array(foot_positions(x0[STATE.q]))  # level base: R = I
    s = filt.initial_state(x0)
    for k in range(500):  # 1 s
        t = k * DT
        p = p0 + v * t
        q, qd = leg_ik(p_WF - p, np.tile(-v, (4, 1)))
        m = Measurements(accel=np.array([0.0, 0.0, GRAVITY]), gyro=np.zeros(3),
                         joint_q=np.array(q), joint_v=np.array(qd),
                         joint_tau=stance_torques(q, np.eye(3), 30.0), stance=np.ones(4))
        s = filt.step(s, m, t)
        if k == 0:
            v_early = filt.estimate(s, q)[STATE.v]
    x = filt.estimate(s, q)
    assert np.linalg.norm(v_early - v) > 0.005  # it did start wrong
    np.testing.assert_allclose(x[STATE.v], v, atol=1e-3)
    np.testing.assert_allclose(x[STATE.p], p0 + v * t, atol=2e-3)
    np.testing.assert_allclose(filt.feet_world(s), p_WF, atol=2e-3)
    assert np.all(s[FILTER_STATE.contact] == 1.0)


def test_kf_integrates_the_imu_when_no_foot_is_in_contact():
    # In flight (no contact) the velocity follows the accelerometer: free fall.
    filt = make_filter()
    x0 = standing_state(v=(0.2, 0.0, 0.0))
    s = filt.initial_state(x0)
    q = x0[STATE.q]
    m = Measurements(accel=np.zeros(3), gyro=np.zeros(3), joint_q=q, joint_v=np.zeros(12),
                     joint_tau=np.zeros(12), stance=np.zeros(4))
    v = []
    for k in range(100):
        s = filt.step(s, m, k * DT)
        v.append(filt.estimate(s, q)[STATE.v])
    assert np.all(s[FILTER_STATE.contact] == 0.0)
    # Once the feet's positions are unknown (their swing noise), the legs say nothing.
    # (to 0.5 %: the feet's noise is large, not infinite).
    np.testing.assert_allclose(v[99] - v[49], [0.0, 0.0, -GRAVITY * 50 * DT], atol=5e-3)
    np.testing.assert_allclose(v[99][:2], [0.2, 0.0], atol=1e-3)


def run_contacts(filt, forces, stance):
    x0 = standing_state()
    s = filt.initial_state(x0)
    flags, probs = [], []
    for k, (f, st) in enumerate(zip(forces, stance)):
        m = Measurements(accel=np.array([0.0, 0.0, GRAVITY]), gyro=np.zeros(3),
                         joint_q=x0[STATE.q], joint_v=np.zeros(12),
                         joint_tau=stance_torques(x0[STATE.q], np.eye(3), f),
                         stance=np.asarray(st, dtype=float))
        s = filt.step(s, m, k * DT)
        flags.append(s[FILTER_STATE.contact].copy())
        probs.append(s[FILTER_STATE.probability].copy())
    return np.array(flags), np.array(probs)


def test_contact_detection_on_a_stance_swing_sequence():
    filt = make_filter(leg_gravity=False)
    # A trot: FL and RR in stance for 50 ticks, then swing; FR and RL the other way.
    # FR touches down 10 ticks late (no force yet: no contact though scheduled), RL 10
    # ticks early (force before the schedule: contact).
    n = 100
    stance = np.zeros((n, 4))
    stance[:50, [0, 3]] = 1.0
    stance[50:, [1, 2]] = 1.0
    forces = np.zeros((n, 4))
    forces[:50, [0, 3]] = 60.0
    forces[60:, 1] = 60.0
    forces[40:, 2] = 60.0
    rng = np.random.default_rng(0)
    forces += rng.normal(scale=3.0, size=forces.shape)  # torque noise, as forces
    flags, probs = run_contacts(filt, forces, stance)
    np.testing.assert_array_equal(flags[:50, 0], 1.0)
    np.testing.assert_array_equal(flags[51:, 0], 0.0)
    np.testing.assert_array_equal(flags[:50, 3], 1.0)
    np.testing.assert_array_equal(flags[51:, 3], 0.0)
    np.testing.assert_array_equal(flags[:60, 1], 0.0)  # late touchdown
    np.testing.assert_array_equal(flags[61:, 1], 1.0)
    assert np.all(flags[:40, 2] == 0.0) and np.all(flags[41:, 2] == 1.0)  # early one
    assert np.all((probs >= 0) & (probs <= 1))
    # The KF trusts a new contact only after the ramp; the trust starts at the touchdown.
    assert np.all(np.diff(flags[:, 1]) >= 0)


def test_contact_hysteresis_does_not_chatter():
    # A force hovering about the threshold: the fused probability crosses 0.5 often, the
    # flag (on above 0.7, off below 0.3) switches far less.
    c = KinematicInertialConfig(leg_gravity=False)
    filt = KinematicInertialFilter(c, DEFAULT_GEOMETRY, DT)
    n = 400
    rng = np.random.default_rng(1)
    # The force at which the fused probability of a scheduled stance is 0.5.
    f_half = c.contact_force_threshold - c.contact_force_width * math.log(
        c.schedule_confidence / (1 - c.schedule_confidence))
    forces = f_half + rng.normal(scale=4.0, size=(n, 4))
    flags, probs = run_contacts(filt, forces, np.ones((n, 4)))
    switches = np.sum(np.abs(np.diff(flags, axis=0)))
    crossings = np.sum(np.abs(np.diff(probs > 0.5, axis=0)))
    assert crossings > 50
    assert switches < crossings / 3


def test_fused_contact_probability():
    c = KinematicInertialConfig()
    assert fused_contact_probability(c.contact_force_threshold, True, c) == \
        pytest.approx(c.schedule_confidence)
    assert fused_contact_probability(c.contact_force_threshold, False, c) == \
        pytest.approx(1 - c.schedule_confidence)
    assert fused_contact_probability(200.0, False, c) > 0.99
    assert fused_contact_probability(-50.0, True, c) < 0.01
    assert fused_contact_probability(math.nan, True, c) == c.schedule_confidence


def test_a_lost_imu_sample_holds_the_filter():
    filt = make_filter()
    s = filt.initial_state(standing_state())
    m = Measurements(accel=np.array([np.nan, 0.0, 0.0]), gyro=np.zeros(3),
                     joint_q=np.zeros(12), joint_v=np.zeros(12), joint_tau=np.zeros(12),
                     stance=np.ones(4))
    np.testing.assert_array_equal(filt.step(s, m, 0.0), s)


def test_a_slipping_foot_loses_trust():
    # The base stands still; FL's joints say its foot slides at 1 m/s (a slip the torques
    # do not show). The gate keeps the estimate with the three other feet.
    def final_velocity(**overrides):
        filt = make_filter(**overrides)
        x0 = standing_state()
        s = filt.initial_state(x0)
        q = x0[STATE.q]
        _, qd = leg_ik(np.array(foot_positions(q)), [[-1.0, 0.0, 0.0]] + [[0.0] * 3] * 3)
        m = Measurements(accel=np.array([0.0, 0.0, GRAVITY]), gyro=np.zeros(3), joint_q=q,
                         joint_v=np.array(qd), joint_tau=stance_torques(q, np.eye(3), 30.0),
                         stance=np.ones(4))
        for k in range(250):
            s = filt.step(s, m, k * DT)
        return filt.estimate(s, q)[STATE.v]

    assert np.linalg.norm(final_velocity()) < 0.02
    assert np.linalg.norm(final_velocity(slip_gate=0.0)) > 0.2


def test_attitude_converges_with_the_default_gains():
    filt = make_filter()
    x0 = standing_state()
    s = filt.initial_state(x0)
    rpy = np.array([-0.1, 0.06, 0.0])
    R = rpy_to_rotation(rpy)
    m = Measurements(accel=R.T @ [0.0, 0.0, GRAVITY], gyro=np.zeros(3), joint_q=x0[STATE.q],
                     joint_v=np.zeros(12), joint_tau=stance_torques(x0[STATE.q], R, 30.0),
                     stance=np.ones(4))
    for k in range(10000):  # 20 s
        s = filt.step(s, m, k * DT)
    np.testing.assert_allclose(rpy_of(s)[:2], rpy[:2], atol=0.01)


# -- the compiled kernel (drake_qmpc.core.jit) ----------------------------------------------

def _trotting_inputs(seed: int, n: int = 200):
    """A seeded sequence of readings of a robot trotting in place, with noise: two feet
    loaded, two in the air, switching every 0.1 s."""
    rng = np.random.default_rng(seed)
    q0 = np.asarray(nominal_joint_positions())
    out = []
    for k in range(n):
        t = k * DT
        stance = np.array([1, 0, 0, 1.0]) if (t // 0.1) % 2 == 0 else np.array([0, 1, 1, 0.0])
        q = q0 + 0.05 * rng.standard_normal(12)
        tau = stance_torques(q, np.eye(3), 60.0 * np.repeat(stance, 1)) + rng.standard_normal(12)
        out.append((np.array([0.0, 0.0, GRAVITY]) + 0.3 * rng.standard_normal(3),
                    0.05 * rng.standard_normal(3), q, 0.5 * rng.standard_normal(12), tau,
                    stance, t))
    return out


def _batch_kf_update(x, P, y, rd):
    """The batch Kalman update of the three axes' filters (the estimator's first form):
    C per axis has rows p - p_Fi (4), v (1) and, for z only, p_Fi (4)."""
    C = np.zeros((3, 9, 6))
    for a in range(3):
        for i in range(4):
            C[a, i, 0], C[a, i, 2 + i] = 1.0, -1.0
            if a == 2:
                C[a, 5 + i, 2 + i] = 1.0
        C[a, 4, 1] = 1.0
    S = C @ P @ C.transpose(0, 2, 1) + np.stack([np.diag(r) for r in rd])
    K = P @ C.transpose(0, 2, 1) @ np.linalg.inv(S)
    x = x + (K @ (y - (C @ x[:, :, None])[:, :, 0])[:, :, None])[:, :, 0]
    return x, P - K @ C @ P


def test_sequential_scalar_updates_give_the_batch_posterior():
    # The kernel's KF processes the measurements one scalar at a time; with independent
    # noises that is the batch update exactly (up to rounding).
    from drake_qmpc.core.kinematic_inertial import _kf_measure

    rng = np.random.default_rng(3)
    A = rng.standard_normal((3, 6, 6))
    P = A @ A.transpose(0, 2, 1) + 0.1 * np.eye(6)
    P[1] = P[0]  # x and y share their covariance in the filter
    x = rng.standard_normal((3, 6))
    y = rng.standard_normal((3, 9))
    y[:2, 5:] = 0.0
    rd = np.abs(rng.standard_normal((3, 9))) + 0.01
    rd[1] = rd[0]
    rd[:2, 5:] = 1.0
    want_x, want_P = _batch_kf_update(x, P, y, rd)
    for axes, n, Pa in ((slice(0, 2), 2, P[0].copy()), (slice(2, 3), 1, P[2].copy())):
        xs = x[axes].copy()
        meas = [(0, i) for i in range(4)] + [(1, 0)]
        if n == 1:
            meas += [(2, i) for i in range(4)]
        for j, (kind, i) in enumerate(meas):
            _kf_measure(Pa, xs, n, kind, i, np.ascontiguousarray(y[axes, j]), rd[axes][0, j])
        np.testing.assert_allclose(xs, want_x[axes], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(Pa, want_P[axes][0], rtol=1e-9, atol=1e-9)
    # ... and a wrong variance would not (the test can fail).
    xs = x[2:3].copy()
    _kf_measure(P[2].copy(), xs, 1, 1, 0, np.ascontiguousarray(y[2:3, 4]), 2 * rd[2, 4])
    assert not np.allclose(xs[0, 1], want_x[2, 1], rtol=1e-6)


def test_the_compiled_kernel_equals_its_python_source():
    # The same tick, compiled and as plain Python (the fallback without numba).
    from drake_qmpc.core import jit
    from drake_qmpc.core.kinematic_inertial import _step_kernel

    filt = make_filter()
    s = filt.initial_state(standing_state())
    for accel, gyro, q, qd, tau, stance, t in _trotting_inputs(1, n=60):
        args = (s, accel, gyro, q, qd, tau, stance, t, filt._prm, filt._fk, filt._grav,
                filt._signs, filt._lay)
        est_c, feet_c, est_p, feet_p = (np.zeros(STATE.size), np.zeros(12),
                                        np.zeros(STATE.size), np.zeros(12))
        got = _step_kernel(*args, est_c, feet_c)
        want = (_step_kernel.py_func if jit.COMPILED else _step_kernel)(*args, est_p, feet_p)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(est_c, est_p, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(feet_c, feet_p, rtol=1e-12, atol=1e-12)
        s = got


def test_step_writes_the_estimate_and_the_feet_of_the_new_state():
    from drake_qmpc.core.estimation import contact_points_world

    filt = make_filter()
    s = filt.initial_state(standing_state(p=(0.1, -0.2, 0.31)))
    for accel, gyro, q, qd, tau, stance, t in _trotting_inputs(2, n=40):
        est, feet = np.full(STATE.size, np.nan), np.full(12, np.nan)
        s = filt.step_arrays(s, accel, gyro, q, qd, tau, stance, t, est, feet)
        np.testing.assert_array_equal(est, filt.estimate(s, q))
        np.testing.assert_allclose(feet, contact_points_world(est, DEFAULT_GEOMETRY).reshape(-1),
                                   rtol=0, atol=1e-15)
        np.testing.assert_array_equal(est[STATE.q], q)
    assert np.all(np.isfinite(s[FILTER_STATE.cov]))


@pytest.mark.parametrize("gate", [5.0, 0.0])
def test_a_foot_on_a_step_is_left_out_of_the_flat_ground_height(gate):
    # Standing still, FL's foot on an 8 cm step, the others on the ground: the flat-ground
    # height measurement of FL is wrong by 8 cm. The height gate drops it; without the
    # gate it drags the height estimate down.
    filt = KinematicInertialFilter(KinematicInertialConfig(height_gate=gate),
                                   LegGeometry(foot_radius=0.0), DT)
    p0 = np.array([0.0, 0.0, 0.28])
    p_WF = p0 + np.array(foot_positions(standing_state(p=p0)[STATE.q]))
    p_WF[0, 2] = 0.08
    q, _ = leg_ik(p_WF - p0)
    x0 = standing_state(p=p0)
    x0[STATE.q] = q
    s = filt.initial_state(x0)
    for k in range(1000):  # 2 s
        m = Measurements(accel=np.array([0.0, 0.0, GRAVITY]), gyro=np.zeros(3),
                         joint_q=np.array(q), joint_v=np.zeros(12),
                         joint_tau=stance_torques(q, np.eye(3), 40.0), stance=np.ones(4))
        s = filt.step(s, m, k * DT)
    z = filt.estimate(s, q)[STATE.p][2]
    if gate > 0:
        assert abs(z - 0.28) < 0.002
        assert abs(filt.feet_world(s)[0, 2] - 0.08) < 0.002
    else:
        assert abs(z - 0.28) > 0.005


def test_a_turned_imu_gives_the_same_attitude_as_one_on_the_base_axes():
    # The IMU turned a quarter about z and tilted: its readings are those of the base
    # rotated into its frame; the filter told its pose estimates the same attitude.
    R_BS = rpy_to_rotation(np.array([0.0, 0.1, np.pi / 2]))
    rpy = np.array([0.12, -0.08, 0.3])
    R = rpy_to_rotation(rpy)
    x0 = standing_state()
    f_B, w_B = R.T @ [0.0, 0.0, GRAVITY], np.array([0.004, -0.003, 0.0])
    out = {}
    for label, R_imu, accel, gyro in (("base", None, f_B, w_B),
                                      ("turned", R_BS, R_BS.T @ f_B, R_BS.T @ w_B)):
        filt = KinematicInertialFilter(
            KinematicInertialConfig(leg_gravity=False, attitude_kp=1.0, attitude_ki=0.2),
            DEFAULT_GEOMETRY, DT, imu_rotation=R_imu)
        s = filt.initial_state(x0)
        m = Measurements(accel=accel, gyro=gyro, joint_q=x0[STATE.q], joint_v=np.zeros(12),
                         joint_tau=stance_torques(x0[STATE.q], R, 30.0), stance=np.ones(4))
        for k in range(5000):  # 10 s
            s = filt.step(s, m, k * DT)
        out[label] = s
    np.testing.assert_allclose(rpy_of(out["turned"]), rpy_of(out["base"]), atol=1e-9)
    assert np.all(np.abs(rpy_of(out["base"])[:2] - rpy[:2]) < 0.02)
