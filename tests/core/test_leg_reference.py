"""The 500 Hz leg-reference planner (plain floats) against the same composition in numpy."""

import numpy as np
import pytest

from drake_qmpc.core.estimation import contact_points_world
from drake_qmpc.core.foothold import FootholdConfig, swing_trajectory
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.leg_kinematics import (
    DEFAULT_GEOMETRY,
    DLS_DAMPING,
    foot_positions,
    foot_positions_and_jacobians,
    hip_pitch_positions_base,
    leg_ik,
    nominal_joint_positions,
)
from drake_qmpc.core.leg_reference import LegReferencePlanner
from drake_qmpc.core.so3 import exp_so3, quat_to_rotation_floats, rot_z, rotation_to_quat_wxyz

# The leg reference's blocks (drake_qmpc.core.layout.LEG_REFERENCE).
LEG_REFERENCE_SIZE = LEG_REFERENCE.size
Q_REF, QD_REF, STANCE = LEG_REFERENCE.q_ref, LEG_REFERENCE.qd_ref, LEG_REFERENCE.stance
P_FOOT_REF, V_FOOT_REF = LEG_REFERENCE.p_foot, LEG_REFERENCE.v_foot


def composed_reference(gait, cfg, t, x, feet, liftoff, v_des, yaw_rate, swing_height):
    """The leg reference written with numpy's linear algebra (what the planner implements):
    the hips by rotation matrices, the Raibert formula with a cross product, the base frame
    by R^T and w x r, the joint rates by a linear solve. The swing curve and the inverse
    kinematics are the library's (tested on their own)."""
    R = np.array(quat_to_rotation_floats(x[0:4].tolist())).reshape(3, 3)
    p, w, v = x[4:7], x[19:22], x[22:25]
    gs = gait.evaluate(t)
    stance = gs.in_stance
    target, vel = feet.copy(), np.zeros((4, 3))
    if not stance.all():
        h = p[2] - cfg.ground_height
        offset = (0.5 * gait.stance_duration * v + cfg.k_raibert * (v - v_des)
                  + h / (2.0 * cfg.gravity) * np.cross(v, [0.0, 0.0, yaw_rate]))
        offset[2] = 0.0
        offset *= min(1.0, cfg.max_step / np.linalg.norm(offset))
        for i in np.flatnonzero(~stance):
            tau = gs.time_to_touchdown[i]
            hip = p + tau * v_des + rot_z(yaw_rate * tau) @ R @ hip_pitch_positions_base()[i]
            foothold = hip + offset
            foothold[2] = cfg.ground_height
            target[i], vel[i] = swing_trajectory(liftoff[i], foothold, swing_height,
                                                 gs.swing_phase[i], gait.swing_duration)
    rel = target + [0.0, 0.0, DEFAULT_GEOMETRY.foot_radius] - p
    p_B = rel @ R
    v_B = (vel - v - np.cross(w, rel)) @ R
    q_ref = np.array(leg_ik(p_B)[0])
    jacobians = np.array(foot_positions_and_jacobians(q_ref)[1]).reshape(4, 3, 3)
    qd_ref = np.concatenate([np.linalg.solve(J.T @ J + DLS_DAMPING * np.eye(3), J.T @ vb)
                             for J, vb in zip(jacobians, v_B)])
    return np.concatenate([q_ref, qd_ref, p_B.ravel(), v_B.ravel(), stance.astype(float)])


def random_state(rng):
    x = np.zeros(37)
    R = exp_so3(rng.normal(scale=0.15, size=3))
    x[0:4] = rotation_to_quat_wxyz(R) * rng.uniform(0.9, 1.1)  # not unit: both normalize
    x[4:7] = [rng.normal(scale=0.5), rng.normal(scale=0.5), 0.3 + rng.normal(scale=0.02)]
    x[7:19] = nominal_joint_positions() + rng.normal(scale=0.1, size=12)
    x[19:] = rng.normal(scale=0.5, size=18)
    return x


@pytest.mark.parametrize("gait_name", ["trot", "stand"])
def test_planner_equals_the_numpy_composition(gait_name):
    rng = np.random.default_rng(3)
    gait = Gait(GaitConfig(name=gait_name, start_time=0.2))
    cfg = FootholdConfig()
    planner = LegReferencePlanner(gait, gait.config.swing_height, DEFAULT_GEOMETRY, cfg)
    swinging = 0
    for _ in range(40):
        t = float(rng.uniform(0.0, 3.0))
        x = random_state(rng)
        feet = contact_points_world(x, DEFAULT_GEOMETRY)
        liftoff = feet + rng.normal(scale=0.05, size=(4, 3))
        v_des, yaw_rate = rng.normal(scale=0.4, size=3), float(rng.normal(scale=0.5))
        out = planner(t, x, feet, liftoff, v_des, yaw_rate)
        expected = composed_reference(gait, cfg, t, x, feet, liftoff, v_des, yaw_rate,
                                      gait.config.swing_height)
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)
        swinging += int(out[STANCE].sum() < 4)
    assert swinging > 10 if gait_name == "trot" else swinging == 0


def test_swing_foot_lands_on_the_raibert_foothold():
    """Just before touchdown the swing foot is at its foothold: the hip at touchdown plus
    half a stance of the velocity (level base, v = v_des, no turn)."""
    gait = Gait(GaitConfig(name="trot"))
    planner = LegReferencePlanner(gait, 0.08, DEFAULT_GEOMETRY)
    x = np.zeros(37)
    x[0] = 1.0
    x[4:7] = [0.3, 0.1, 0.3]
    x[7:19] = nominal_joint_positions()
    v = np.array([0.5, -0.2, 0.0])
    x[22:25] = v
    feet = contact_points_world(x, DEFAULT_GEOMETRY)
    t = 0.25 - 1e-4  # FR and RL swing from 0 to 0.25 s
    out = planner(t, x, feet, feet, v, 0.0)
    np.testing.assert_array_equal(out[STANCE], [1.0, 0.0, 0.0, 1.0])
    p_B = out[P_FOOT_REF].reshape(4, 3)
    for i in (1, 2):
        foothold = x[4:7] + 1e-4 * v + hip_pitch_positions_base()[i] + 0.5 * 0.25 * v
        foothold[2] = DEFAULT_GEOMETRY.foot_radius  # the foot centre above the ground
        np.testing.assert_allclose(x[4:7] + p_B[i], foothold, atol=1e-9)


def test_nonfinite_state_holds_the_legs():
    gait = Gait(GaitConfig(name="trot"))
    planner = LegReferencePlanner(gait, 0.08, DEFAULT_GEOMETRY)
    x = random_state(np.random.default_rng(5))
    feet = contact_points_world(x, DEFAULT_GEOMETRY)
    x_bad = x.copy()
    x_bad[4] = np.nan  # base position unknown
    out = planner(1.0, x_bad, feet, feet, np.zeros(3), 0.0)
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out[Q_REF], x[7:19])
    np.testing.assert_array_equal(out[QD_REF], 0.0)
    np.testing.assert_array_equal(out[V_FOOT_REF], 0.0)
    np.testing.assert_allclose(out[P_FOOT_REF], np.ravel(foot_positions(x[7:19])))
    np.testing.assert_array_equal(out[STANCE], gait.in_stance(1.0))
