"""The fall criteria (core/fall.py)."""

import math

import numpy as np
import pytest

from drake_qmpc.core.fall import (
    FALL_REASONS,
    FallCriteria,
    describe_fall,
    fall_reason,
    is_fallen,
    tilt_of_quaternion,
)
from drake_qmpc.core.so3 import rotation_to_quat_wxyz, rpy_to_rotation

LEVEL = (1.0, 0.0, 0.0, 0.0)


def test_tilt_is_independent_of_yaw_and_of_the_quaternion_norm():
    for roll, pitch, yaw in [(0.3, 0.0, 1.0), (0.0, -0.4, -2.0), (0.2, 0.3, 0.5)]:
        q = rotation_to_quat_wxyz(rpy_to_rotation([roll, pitch, yaw]))
        expected = math.acos(math.cos(roll) * math.cos(pitch))
        assert tilt_of_quaternion(*(2.0 * q)) == pytest.approx(expected, abs=1e-12)
    assert math.isnan(tilt_of_quaternion(0.0, 0.0, 0.0, 0.0))


def test_each_criterion():
    c = FallCriteria(min_height_frac=0.6, max_tilt=1.0)
    kw = dict(nominal_height=0.3, criteria=c)
    assert not is_fallen(0.29, LEVEL, False, **kw)
    assert is_fallen(0.17, LEVEL, False, **kw)  # below 0.18 m
    assert is_fallen(0.29, LEVEL, True, **kw)  # the body on the ground
    tipped = rotation_to_quat_wxyz(rpy_to_rotation([1.1, 0.0, 0.0]))
    assert is_fallen(0.29, tipped, False, **kw)
    assert not is_fallen(0.29, tipped, False, nominal_height=0.3,
                         criteria=FallCriteria(max_tilt=1.2))
    assert is_fallen(np.nan, LEVEL, False, **kw)  # a non-finite state is a fall


def test_bad_criteria_named():
    with pytest.raises(ValueError, match="max_tilt"):
        FallCriteria(max_tilt=0.0).validate()
    with pytest.raises(ValueError, match="min_height_frac"):
        FallCriteria(min_height_frac=1.5).validate()


def test_the_reason_of_a_fall_is_named_with_its_value():
    kw = {"nominal_height": 0.3, "criteria": FallCriteria()}
    code, value = fall_reason(0.29, LEVEL, False, **kw)
    assert code == 0 and math.isnan(value)
    code, value = fall_reason(0.17, LEVEL, False, **kw)
    assert FALL_REASONS[code] == "height" and value == 0.17
    assert describe_fall(code, value, **kw) == \
        "base height 0.170 m below 0.6 of the stance height 0.300 m"
    assert FALL_REASONS[fall_reason(0.29, LEVEL, True, **kw)[0]] == "body_contact"
    assert FALL_REASONS[fall_reason(float("nan"), LEVEL, False, **kw)[0]] == "non_finite"
