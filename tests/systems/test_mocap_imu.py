"""MocapImuEstimator (systems/mocap_imu.py): it starts at the motion capture's pose and the
encoders' joints, its contact estimate is the schedule's stance, and a robot standing
still at a captured pose stays estimated there."""

import numpy as np
import pytest

from drake_qmpc.core.estimation import EstimatorConfig
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.so3 import rotation_to_quat_wxyz, rpy_to_rotation
from drake_qmpc.systems.mocap_imu import MocapImuEstimator

G = 9.81


@pytest.fixture
def standing(table1_model):
    """The estimator and its context, its inputs those of a robot standing still at a
    tilted, turned pose, the gait schedule with FL and RR in stance."""
    est = MocapImuEstimator(table1_model, EstimatorConfig(), gravity_z=-G,
                            capture_period=1 / 120, latency=0.0)
    ctx = est.CreateDefaultContext()
    R_WB = rpy_to_rotation(np.array([0.05, -0.1, 0.7]))
    pose = np.concatenate([[0.3, -0.1, 0.3], rotation_to_quat_wxyz(R_WB)])
    q = np.tile([0.1, 0.8, -1.6], 4)
    leg_ref = np.zeros(LEG_REFERENCE.size)
    leg_ref[LEG_REFERENCE.stance] = [1.0, 0.0, 0.0, 1.0]
    for name, value in (("accel", R_WB.T @ [0.0, 0.0, G]), ("gyro", np.zeros(3)),
                        ("joint_q", q), ("joint_v", np.zeros(12)), ("mocap_pose", pose),
                        ("mocap_valid", [1.0]), ("leg_reference", leg_ref)):
        est.GetInputPort(name).FixValue(ctx, value)
    return est, ctx, pose, q


def test_it_starts_at_the_captured_pose_and_the_encoders(table1_model, standing):
    est, ctx, pose, q = standing
    est.ExecuteInitializationEvents(ctx)
    L = table1_model.state_layout
    x = np.array(est.GetOutputPort("estimated_state").Eval(ctx))
    np.testing.assert_allclose(x[L.p], pose[:3])
    np.testing.assert_allclose(x[L.quat], pose[3:], atol=1e-15)
    np.testing.assert_array_equal(x[L.q], q)
    np.testing.assert_array_equal(np.r_[x[L.w], x[L.v], x[L.qd]], 0.0)
    np.testing.assert_array_equal(est.GetOutputPort("contact_estimate").Eval(ctx),
                                  [1.0, 0.0, 0.0, 1.0])


def test_a_robot_standing_still_stays_where_it_is_captured(table1_model, standing):
    est, ctx, pose, _ = standing
    est.ExecuteInitializationEvents(ctx)
    for _ in range(100):  # 0.2 s
        ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
        ctx.SetTime(ctx.get_time() + 0.002)
    L = table1_model.state_layout
    x = np.array(est.GetOutputPort("estimated_state").Eval(ctx))
    np.testing.assert_allclose(x[L.p], pose[:3], atol=1e-4)
    np.testing.assert_allclose(x[L.v], 0.0, atol=1e-3)
    np.testing.assert_allclose(est.GetOutputPort("body_state").Eval(ctx)[3:6],
                               [0.05, -0.1, 0.7], atol=1e-3)
