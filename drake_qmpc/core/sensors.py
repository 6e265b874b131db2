"""Simulated sensors (pure numpy): their configuration in datasheet units, what the sensor
systems (:mod:`drake_qmpc.systems.sensors`) simulate.

The robot of Fig. 2 senses itself with an IMU on the base, joint encoders and joint torque
measurements; the paper's experiments add motion capture of the base pose. Each sensor here
has the error terms a datasheet gives for it:

- **IMU** (accelerometer and gyroscope, sampled at ``rate_hz``): white noise of a noise
  density ``N`` [(m/s^2)/sqrt(Hz), (rad/s)/sqrt(Hz)], a constant (turn-on, residual after
  calibration) bias ``b0`` [m/s^2, rad/s], and a bias random walk of density ``K``
  [(m/s^3)/sqrt(Hz), (rad/s^2)/sqrt(Hz)]. Sampled at period ``dt``, the discrete model is
  the usual one (e.g. Kalibr's IMU noise model)::

      y_k = u_k + b_k + (N / sqrt(dt)) n_k,      b_{k+1} = b_k + K sqrt(dt) m_k,  b_0 = b0

  with ``n_k, m_k`` standard normal. The defaults are those of a Bosch BMI088 (the IMU of
  many quadrupeds): accelerometer 175 ug/sqrt(Hz), gyroscope 0.014 (deg/s)/sqrt(Hz).
- **Joint encoders**: the angle quantized to ``counts_per_rev`` counts per revolution
  (rounding to the nearest count), plus white noise; the joint rate as a motor driver
  reports it, the true rate plus white noise.
- **Joint torques**: the applied torques plus white noise (and a constant bias).
- **Motion capture** of the base pose at ``rate_hz``, with white position and orientation
  noise, a latency, and dropouts (occlusions: a dropout starts at a capture with
  probability ``dropout_probability`` and lasts ``dropout_duration_s``).

The noise models themselves, the samples the sensor systems output, are
:mod:`drake_qmpc.core.sensor_noise`'s.
"""


import math
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.jit import jitable
from drake_qmpc.core.so3 import rpy_to_rotation

#: Standard gravity g_n [m/s^2]: the unit ``g`` of the IMU datasheets' accelerometer
#: figures (ug/sqrt(Hz), mg), not the simulated world's gravity
#: (:data:`drake_qmpc.core.constants.GRAVITY`).
STANDARD_GRAVITY = 9.80665


def _check_nonnegative(obj, names) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be >= 0, got {value}")


def _check_triple(obj, names) -> None:
    for name in names:
        value = getattr(obj, name)
        if len(value) != 3 or not all(math.isfinite(v) for v in value):
            raise ValueError(f"{name} must have 3 finite values, got {value}")


@dataclass
class ImuConfig:
    """An IMU on the base (accelerometer + gyroscope), in datasheet units."""

    # Sample rate [Hz] (the estimator's 500 Hz).
    rate_hz: float = 500.0
    # Accelerometer noise density [(m/s^2)/sqrt(Hz)] (BMI088: 175 ug/sqrt(Hz)).
    accel_noise_density: float = 175e-6 * STANDARD_GRAVITY
    # Accelerometer bias random walk [(m/s^3)/sqrt(Hz)].
    accel_bias_random_walk: float = 2e-4
    # Constant accelerometer bias in the IMU frame [m/s^2] (~2-3 mg left after a
    # calibration; the BMI088's uncalibrated zero-g offset is up to 20 mg).
    accel_bias: list[float] = field(default_factory=lambda: [0.02, -0.02, 0.03])
    # Gyroscope noise density [(rad/s)/sqrt(Hz)] (BMI088: 0.014 (deg/s)/sqrt(Hz)).
    gyro_noise_density: float = math.radians(0.014)
    # Gyroscope bias random walk [(rad/s^2)/sqrt(Hz)] (bias instability ~2 deg/h).
    gyro_bias_random_walk: float = 2e-5
    # Constant gyroscope bias in the IMU frame [rad/s] (~0.05 deg/s after a still
    # calibration at start-up).
    gyro_bias: list[float] = field(default_factory=lambda: [0.001, -0.0008, 0.0005])
    # Where the IMU sits: its origin [m] and its axes' roll, pitch, yaw [rad] in the robot's
    # IMU frame (its robot YAML's imu_frame, e.g. Go1's imu_link, 6.7 cm right of the
    # base's origin; the base frame if it names none): zero puts it there. The readings
    # are in the IMU's frame, at its origin; the estimators rotate them to the base and
    # remove the offset's centripetal acceleration (imu_in_base).
    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    _NONNEG = ("accel_noise_density", "accel_bias_random_walk", "gyro_noise_density",
               "gyro_bias_random_walk")

    def validate(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")
        _check_nonnegative(self, self._NONNEG)
        _check_triple(self, ("accel_bias", "gyro_bias", "position", "rpy"))

    def rotation(self) -> np.ndarray:
        """R_IS (3, 3): the IMU's axes in the frame it is placed in."""
        return rpy_to_rotation(np.asarray(self.rpy, dtype=float))

    def pose_in_base(self, model=None) -> tuple[np.ndarray, np.ndarray]:
        """(R_BS (3, 3), p_BS (3,)): the IMU in the base frame, ``position`` and ``rpy``
        taken in the robot's IMU frame (``model.imu_rotation_B``, ``imu_position_B``: its
        robot YAML's ``imu_frame``; the base frame without a model)."""
        R_IS, p_IS = self.rotation(), np.asarray(self.position, dtype=float)
        if model is None:
            return R_IS, p_IS
        R_BI = np.asarray(model.imu_rotation_B, dtype=float).reshape(3, 3)
        return R_BI @ R_IS, np.asarray(model.imu_position_B, dtype=float) + R_BI @ p_IS

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz


@dataclass
class EncoderConfig:
    """Joint encoders (angles) and the drivers' joint rates."""

    # Counts per revolution of the joint angle (14 bit: 16384); 0 = no quantization.
    counts_per_rev: int = 16384
    # White noise on the angle [rad] and on the rate [rad/s] (standard deviations).
    position_noise: float = 1e-4
    velocity_noise: float = 0.02

    def validate(self) -> None:
        if not (isinstance(self.counts_per_rev, int) and self.counts_per_rev >= 0):
            raise ValueError(f"counts_per_rev must be an integer >= 0, got "
                             f"{self.counts_per_rev}")
        _check_nonnegative(self, ("position_noise", "velocity_noise"))


@dataclass
class TorqueSensorConfig:
    """Joint torque measurement (e.g. from the motor currents)."""

    # White noise [N m] (standard deviation) and a constant bias [N m] on every joint.
    noise: float = 0.1
    bias: float = 0.0

    def validate(self) -> None:
        _check_nonnegative(self, ("noise",))
        if not math.isfinite(self.bias):
            raise ValueError(f"bias must be finite, got {self.bias}")


@dataclass
class MocapConfig:
    """Motion capture of the base pose (the paper's experiments)."""

    # Capture rate [Hz].
    rate_hz: float = 120.0
    # Latency from capture to the estimator [s].
    latency_s: float = 0.005
    # White noise: position [m], orientation (a rotation vector) [rad].
    position_noise: float = 0.0005
    orientation_noise: float = 0.002
    # Occlusions: probability that a dropout starts at a capture, and its length [s].
    dropout_probability: float = 0.005
    dropout_duration_s: float = 0.05

    def validate(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")
        _check_nonnegative(self, ("latency_s", "position_noise", "orientation_noise",
                                  "dropout_duration_s"))
        if not 0 <= self.dropout_probability < 1:
            raise ValueError(f"dropout_probability must be in [0, 1), got "
                             f"{self.dropout_probability}")

    @property
    def period(self) -> float:
        return 1.0 / self.rate_hz


@dataclass
class SensorsConfig:
    """The simulated sensors of the robot (used by the estimators that read sensors:
    ``estimator.kind`` ``mocap_imu`` and ``kinematic_inertial``)."""

    imu: ImuConfig = field(default_factory=ImuConfig)
    encoders: EncoderConfig = field(default_factory=EncoderConfig)
    torque: TorqueSensorConfig = field(default_factory=TorqueSensorConfig)
    mocap: MocapConfig = field(default_factory=MocapConfig)
    # Seed of every sensor's noise.
    seed: int = 0

    def validate(self) -> None:
        for name in ("imu", "encoders", "torque", "mocap"):
            try:
                getattr(self, name).validate()
            except ValueError as err:
                raise ValueError(f"{name}.{err}") from err
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise ValueError(f"seed must be an integer >= 0, got {self.seed}")


@dataclass
class LatencyConfig:
    """Delays in the loop [s], realized as delay lines in the Context at the plant's time
    step: whole numbers of steps (a scenario refuses others, ``Scenario.validate``).

    ``sensing``: from the robot to the estimator (every onboard sensor, or the true state
    of the ``truth`` estimator; motion capture has its own ``sensors.mocap.latency_s``).
    ``actuation``: from the torque controller to the motors.
    """

    sensing: float = 0.0
    actuation: float = 0.0

    def validate(self) -> None:
        _check_nonnegative(self, ("sensing", "actuation"))


def delay_steps(latency: float, step: float) -> int:
    """Whole steps of ``step`` [s] nearest to ``latency`` [s]."""
    return int(round(latency / step)) if latency > 0 else 0


@jitable
def imu_in_base(accel, gyro, R_BS, p_BS):
    """The IMU's readings (specific force ``accel`` and angular velocity ``gyro``, 3 each,
    in its frame S at its origin) as the base's at the base origin, in the base frame B:
    ``w_B = R_BS w_S`` and ``f_B = R_BS f_S - w_B x (w_B x p_BS)`` (a rigid body: the
    sensor's point accelerates by the offset's centripetal term more than the origin; its
    angular-acceleration term ``dw/dt x p_BS`` is left out, as a gyro cannot measure it
    within one sample). ``R_BS``: 9 floats row-major, ``p_BS``: 3. On floats; compiled
    into the estimators' kernels (:mod:`drake_qmpc.core.jit`)."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R_BS
    px, py, pz = p_BS
    wx = r0 * gyro[0] + r1 * gyro[1] + r2 * gyro[2]
    wy = r3 * gyro[0] + r4 * gyro[1] + r5 * gyro[2]
    wz = r6 * gyro[0] + r7 * gyro[1] + r8 * gyro[2]
    fx = r0 * accel[0] + r1 * accel[1] + r2 * accel[2]
    fy = r3 * accel[0] + r4 * accel[1] + r5 * accel[2]
    fz = r6 * accel[0] + r7 * accel[1] + r8 * accel[2]
    # c = w x (w x p)
    ux, uy, uz = wy * pz - wz * py, wz * px - wx * pz, wx * py - wy * px
    cx, cy, cz = wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux
    return (fx - cx, fy - cy, fz - cz), (wx, wy, wz)
