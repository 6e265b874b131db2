"""The sensors' configurations (core/sensors.py): bad values name the field, latencies
round to whole steps; the IMU's readings moved to the base."""

import numpy as np
import pytest

from drake_qmpc.core.sensors import LatencyConfig, SensorsConfig, delay_steps, imu_in_base
from drake_qmpc.core.so3 import rpy_to_rotation


@pytest.mark.parametrize(("section", "field", "value", "message"), [
    ("imu", "accel_noise_density", -1e-3, "imu.accel_noise_density must be >= 0"),
    ("imu", "gyro_bias_random_walk", -1.0, "imu.gyro_bias_random_walk must be >= 0"),
    ("encoders", "counts_per_rev", -5, "encoders.counts_per_rev"),
    ("mocap", "latency_s", -0.01, "mocap.latency_s must be >= 0"),
    ("mocap", "dropout_probability", 1.5, "mocap.dropout_probability"),
])
def test_bad_sensor_values_name_the_field(section, field, value, message):
    cfg = SensorsConfig()
    setattr(getattr(cfg, section), field, value)
    with pytest.raises(ValueError, match=message.replace(".", r"\.")):
        cfg.validate()


def test_latency_is_nonnegative_and_rounds_to_steps():
    with pytest.raises(ValueError, match="sensing must be >= 0"):
        LatencyConfig(sensing=-0.001).validate()
    assert delay_steps(0.0, 0.001) == 0 and delay_steps(0.0024, 0.001) == 2


def test_imu_in_base_removes_the_offsets_centripetal_acceleration():
    rng = np.random.default_rng(8)
    for _ in range(20):
        R_BS = rpy_to_rotation(rng.uniform(-np.pi, np.pi, 3))
        p = rng.uniform(-0.2, 0.2, 3)
        w, f_origin = rng.uniform(-3, 3, 3), rng.uniform(-20, 20, 3)
        # A rigid body without angular acceleration: the IMU's point moves by w x (w x p)
        # more than the origin.
        f_S = R_BS.T @ (f_origin + np.cross(w, np.cross(w, p)))
        f, g = imu_in_base(f_S, R_BS.T @ w, tuple(R_BS.reshape(-1)), tuple(p))
        np.testing.assert_allclose(g, w, atol=1e-12)
        np.testing.assert_allclose(f, f_origin, atol=1e-12)
