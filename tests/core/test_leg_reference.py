"""The 500 Hz leg-reference planner (plain floats) against the vectorized public functions."""

import numpy as np
import pytest

from drake_qmpc.core.foothold import FootholdConfig, swing_trajectory, touchdown_footholds
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.leg_kinematics import (
    DEFAULT_GEOMETRY,
    foot_positions_base,
    hip_pitch_positions_base,
    leg_ik_with_rates,
    nominal_joint_positions,
)
from drake_qmpc.core.leg_reference import (
    DLS_DAMPING,
    P_FOOT_REF,
    Q_REF,
    QD_REF,
    STANCE,
    V_FOOT_REF,
    LegReferencePlanner,
    swing_point,
)
from drake_qmpc.core.so3 import exp_so3, hat, quat_to_rotation_floats
from drake_qmpc.core.estimation import contact_points_world
from drake_qmpc.core.so3 import rotation_to_quat_wxyz


def composed_reference(gait, cfg, t, x, feet, liftoff, v_des, yaw_rate, swing_height):
    """The leg reference written with the vectorized functions (what the planner implements)."""
    R = np.array(quat_to_rotation_floats(x[0:4].tolist())).reshape(3, 3)
    p, w, v = x[4:7], x[19:22], x[22:25]
    gs = gait.evaluate(t)
    stance = gs.in_stance
    target, vel = feet.copy(), np.zeros((4, 3))
    if not stance.all():
        footholds = touchdown_footholds(gait, t, p, R, v, v_des, yaw_rate, cfg,
                                        hip_pitch_positions_base())
        swing = ~stance
        pos_s, vel_s, _ = swing_trajectory(liftoff[swing], footholds[swing], swing_height,
                                           gs.swing_phase[swing], gait.swing_duration)
        target[swing], vel[swing] = pos_s, vel_s
    rel = target + [0.0, 0.0, DEFAULT_GEOMETRY.foot_radius] - p
    p_B = rel @ R
    v_B = (vel - v - rel @ hat(w).T) @ R
    q_ref, qd_ref = leg_ik_with_rates(p_B, v_B, DLS_DAMPING)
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
def test_planner_equals_the_vectorized_composition(gait_name):
    rng = np.random.default_rng(3)
    gait = Gait(GaitConfig(name=gait_name, start_time=0.2))
    cfg = FootholdConfig()
    planner = LegReferencePlanner(gait, gait.config.swing_height, cfg)
    swinging = 0
    for _ in range(40):
        t = float(rng.uniform(0.0, 3.0))
        x = random_state(rng)
        feet = contact_points_world(x)
        liftoff = feet + rng.normal(scale=0.05, size=(4, 3))
        v_des, yaw_rate = rng.normal(scale=0.4, size=3), float(rng.normal(scale=0.5))
        out = planner(t, x, feet, liftoff, v_des, yaw_rate)
        expected = composed_reference(gait, cfg, t, x, feet, liftoff, v_des, yaw_rate,
                                      gait.config.swing_height)
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)
        swinging += int(out[STANCE].sum() < 4)
    assert swinging > 10 if gait_name == "trot" else swinging == 0


def test_swing_point_equals_swing_trajectory():
    rng = np.random.default_rng(4)
    p0, p1 = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    s = np.concatenate([rng.uniform(-0.1, 1.1, size=18), [0.5, 1.0]])
    pos, vel, _ = swing_trajectory(p0, p1, 0.08, s, 0.25)
    for i in range(20):
        pos_i, vel_i = swing_point(tuple(p0[i]), tuple(p1[i]), 0.08, float(s[i]), 0.25)
        np.testing.assert_allclose(pos_i, pos[i], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(vel_i, vel[i], rtol=1e-14, atol=1e-14)


def test_nonfinite_state_holds_the_legs():
    gait = Gait(GaitConfig(name="trot"))
    planner = LegReferencePlanner(gait, 0.08)
    x = random_state(np.random.default_rng(5))
    feet = contact_points_world(x)
    x_bad = x.copy()
    x_bad[4] = np.nan  # base position unknown
    out = planner(1.0, x_bad, feet, feet, np.zeros(3), 0.0)
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out[Q_REF], x[7:19])
    np.testing.assert_array_equal(out[QD_REF], 0.0)
    np.testing.assert_array_equal(out[V_FOOT_REF], 0.0)
    np.testing.assert_allclose(out[P_FOOT_REF], foot_positions_base(x[7:19]).ravel())
    np.testing.assert_array_equal(out[STANCE], gait.in_stance(1.0))
