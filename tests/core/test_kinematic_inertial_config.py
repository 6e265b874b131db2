"""The kinematic_inertial estimator's parameters (core/kinematic_inertial_config.py)."""

import pytest

from drake_qmpc.core.kinematic_inertial_config import KinematicInertialConfig


@pytest.mark.parametrize("field, value, message", [
    ("accel_noise", -1.0, "accel_noise must be >= 0"),
    ("kinematic_position_noise", 0.0, "kinematic_position_noise must be > 0"),
    ("schedule_confidence", 1.0, "schedule_confidence must be in (0, 1)"),
    ("contact_off", 0.9, "contact_off must be <= contact_on"),
    ("attitude_kp", "fast", "attitude_kp must be a finite number"),
    ("leg_gravity", 1, "leg_gravity must be true or false"),
])
def test_config_errors_name_the_field(field, value, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        KinematicInertialConfig(**{field: value}).validate()
