"""Push recovery's rule: the capture point against the support polygon, stepping and
standing again."""

import math

import numpy as np
import pytest

from drake_qmpc.core.push_recovery import (
    PushRecoveryConfig,
    capture_point,
    recovery_tick,
    stepping_period,
    support_margin,
)

SQUARE = np.array([[0.2, 0.1], [0.2, -0.1], [-0.2, 0.1], [-0.2, -0.1]])  # FL FR RL RR


def test_capture_point_is_the_pendulum_s():
    xi = capture_point([1.0, 2.0], [0.5, -0.3], 0.3)
    omega = math.sqrt(9.81 / 0.3)
    assert xi == pytest.approx([1.0 + 0.5 / omega, 2.0 - 0.3 / omega])


@pytest.mark.parametrize("point, margin", [
    ((0.0, 0.0), 0.1),  # the middle: 0.1 from the lateral edges
    ((0.15, 0.0), 0.05),  # nearer the front edge
    ((0.3, 0.0), -0.1),  # ahead of the front edge
    ((0.3, 0.2), -math.hypot(0.1, 0.1)),  # beyond a corner
    ((0.0, -0.15), -0.05),
])
def test_support_margin_is_the_signed_distance_to_the_hull(point, margin):
    assert support_margin(point, SQUARE) == pytest.approx(margin)
    # The feet in any order, with a foot inside the hull of the others.
    shuffled = np.vstack([SQUARE[[3, 0, 2, 1]], [[0.0, 0.0]]])
    assert support_margin(point, shuffled) == pytest.approx(margin)


def test_two_feet_span_a_segment():
    assert support_margin((0.0, 0.1), SQUARE[[0, 3]]) < 0


def test_a_standing_robot_steps_when_its_capture_point_leaves_and_stands_when_calm():
    cfg = PushRecoveryConfig(enabled=True, calm_speed=0.1, calm_s=0.3, min_step_s=0.5)
    state = np.array([0.0, math.nan, math.nan])
    # At rest: stands.
    state, step = recovery_tick(state, 1.0, True, (0, 0), (0, 0), 0.3, SQUARE, cfg)
    assert not step
    # Pushed: the capture point 0.35 m ahead, outside the 0.2 m front edge.
    state, step = recovery_tick(state, 1.1, True, (0, 0), (2.0, 0), 0.3, SQUARE, cfg)
    assert step and state[1] == 1.1
    # Slow again at once: still steps until min_step_s and calm_s are both over.
    for t in (1.2, 1.4, 1.59):
        state, step = recovery_tick(state, t, True, (0.2, 0), (0.05, 0), 0.3, SQUARE, cfg)
        assert step, t
    state, step = recovery_tick(state, 1.61, True, (0.2, 0), (0.05, 0), 0.3, SQUARE, cfg)
    assert not step and state[0] == 0.0
    # Walking on purpose (gait asked for is not stand): no recovery.
    state, step = recovery_tick(state, 2.0, False, (0, 0), (2.0, 0), 0.3, SQUARE, cfg)
    assert not step


def test_a_margin_steps_earlier():
    cfg = PushRecoveryConfig(enabled=True, margin=0.05)
    # The capture point 0.03 m inside the front edge: steps with a 5 cm margin only.
    v = (0.17 * math.sqrt(9.81 / 0.3), 0.0)
    state = np.array([0.0, math.nan, math.nan])
    assert recovery_tick(state, 0.0, True, (0, 0), v, 0.3, SQUARE, cfg)[1]
    assert not recovery_tick(state, 0.0, True, (0, 0), v, 0.3, SQUARE,
                             PushRecoveryConfig(enabled=True))[1]


def test_the_stepping_period_grows_with_the_robot_s_height():
    cfg = PushRecoveryConfig()
    assert stepping_period(cfg, 0.3) == pytest.approx(2.0 * math.sqrt(0.3 / 9.81))
    assert stepping_period(cfg, 0.6) > stepping_period(cfg, 0.3)
    assert stepping_period(PushRecoveryConfig(period_factor=None), 0.3) is None


@pytest.mark.parametrize("field, value", [
    ("gait", "stand"), ("gait", "hop"), ("period_factor", 0.0), ("calm_speed", -1.0),
    ("margin", math.inf),
])
def test_bad_settings_are_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        PushRecoveryConfig(**{field: value}).validate()
