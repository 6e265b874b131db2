"""The mode rule: the e-stop wins, faults end locomotion after their time, requests."""

import math

import numpy as np
import pytest

from drake_qmpc.core.modes import (
    DAMPING,
    ESTOP,
    LOCOMOTION,
    NONFINITE,
    PASSIVE,
    REQUEST,
    SATURATION,
    TILT,
    ModeConfig,
    damping_torques,
    next_mode,
    tilt_of,
)

CFG = ModeConfig()
NONE = (0.0, 0.0, 0.0)


def test_the_e_stop_gives_damping_from_any_mode_and_holds_it():
    for mode in (PASSIVE, LOCOMOTION):
        assert next_mode(mode, -1, True, NONE, CFG) == (DAMPING, ESTOP)
    assert next_mode(DAMPING, LOCOMOTION, True, NONE, CFG) == (DAMPING, -1)  # request ignored


def test_a_fault_held_past_its_time_ends_locomotion():
    assert next_mode(LOCOMOTION, -1, False, (0.05, 0, 0), CFG) == (LOCOMOTION, -1)
    assert next_mode(LOCOMOTION, -1, False, (0.15, 0, 0), CFG) == (DAMPING, NONFINITE)
    assert next_mode(LOCOMOTION, -1, False, (0, 0.6, 0), CFG) == (DAMPING, SATURATION)
    assert next_mode(LOCOMOTION, -1, False, (0, 0, 0.1), CFG) == (DAMPING, TILT)
    # ... and locomotion is not re-entered while it holds; after, on request.
    assert next_mode(DAMPING, LOCOMOTION, False, (0.15, 0, 0), CFG) == (DAMPING, -1)
    assert next_mode(DAMPING, LOCOMOTION, False, NONE, CFG) == (LOCOMOTION, REQUEST)
    assert next_mode(LOCOMOTION, PASSIVE, False, NONE, CFG) == (PASSIVE, REQUEST)


def test_damping_torques_are_bounded_and_never_nan():
    limits = np.full(3, 5.0)
    tau = damping_torques(np.array([1.0, -10.0, math.nan]), 2.0, limits)
    np.testing.assert_array_equal(tau, [-2.0, 5.0, 0.0])


def test_tilt():
    assert tilt_of([1.0, 0.0, 0.0, 0.0]) == 0.0
    c, s = math.cos(math.radians(45) / 2), math.sin(math.radians(45) / 2)
    assert tilt_of([c, s, 0.0, 0.0]) == pytest.approx(45.0)
    assert math.isnan(tilt_of([math.nan, 0, 0, 0]))


@pytest.mark.parametrize("field, value, message", [
    ("damping", -1.0, "damping must be >= 0"), ("initial", "dance", "initial must be one of"),
    ("tilt_limit", 0.0, "tilt_limit must be in")])
def test_bad_config_names_the_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        ModeConfig(**{field: value}).validate()


def test_standing_up_ends_in_locomotion_and_a_fault_s_damping_lies_down_when_asked():
    from drake_qmpc.core.modes import (
        AFTER_FAULT,
        LIE_DOWN,
        STAND_UP,
        STOOD_UP,
    )

    # stand_up_s + settle_s = 1.8 s by default.
    assert next_mode(STAND_UP, -1, False, NONE, CFG, reason=REQUEST, elapsed=1.7) == \
        (STAND_UP, -1)
    assert next_mode(STAND_UP, -1, False, NONE, CFG, reason=REQUEST, elapsed=1.81) == \
        (LOCOMOTION, STOOD_UP)
    # Standing up stops at a non-finite estimate or a tilt, not at saturated torques.
    assert next_mode(STAND_UP, -1, False, (0.15, 0, 0), CFG) == (DAMPING, NONFINITE)
    assert next_mode(STAND_UP, -1, False, (0, 0.6, 0), CFG) == (STAND_UP, -1)
    # Neither standing up nor locomotion is entered while a fault holds; lying down is.
    assert next_mode(DAMPING, STAND_UP, False, (0.15, 0, 0), CFG) == (DAMPING, -1)
    assert next_mode(DAMPING, LIE_DOWN, False, (0.15, 0, 0), CFG) == (LIE_DOWN, REQUEST)
    # A fault's damping lies down after lie_down_after_s (0.3 s), or holds with None; the
    # e-stop's damping never does.
    held = ModeConfig(lie_down_after_s=None)
    assert next_mode(DAMPING, -1, False, NONE, held, reason=NONFINITE, elapsed=9.0) == \
        (DAMPING, -1)
    after = CFG
    assert next_mode(DAMPING, -1, False, NONE, after, reason=TILT, elapsed=0.31) == \
        (LIE_DOWN, AFTER_FAULT)
    assert next_mode(DAMPING, -1, False, NONE, after, reason=TILT, elapsed=0.29) == \
        (DAMPING, -1)
    assert next_mode(DAMPING, -1, False, NONE, after, reason=ESTOP, elapsed=9.0) == \
        (DAMPING, -1)


def test_the_lying_pose_folds_every_leg_where_its_foot_is_within_its_limits(table1_model):
    from drake_qmpc.core.leg_kinematics import foot_positions, hip_pitch_positions_base, leg_ik
    from drake_qmpc.core.modes import lying_joints

    m = table1_model
    hips = hip_pitch_positions_base(m.geometry)

    def feet(q):
        return np.array(foot_positions(np.asarray(q, dtype=float), m.geometry))

    depths = hips[:, 2] - feet(m.q_nominal)[:, 2]
    # From a stance with one foot out to the side and one forward.
    p = feet(m.q_nominal)
    p[0, 1] += 0.03
    p[3, 0] += 0.04
    q0 = leg_ik(p, geom=m.geometry)[0]
    q = lying_joints(q0, m.geometry, 0.3, depths)
    assert np.all(q >= np.array(m.q_lower) - 1e-9) and np.all(q <= np.array(m.q_upper) + 1e-9)
    folded = feet(q)
    assert np.all(hips[:, 2] - folded[:, 2] < 0.5 * depths)  # folded up
    assert np.allclose(folded[:, :2], p[:, :2], atol=0.01)  # the feet not dragged
