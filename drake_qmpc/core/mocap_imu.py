"""Motion capture fused with the IMU (pure Python floats): the paper's experimental
estimator (Sec. IV-A: "motion capture fused with an IMU", velocities low-pass filtered).

Every IMU sample (500 Hz):

1. **Attitude.** The orientation is integrated with the bias-corrected gyroscope,
   ``q <- q (x) exp(dt (w_meas - b_g) / 2)``. At each new motion-capture sample, a
   complementary (Mahony-type) correction pulls it toward the captured orientation:
   with ``e = log(q^-1 (x) q_m)`` (body frame), ``q <- q (x) exp(k_att e / 2)`` and the gyro
   bias integrates the error, ``b_g <- b_g - k_bias e T_m``.
2. **Position and velocity.** A linear Kalman filter per axis on ``[p, v]`` with the world
   acceleration ``a_W = R_WB f_B + g`` as its input (white process noise of density
   ``accel_noise``) and the captured position as its measurement (standard deviation
   ``position_std``). The three axes share one covariance (the same model and noise).
3. **Latency.** The captured pose is from ``latency`` seconds ago; it is carried forward
   to now with the current velocity and angular velocity before it is used.

The velocities then go through the first-order low-pass of the estimator
(:func:`drake_qmpc.core.estimation.low_pass_gain`).
"""


import math
from dataclasses import dataclass

#: Size of :class:`FusionState` as a flat vector.
FUSION_SIZE = 4 + 3 + 3 + 3 + 3 + 7


@dataclass
class MocapImuConfig:
    """Gains of the mocap-IMU fusion (``estimator.mocap_imu``)."""

    # Complementary attitude gain per motion-capture sample, in (0, 1].
    attitude_gain: float = 0.15
    # Gyro bias integral gain [1/s^2 per rad of error per capture period].
    gyro_bias_gain: float = 0.5
    # Process noise of the KF: white acceleration density [(m/s^2)/sqrt(Hz)] (the IMU's
    # noise, its bias and the model's errors).
    accel_noise: float = 0.2
    # Measurement noise of the captured position [m] (standard deviation).
    position_std: float = 0.001
    # Carry the captured pose forward by the motion capture's latency
    # (sensors.mocap.latency_s), as a real system that knows its latency does.
    compensate_latency: bool = True

    def validate(self) -> None:
        if not 0 < self.attitude_gain <= 1:
            raise ValueError(f"attitude_gain must be in (0, 1], got {self.attitude_gain}")
        for name in ("gyro_bias_gain", "accel_noise"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.position_std > 0:
            raise ValueError(f"position_std must be > 0, got {self.position_std}")


# -- quaternions on floats (w, x, y, z) ----------------------------------------------------

def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_exp(rx: float, ry: float, rz: float):
    """The unit quaternion of the rotation vector (rx, ry, rz) [rad]."""
    th = math.sqrt(rx * rx + ry * ry + rz * rz)
    if th < 1e-12:
        return (1.0, 0.5 * rx, 0.5 * ry, 0.5 * rz)
    s = math.sin(0.5 * th) / th
    return (math.cos(0.5 * th), s * rx, s * ry, s * rz)


def quat_log(q):
    """The rotation vector [rad] of a unit quaternion (the shorter way round)."""
    w, x, y, z = q
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    s = 2.0 * math.atan2(n, w) / n
    return (s * x, s * y, s * z)


def quat_normalized(q):
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def rotate(q, v):
    """R(q) v for a unit quaternion q."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 (q_vec x v); v' = v + w t + q_vec x t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


# -- the filter --------------------------------------------------------------------------

def fusion_initial(p, quat, velocity_var: float = 1e-4, position_var: float = 1e-6) -> list:
    """The filter's state at rest at a known pose: [quat (4), b_g (3), p (3), v (3),
    covariance (Ppp, Ppv, Pvv), last capture (7)] as a flat list."""
    q = quat_normalized(tuple(float(c) for c in quat))
    return [*q, 0.0, 0.0, 0.0, *map(float, p), 0.0, 0.0, 0.0,
            position_var, 0.0, velocity_var, *map(float, p), *q]


def fusion_step(s, accel, gyro, mocap_pose, mocap_valid: bool, *, dt: float,
                gravity_z: float, capture_period: float, latency: float,
                cfg: MocapImuConfig):
    """One IMU sample of the filter.

    Args:
        s: the state (:func:`fusion_initial`'s layout).
        accel: specific force in the base frame [m/s^2]; gyro: angular velocity in the
            base frame [rad/s].
        mocap_pose: the latest released capture [x, y, z, qw, qx, qy, qz]; a new one is
            told from the last by its value (noise makes two captures differ).
        mocap_valid: whether it is valid.
        dt: the IMU's period [s]; gravity_z: g along world z (-9.81); capture_period:
            the motion capture's period [s]; latency: its latency [s] (0: none assumed).

    Returns:
        (the next state, the angular velocity in the base frame with the bias removed).
    """
    q = (s[0], s[1], s[2], s[3])
    bgx, bgy, bgz = s[4], s[5], s[6]
    px, py, pz, vx, vy, vz = s[7], s[8], s[9], s[10], s[11], s[12]
    Ppp, Ppv, Pvv = s[13], s[14], s[15]
    last = s[16:23]
    wx, wy, wz = gyro[0] - bgx, gyro[1] - bgy, gyro[2] - bgz
    # Predict.
    q = quat_normalized(quat_mul(q, quat_exp(wx * dt, wy * dt, wz * dt)))
    ax, ay, az = rotate(q, accel)
    az += gravity_z
    h = 0.5 * dt * dt
    px, py, pz = px + vx * dt + ax * h, py + vy * dt + ay * h, pz + vz * dt + az * h
    vx, vy, vz = vx + ax * dt, vy + ay * dt, vz + az * dt
    qa = cfg.accel_noise * cfg.accel_noise
    Ppp, Ppv, Pvv = (Ppp + 2.0 * dt * Ppv + dt * dt * Pvv + qa * dt ** 3 / 3.0,
                     Ppv + dt * Pvv + qa * dt * dt / 2.0,
                     Pvv + qa * dt)
    m = [float(c) for c in mocap_pose]
    if mocap_valid and m != list(last):
        last = m
        qm = quat_normalized((m[3], m[4], m[5], m[6]))
        mx, my, mz = m[0], m[1], m[2]
        if latency > 0:
            mx, my, mz = mx + vx * latency, my + vy * latency, mz + vz * latency
            qm = quat_mul(qm, quat_exp(wx * latency, wy * latency, wz * latency))
        # Attitude: complementary correction and the gyro bias's integral.
        ex, ey, ez = quat_log(quat_mul((q[0], -q[1], -q[2], -q[3]), qm))
        k = cfg.attitude_gain
        q = quat_normalized(quat_mul(q, quat_exp(k * ex, k * ey, k * ez)))
        kb = cfg.gyro_bias_gain * capture_period
        bgx, bgy, bgz = bgx - kb * ex, bgy - kb * ey, bgz - kb * ez
        # Position: the KF's update (one covariance for the three axes).
        S = Ppp + cfg.position_std ** 2
        kp, kv = Ppp / S, Ppv / S
        ix, iy, iz = mx - px, my - py, mz - pz
        px, py, pz = px + kp * ix, py + kp * iy, pz + kp * iz
        vx, vy, vz = vx + kv * ix, vy + kv * iy, vz + kv * iz
        Ppp, Ppv, Pvv = (1.0 - kp) * Ppp, (1.0 - kp) * Ppv, Pvv - kv * Ppv
    out = [*q, bgx, bgy, bgz, px, py, pz, vx, vy, vz, Ppp, Ppv, Pvv, *last]
    return out, (wx, wy, wz)
