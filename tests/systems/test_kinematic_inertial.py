"""KinematicInertialEstimator (systems/kinematic_inertial.py): ports, state in the Context."""

import numpy as np

from drake_qmpc.core.constants import GRAVITY
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.leg_kinematics import foot_positions_and_jacobians
from drake_qmpc.core.so3 import rpy_to_rotation
from drake_qmpc.systems.kinematic_inertial import KinematicInertialEstimator
from tests.systems.conftest import standing_state


def fix_standing_inputs(est, ctx, x, R_WB, f_z=30.0):
    """Sensor readings of a robot standing still at pose x (its joints at rest)."""
    L = est.filter.layout
    q = x[L.q]
    _, J = foot_positions_and_jacobians(q)
    tau = np.concatenate([-np.array(Ji).reshape(3, 3).T @ (R_WB.T @ [0.0, 0.0, f_z])
                          for Ji in J])
    leg_ref = np.zeros(LEG_REFERENCE.size)
    leg_ref[LEG_REFERENCE.stance] = 1.0
    for name, value in (("accel", R_WB.T @ [0.0, 0.0, GRAVITY]), ("gyro", np.zeros(3)),
                        ("joint_q", q), ("joint_v", np.zeros(12)), ("joint_tau", tau),
                        ("leg_reference", leg_ref), ("plant_state", x)):
        est.GetInputPort(name).FixValue(ctx, value)


def test_a_robot_standing_still_is_estimated_still(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    rpy = (0.05, -0.1, 0.7)
    x = standing_state(plant, pctx, rpy=rpy, p=(0.3, -0.1, 0.3))
    est = KinematicInertialEstimator(table1_model)
    ctx = est.CreateDefaultContext()
    fix_standing_inputs(est, ctx, x, rpy_to_rotation(np.array(rpy)))
    # The initialization event seeds the filter from the initial state.
    est.ExecuteInitializationEvents(ctx)
    L = est.filter.layout
    np.testing.assert_allclose(est.GetOutputPort("estimated_state").Eval(ctx), x)
    for _ in range(250):  # 0.5 s
        ctx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ctx))
        ctx.SetTime(ctx.get_time() + 0.002)
    body = est.GetOutputPort("body_state").Eval(ctx)
    np.testing.assert_allclose(body[3:6], rpy, atol=1e-3)
    np.testing.assert_allclose(body[6:9], 0.0, atol=1e-3)
    np.testing.assert_allclose(est.GetOutputPort("contact_estimate").Eval(ctx), 1.0, atol=0.05)
    x_est = est.GetOutputPort("estimated_state").Eval(ctx)
    np.testing.assert_allclose(x_est[L.q], x[L.q])
    np.testing.assert_allclose(x_est[L.p][:2], x[L.p][:2], atol=1e-3)
    # (The tilted feet are not on flat ground, 28 mm above it to 25 mm below: the height's
    # measurement disagrees, and its gate drops the farthest foot.)
    np.testing.assert_allclose(x_est[L.p][2], x[L.p][2], atol=1e-2)
    feet = est.GetOutputPort("foot_positions").Eval(ctx).reshape(4, 3)
    assert np.all(np.isfinite(feet))
