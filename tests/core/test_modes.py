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
