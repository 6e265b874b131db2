"""Tests of drake_qmpc.core.foothold: Raibert footholds, horizon contacts, swing curves."""

import numpy as np
import pytest

from drake_qmpc.core.foothold import (
    DEFAULT_P_BH,
    FootholdConfig,
    horizon_footholds,
    predict_hip_position,
    raibert_offset,
    swing_trajectory,
)
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.so3 import rot_z, rpy_to_rotation

FL, FR, RL, RR = range(4)
K, DT = 10, 0.05
T_ST = 0.25  # stance duration of the default trot [s]
H = 0.3  # base height [m]
ZERO = np.zeros(3)


def _hips(yaw=0.0, p=(0.0, 0.0, H)):
    return np.asarray(p) + DEFAULT_P_BH @ rot_z(yaw).T


def predict_hips(p_WB, R_WB, v_W, yaw_rate, dt, p_BH=DEFAULT_P_BH):
    """The four hips of predict_hip_position, (4, 3); dt a scalar or one per leg."""
    dt = np.broadcast_to(dt, (4,))
    return np.array([predict_hip_position(p_WB, np.ravel(R_WB), v_W, yaw_rate, dt[i], p_BH[i])
                     for i in range(4)])


def plan_footholds(hips, v, v_des, yaw_rate, stance_duration, h, cfg=None):
    """Hips at touchdown plus the Raibert offset, on the ground, (4, 3)."""
    cfg = cfg or FootholdConfig()
    ox, oy = raibert_offset(v, v_des, yaw_rate, stance_duration, h, cfg)
    feet = np.array(hips, dtype=float) + [ox, oy, 0.0]
    feet[:, 2] = cfg.ground_height
    return feet


# --- hip prediction -------------------------------------------------------------------


def test_default_hips_are_the_robot_hip_pitch_joints():
    np.testing.assert_allclose(np.abs(DEFAULT_P_BH), [[0.19, 0.15, 0.0]] * 4)
    np.testing.assert_array_equal(
        np.sign(DEFAULT_P_BH[:, :2]), [[1, 1], [1, -1], [-1, 1], [-1, -1]]
    )
    assert not DEFAULT_P_BH.flags.writeable


def test_yawed_base_rotates_the_hip_offsets():
    p = np.array([1.0, -2.0, H])
    hips = predict_hips(p, rot_z(np.pi / 2), ZERO, 0.0, 0.0)
    # A quarter turn left maps base (x, y) to world (-y, x).
    np.testing.assert_allclose(hips[FL], p + [-0.15, 0.19, 0.0], atol=1e-12)
    np.testing.assert_allclose(hips[RR], p + [0.15, -0.19, 0.0], atol=1e-12)


def test_hip_prediction_translates_and_yaws_the_base():
    p, yaw, v, w = np.array([0.5, 0.2, H]), 0.3, np.array([0.4, -0.1, 0.0]), 0.8
    dt = np.array([0.0, 0.1, 0.2, 0.25])  # per leg
    hips = predict_hips(p, rot_z(yaw), v, w, dt)
    for i in range(4):
        expected = p + dt[i] * v + rot_z(yaw + w * dt[i]) @ DEFAULT_P_BH[i]
        np.testing.assert_allclose(hips[i], expected, atol=1e-12)


def test_custom_hip_offsets_are_used():
    p_BH = np.array(
        [[0.3, 0.1, -0.05], [0.3, -0.1, -0.05], [-0.3, 0.1, -0.05], [-0.3, -0.1, -0.05]]
    )
    hips = predict_hips(np.zeros(3), np.eye(3), ZERO, 0.0, 0.0, p_BH)
    np.testing.assert_allclose(hips, p_BH)


# --- Raibert footholds ----------------------------------------------------------------


def test_zero_velocity_foothold_is_below_the_hip():
    hips = _hips(yaw=0.7)
    cfg = FootholdConfig(ground_height=0.02)
    feet = plan_footholds(hips, ZERO, ZERO, 0.0, T_ST, H, cfg)
    np.testing.assert_allclose(feet[:, :2], hips[:, :2], atol=1e-15)
    np.testing.assert_allclose(feet[:, 2], 0.02)


@pytest.mark.parametrize("heading", [0.0, 0.6, -2.0])
def test_foothold_moves_half_a_stance_along_the_velocity(heading):
    hips = _hips()
    v = 0.5 * np.array([np.cos(heading), np.sin(heading), 0.0])
    feet = plan_footholds(hips, v, v, 0.0, T_ST, H)
    np.testing.assert_allclose(feet[:, :2] - hips[:, :2], np.tile(0.5 * T_ST * v[:2], (4, 1)))


def test_velocity_error_feedback():
    hips = _hips()
    v, v_des = np.array([0.6, 0.1, 0.0]), np.array([0.4, 0.0, 0.0])
    cfg = FootholdConfig(k_raibert=0.05)
    feet = plan_footholds(hips, v, v_des, 0.0, T_ST, H, cfg)
    expected = 0.5 * T_ST * v[:2] + 0.05 * (v[:2] - v_des[:2])
    np.testing.assert_allclose(feet[:, :2] - hips[:, :2], np.tile(expected, (4, 1)))


def test_centripetal_term_puts_the_feet_outside_a_turn():
    # Forward at 1 m/s turning left at 1 rad/s: feet go right (-y) by h / (2 g).
    cfg = FootholdConfig(k_raibert=0.0)
    offset = raibert_offset([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 1.0, 0.0, H, cfg)
    np.testing.assert_allclose(offset, [0.0, -H / (2 * 9.81)])
    # Sideways (+y) while turning left: (v x w)_x = v_y w > 0.
    offset = raibert_offset([0.0, 1.0, 0.0], [0.0, 1.0, 0.0], 1.0, 0.0, H, cfg)
    np.testing.assert_allclose(offset, [H / (2 * 9.81), 0.0])


def test_raibert_offset_is_the_formula_of_the_module_doc():
    """All three terms at once against the formula written with numpy's cross product."""
    rng = np.random.default_rng(2)
    cfg = FootholdConfig(k_raibert=0.04, max_step=10.0)
    for _ in range(20):
        v, v_des = rng.normal(size=3), rng.normal(size=3)
        w, h = float(rng.normal()), float(rng.uniform(0.2, 0.4))
        expected = (0.5 * T_ST * v + 0.04 * (v - v_des)
                    + h / (2 * 9.81) * np.cross(v, [0.0, 0.0, w]))[:2]
        np.testing.assert_allclose(raibert_offset(v, v_des, w, T_ST, h, cfg), expected,
                                   rtol=1e-12, atol=1e-15)


def test_offset_is_clamped_keeping_its_direction():
    cfg = FootholdConfig(max_step=0.1)
    v = np.array([3.0, 4.0, 0.0])
    hips = _hips()
    feet = plan_footholds(hips, v, ZERO, 0.0, T_ST, H, cfg)
    offsets = feet[:, :2] - hips[:, :2]
    np.testing.assert_allclose(np.linalg.norm(offsets, axis=1), 0.1)
    np.testing.assert_allclose(offsets / 0.1, np.tile([0.6, 0.8], (4, 1)))
    # Below the limit nothing is clamped.
    small = plan_footholds(hips, 0.1 * v / 5.0, 0.1 * v / 5.0, 0.0, T_ST, H, cfg)
    np.testing.assert_allclose(small[:, :2] - hips[:, :2], np.tile([0.0075, 0.01], (4, 1)))


def test_static_stance_duration_is_rejected():
    with pytest.raises(ValueError, match="stance_duration"):
        raibert_offset(ZERO, ZERO, 0.0, np.inf, H)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"k_raibert": -0.1}, "k_raibert"),
        ({"max_step": 0.0}, "max_step"),
        ({"ground_height": np.nan}, "ground_height"),
        ({"gravity": 0.0}, "gravity"),
    ],
)
def test_config_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        FootholdConfig(**kwargs).validate()


# --- horizon footholds ----------------------------------------------------------------


def _reference(t, p0, v, yaw0=0.0, yaw_rate=0.0):
    """Constant-velocity, constant-yaw-rate base reference at the MPC step times."""
    times = t + DT * np.arange(K)
    p_ref = p0 + np.outer(times - t, v)
    R_ref = np.stack([rot_z(yaw0 + yaw_rate * (tk - t)) for tk in times])
    return p_ref, R_ref


def test_stand_horizon_holds_the_current_feet():
    feet_now = _hips() + [0.01, -0.02, -H]
    p_ref, R_ref = _reference(0.0, np.array([0, 0, H]), np.array([0.3, 0, 0]))
    feet = horizon_footholds(
        Gait(GaitConfig(name="stand")), 1.0, DT, K, feet_now, p_ref, R_ref, ZERO, ZERO, 0.0
    )
    assert feet.shape == (K, 4, 3)
    np.testing.assert_array_equal(feet, np.broadcast_to(feet_now, (K, 4, 3)))


@pytest.mark.parametrize("t", [0.0, 0.013, 0.137, 0.61])
def test_trot_horizon_switches_to_planned_footholds(t):
    gait = Gait(GaitConfig(name="trot"))
    p0, v = np.array([0.2, -0.1, H]), np.array([0.4, 0.1, 0.0])
    p_ref, R_ref = _reference(t, p0, v)
    feet_now = p0 + DEFAULT_P_BH + [0.02, 0.0, 0.0]
    feet_now[:, 2] = 0.0
    feet = horizon_footholds(gait, t, DT, K, feet_now, p_ref, R_ref, v, v, 0.0)
    schedule = gait.contact_schedule(t, DT, K)
    assert feet.shape == (K, 4, 3) and np.all(np.isfinite(feet))

    times = t + DT * np.arange(K)
    for leg in range(4):
        swing_steps = np.nonzero(~schedule[leg])[0]
        assert swing_steps.size > 0  # one cycle: every leg swings
        first = swing_steps[0]
        # Until it lifts off the foot holds its current contact point.
        np.testing.assert_array_equal(feet[:first, leg], np.tile(feet_now[leg], (first, 1)))
        # From lift-off on: the foothold of the touchdown ending that swing, in closed
        # form for the constant-velocity reference (hip at t_td, plus T_st / 2 * v).
        t_td = times[first] + gait.time_to_touchdown(times[first])[leg]
        expected = p0 + (t_td - t) * v + DEFAULT_P_BH[leg] + 0.5 * T_ST * v
        expected[2] = 0.0
        # It holds through the swing and the following stance, up to the next lift-off.
        landing = next((k for k in range(first, K) if schedule[leg, k]), K)
        second = next((k for k in range(landing, K) if not schedule[leg, k]), K)
        np.testing.assert_allclose(
            feet[first:second, leg], np.tile(expected, (second - first, 1)), atol=1e-12
        )
        if landing < K:  # the landing step is the first step at or after the touchdown
            assert times[landing] >= t_td - 1e-9 and times[landing] - DT < t_td
        if second < K:  # a second swing within the horizon aims at the next touchdown
            t_td2 = t_td + gait.period
            expected2 = p0 + (t_td2 - t) * v + DEFAULT_P_BH[leg] + 0.5 * T_ST * v
            expected2[2] = 0.0
            np.testing.assert_allclose(feet[second:, leg], np.tile(expected2, (K - second, 1)))


def test_trot_horizon_follows_a_turning_reference():
    gait = Gait(GaitConfig(name="trot"))
    t, yaw0, w = 0.05, 0.4, 1.2
    p0 = np.array([1.0, 1.0, H])
    p_ref, R_ref = _reference(t, p0, ZERO, yaw0, w)
    feet_now = _hips(yaw0, p0)
    feet_now[:, 2] = 0.0
    # Standing still while turning: v = 0, so only the hip rotation moves the footholds.
    feet = horizon_footholds(gait, t, DT, K, feet_now, p_ref, R_ref, ZERO, ZERO, w)
    # FR lands at 0.25 s (step 4), stands until 0.5 s (step 9), when it lifts off again
    # towards its touchdown at 0.75 s, past the horizon (extrapolated reference).
    for t_td, first, stop in [(0.25, 0, 9), (0.75, 9, 10)]:
        expected = p0 + rot_z(yaw0 + w * (t_td - t)) @ DEFAULT_P_BH[FR]
        np.testing.assert_allclose(
            feet[first:stop, FR, :2], np.tile(expected[:2], (stop - first, 1)), atol=1e-12
        )
    # FL lifts off at 0.25 s and lands at 0.5 s, the last step (t_9 = 0.05 + 9 * 0.05).
    expected = p0 + rot_z(yaw0 + w * (0.5 - t)) @ DEFAULT_P_BH[FL]
    np.testing.assert_allclose(feet[4:, FL, :2], np.tile(expected[:2], (6, 1)), atol=1e-12)


def test_horizon_footholds_extrapolate_past_the_horizon():
    # A short horizon (the paper's K = 5 for straight trotting) ends before touchdown.
    gait = Gait(GaitConfig(name="trot"))
    k_short, t = 5, 0.0
    p0, v = np.array([0.0, 0.0, H]), np.array([0.5, 0.0, 0.0])
    times = t + DT * np.arange(k_short)
    p_ref = p0 + np.outer(times, v)
    R_ref = np.broadcast_to(np.eye(3), (k_short, 3, 3))
    feet = horizon_footholds(gait, t, DT, k_short, np.zeros((4, 3)), p_ref, R_ref, v, v, 0.0)
    # FR swings over the whole short horizon and lands at 0.25 s, after t_4 = 0.2 s.
    expected_x = 0.25 * v[0] + DEFAULT_P_BH[FR, 0] + 0.5 * T_ST * v[0]
    np.testing.assert_allclose(feet[:, FR, 0], expected_x)


def test_horizon_footholds_check_shapes():
    gait = Gait()
    p_ref, R_ref = _reference(0.0, np.array([0, 0, H]), ZERO)
    with pytest.raises(ValueError, match="p_WB_ref"):
        horizon_footholds(gait, 0.0, DT, K, np.zeros((4, 3)), p_ref[:-1], R_ref, ZERO, ZERO, 0.0)
    with pytest.raises(ValueError, match="p_WF"):
        horizon_footholds(gait, 0.0, DT, K, np.zeros((3, 3)), p_ref, R_ref, ZERO, ZERO, 0.0)


def test_horizon_uses_the_reference_attitude():
    # A pitched reference moves the hips (and footholds) with the full rotation.
    gait = Gait()
    p0 = np.array([0.0, 0.0, H])
    R = rpy_to_rotation([0.0, 0.3, 0.0])
    p_ref = np.tile(p0, (K, 1))
    R_ref = np.broadcast_to(R, (K, 3, 3))
    feet = horizon_footholds(gait, 0.0, DT, K, np.zeros((4, 3)), p_ref, R_ref, ZERO, ZERO, 0.0)
    np.testing.assert_allclose(feet[-1, FR, :2], (p0 + R @ DEFAULT_P_BH[FR])[:2], atol=1e-12)


# --- swing trajectory -----------------------------------------------------------------

P0 = np.array([0.1, 0.2, 0.0])
P1 = np.array([0.25, 0.15, 0.03])
T_SW = 0.25


def swing(p0, p1, height, s, duration=T_SW):
    """swing_trajectory at each progress in ``s``: positions and velocities, (n, 3) each."""
    pos, vel = zip(*(swing_trajectory(p0, p1, height, float(si), duration)
                     for si in np.atleast_1d(s)))
    return np.array(pos), np.array(vel)


def test_swing_endpoints_are_exact_with_zero_velocity():
    for s, p in [(0.0, P0), (1.0, P1), (-0.2, P0), (1.3, P1)]:  # s clipped to [0, 1]
        pos, vel = swing(P0, P1, 0.08, s)
        np.testing.assert_allclose(pos[0], p, atol=1e-15)
        np.testing.assert_allclose(vel[0], 0.0, atol=1e-15)


def test_swing_apex_is_at_mid_swing_above_the_higher_end():
    pos, vel = swing(P0, P1, 0.08, 0.5)
    assert pos[0, 2] == pytest.approx(0.03 + 0.08)
    assert vel[0, 2] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(pos[0, :2], 0.5 * (P0[:2] + P1[:2]))  # smoothstep(1/2) = 1/2
    heights = swing(P0, P1, 0.08, np.linspace(0.0, 1.0, 1001))[0][:, 2]
    assert heights.max() == pytest.approx(0.11)
    assert np.argmax(heights) == 500
    # Monotone up then down: no dip below the endpoints.
    assert np.all(np.diff(heights[:501]) >= 0) and np.all(np.diff(heights[500:]) <= 0)


def test_swing_velocity_is_the_time_derivative():
    s = np.linspace(0.01, 0.99, 50)
    eps = 1e-6
    _, vel = swing(P0, P1, 0.08, s)
    pos_p, _ = swing(P0, P1, 0.08, s + eps)
    pos_m, _ = swing(P0, P1, 0.08, s - eps)
    np.testing.assert_allclose(vel, (pos_p - pos_m) / (2 * eps) / T_SW, atol=1e-6)
    assert np.abs(vel).max() > 0.5  # the check above is not vacuous


def test_swing_is_c2_with_zero_acceleration_at_liftoff_apex_and_touchdown():
    eps = 1e-5
    # The acceleration by central differences of the velocity [m/s^2].
    s = np.linspace(eps, 1.0 - eps, 2001)
    acc = (swing(P0, P1, 0.08, s + eps)[1] - swing(P0, P1, 0.08, s - eps)[1]) / (2 * eps) / T_SW
    assert np.abs(acc).max() > 10.0
    for s_event in (eps, 0.5, 1.0 - eps):
        i = int(np.argmin(np.abs(s - s_event)))
        np.testing.assert_allclose(acc[i], 0.0, atol=0.05)
    # Continuous: no jump between neighbouring samples (a C1-only profile jumps at the apex).
    assert np.abs(np.diff(acc, axis=0)).max() < 0.05 * np.abs(acc).max()


def test_swing_rejects_a_zero_duration():
    with pytest.raises(ValueError, match="swing_duration"):
        swing_trajectory(P0, P1, 0.08, 0.5, 0.0)


def test_capture_point_term_adds_sqrt_h_over_g_times_the_velocity_error():
    h, g = 0.3, 9.81
    base = FootholdConfig(k_raibert=0.03, max_step=10.0)
    cp = FootholdConfig(k_raibert=0.03, k_capture=1.0, max_step=10.0)
    v, v_des = [0.8, -0.2, 0.0], [0.5, 0.0, 0.0]
    a = np.array(raibert_offset(v, v_des, 0.0, 0.25, h, base))
    b = np.array(raibert_offset(v, v_des, 0.0, 0.25, h, cp))
    np.testing.assert_allclose(b - a, np.sqrt(h / g) * np.array([0.3, -0.2]), atol=1e-12)
    with pytest.raises(ValueError, match="k_capture"):
        FootholdConfig(k_capture=-1.0).validate()
