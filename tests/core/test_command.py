"""Tests of drake_qmpc.core.command: the velocity command as a body reference."""

import math

import numpy as np
import pytest

from drake_qmpc.core.command import (
    COMMAND_FILTER,
    CommandLimits,
    CommandStep,
    CommandTimelineParams,
    advance_anchor,
    anchor_pose,
    clamp_command,
    filter_command,
    horizon_reference,
    initial_filter,
    open_loop_path,
    timeline_at,
)
from drake_qmpc.core.gait import gait_index
from drake_qmpc.core.layout import COMMAND

P, V, RPY, W = slice(0, 3), slice(3, 6), slice(6, 9), slice(12, 15)
NO_FILTER = CommandLimits(tau=0.0, accel=[1e9] * 6)


def test_constant_command_is_a_circular_arc():
    v, r, h = 0.8, 0.5, 0.28
    u = np.array([v, 0.0, r, h, 0.0, 0.0])
    yaw0 = 0.3
    rows = horizon_reference(initial_filter(u, 1.0, 2.0, yaw0), u, 0.05, 11, NO_FILTER)
    t = 0.05 * np.arange(11)
    # Centre of the circle of radius v / r to the left of the start.
    R = v / r
    cx, cy = 1.0 - R * math.sin(yaw0), 2.0 + R * math.cos(yaw0)
    yaw = yaw0 + r * t
    np.testing.assert_allclose(rows[:, 0], cx + R * np.sin(yaw), atol=1e-12)
    np.testing.assert_allclose(rows[:, 1], cy - R * np.cos(yaw), atol=1e-12)
    np.testing.assert_allclose(rows[:, 2], h)
    np.testing.assert_allclose(rows[:, RPY][:, 2], yaw, atol=1e-12)
    np.testing.assert_allclose(rows[:, V][:, 0], v * np.cos(yaw), atol=1e-12)
    np.testing.assert_allclose(rows[:, V][:, 1], v * np.sin(yaw), atol=1e-12)
    np.testing.assert_allclose(rows[:, W], np.tile([0, 0, r], (11, 1)), atol=1e-12)


def test_sideways_command_moves_left_of_the_heading():
    u = np.array([0.0, 0.3, 0.0, 0.3, 0.0, 0.0])
    rows = horizon_reference(initial_filter(u, 0, 0, math.pi / 2), u, 0.1, 3, NO_FILTER)
    np.testing.assert_allclose(rows[:, 0], [0.0, -0.03, -0.06], atol=1e-12)
    np.testing.assert_allclose(rows[:, 1], 0.0, atol=1e-12)


def test_speed_ramp_over_the_horizon_is_a_parabola():
    # From rest towards 1 m/s at 1 m/s^2: v = t, x = t^2 / 2 up to 1 s, then x = t - 1/2.
    lim = CommandLimits(tau=0.0, accel=[1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    rest = np.array([0.0, 0.0, 0.0, 0.3, 0.0, 0.0])
    u = np.array([1.0, 0.0, 0.0, 0.3, 0.0, 0.0])
    rows = horizon_reference(initial_filter(rest, 0, 0, 0), u, 0.1, 16, lim)
    t = 0.1 * np.arange(16)
    np.testing.assert_allclose(rows[:, 0], np.where(t <= 1, t**2 / 2, t - 0.5), atol=1e-12)
    np.testing.assert_allclose(rows[:, 3], np.minimum(t, 1.0), atol=1e-12)


def test_filter_is_a_rate_limited_low_pass():
    lim = CommandLimits(tau=0.1, accel=[1e9] * 6)
    s, u = np.zeros(6), np.ones(6)
    for _ in range(10):
        s = filter_command(s, u, 0.01, lim)
    np.testing.assert_allclose(s, 1 - 0.9**10)  # (1 - dt/tau)^n
    ramp = CommandLimits(tau=0.0, accel=[2.0, 1.0, 1.0, 1.0, 1.0, 1.0])
    s = np.zeros(6)
    for _ in range(10):
        s = filter_command(s, u, 0.01, ramp)
    np.testing.assert_allclose(s, [0.2, 0.1, 0.1, 0.1, 0.1, 0.1])


def test_anchor_integrates_and_stays_near_the_robot():
    u = np.array([1.0, 0.0, 0.0, 0.3, 0.0, 0.0])
    state = initial_filter(u, 0.0, 0.0, 0.0)
    for _ in range(50):
        state = advance_anchor(state, u, 0.002, NO_FILTER, 0.0, 0.0, 0.0)
    # 0.1 m of integration, but the robot has not moved: held at max_position_error.
    assert state[6] == pytest.approx(NO_FILTER.max_position_error)
    for _ in range(10):
        state = advance_anchor(state, u, 0.002, NO_FILTER, 1.0, 0.0, 0.0)
    assert state[6] == pytest.approx(0.9 + 9 * 0.002)  # pulled up to 1 - 0.1, then on


def test_a_command_beyond_the_limits_is_clamped_and_named():
    lim = CommandLimits()
    u, names = clamp_command([5.0, 0.0, -9.0, 0.3, 0.0, np.nan], lim)
    assert names == ["v_x", "yaw_rate", "pitch"]
    assert u[COMMAND.v_x][0] == lim.v_x_max and u[COMMAND.yaw_rate][0] == -lim.yaw_rate_max
    assert u[COMMAND.pitch][0] == 0.0


def test_timeline_steps_and_ramps():
    p = CommandTimelineParams(duration=4.0, base_height=0.3, steps=[
        CommandStep(t=0.0, gait="stand"), CommandStep(t=1.0, gait="trot", v_x=1.0, ramp=1.0),
        CommandStep(t=3.0, yaw_rate=0.5)])
    p.validate()
    u, g = timeline_at(p, 0.5)
    assert g == gait_index("stand") and u[3] == 0.3 and u[0] == 0.0
    u, g = timeline_at(p, 1.5)
    assert g == gait_index("trot") and u[0] == pytest.approx(0.5)
    u, g = timeline_at(p, 3.5)
    assert g == gait_index("trot") and u[0] == 0.0 and u[2] == 0.5  # gait "" keeps trot
    path = open_loop_path(p, CommandLimits())
    assert path[-1, 0] > 1.0


@pytest.mark.parametrize("change, message", [
    ({"steps": [CommandStep(t=1.0), CommandStep(t=0.5)]}, r"steps\[1\]\.t: the timeline is out of order"),
    ({"steps": [CommandStep(t=0.0, gait="canter")]}, r"steps\[0\]\.gait: unknown gait 'canter'"),
    ({"steps": []}, "steps: give at least one step"),
])
def test_timeline_errors_name_the_field(change, message):
    p = CommandTimelineParams(**change)
    with pytest.raises(ValueError, match=message):
        p.validate()


def test_timeline_gait_overrides_are_checked():
    from drake_qmpc.core.gait import GaitConfig

    p = CommandTimelineParams(gaits=[GaitConfig(name="pace", duty_factor=1.5)])
    with pytest.raises(ValueError, match=r"gaits\[0\]\.duty_factor must be in \(0, 1\]"):
        p.validate()
    p = CommandTimelineParams(gaits=[GaitConfig(name="pace", period=0.25)])
    p.validate()
    assert p.gait_configs()[gait_index("pace")].period == 0.25


def test_reference_row_is_the_horizons_first_row():
    from drake_qmpc.core.command import reference_row

    rng = np.random.default_rng(3)
    lim = CommandLimits()
    for _ in range(20):
        u, s = rng.normal(0, 0.3, 6), rng.normal(0, 0.3, 9)
        np.testing.assert_allclose(reference_row(s, u, 0.05, lim),
                                   horizon_reference(s, u, 0.05, 1, lim)[0], atol=1e-12)


def test_the_filter_state_layout_holds_the_command_and_the_anchor():
    u = np.array([0.4, -0.1, 0.3, 0.28, 0.02, -0.03])
    state = initial_filter(u, 1.0, 2.0, 0.5)
    assert COMMAND_FILTER.size == state.size == COMMAND.size + 3
    np.testing.assert_array_equal(state[COMMAND_FILTER.s], u)
    assert anchor_pose(state) == (1.0, 2.0, 0.5)
    moved = advance_anchor(state, u, 0.1, CommandLimits(max_position_error=math.inf,
                                                        max_yaw_error=math.inf),
                           1.0, 2.0, 0.5)
    x, y, yaw = anchor_pose(moved)
    assert yaw == pytest.approx(0.5 + 0.3 * 0.1) and x > 1.0
