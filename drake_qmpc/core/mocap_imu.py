"""Motion capture fused with the IMU: the paper's experimental estimator (Sec. IV-A: "motion capture fused with an IMU", velocities low-pass filtered).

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

A tick (the fusion, the estimate, its feet in world) is one compiled kernel
(:mod:`drake_qmpc.core.jit`) over this module's plain-Python source; the quaternion
formulas are :mod:`drake_qmpc.core.so3`'s.
"""


from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.jit import njit, writable
from drake_qmpc.core.leg_kinematics import feet_in_world
from drake_qmpc.core.sensors import imu_in_base
from drake_qmpc.core.so3 import quat_exp, quat_log, quat_mul, quat_normalized, quat_rotate

#: Size of the fusion's state as a flat vector (:func:`fusion_initial`).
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


# -- the filter --------------------------------------------------------------------------

def fusion_initial(p, quat, velocity_var: float = 1e-4, position_var: float = 1e-6) -> list:
    """The filter's state at rest at a known pose: [quat (4), b_g (3), p (3), v (3),
    covariance (Ppp, Ppv, Pvv), last capture (7)] as a flat list."""
    q = quat_normalized(tuple(float(c) for c in quat))
    return [*q, 0.0, 0.0, 0.0, *map(float, p), 0.0, 0.0, 0.0,
            position_var, 0.0, velocity_var, *map(float, p), *q]


def fusion_params(*, dt: float, gravity_z: float, capture_period: float, latency: float,
                  cfg: MocapImuConfig, imu_rotation=None, imu_position=None) -> np.ndarray:
    """The kernel's parameter vector (:func:`fusion_step`'s keyword arguments; the IMU's
    pose on the base, R_BS and p_BS, None: the base frame)."""
    prm = np.zeros(_N_PRM)
    prm[_IMU_R:_IMU_R + 9] = np.eye(3).reshape(-1) if imu_rotation is None else \
        np.asarray(imu_rotation, dtype=float).reshape(9)
    prm[_IMU_P:_IMU_P + 3] = 0.0 if imu_position is None else imu_position
    prm[_DT], prm[_GZ], prm[_TM], prm[_LAT] = dt, gravity_z, capture_period, latency
    prm[_K_ATT], prm[_K_BIAS] = cfg.attitude_gain, cfg.gyro_bias_gain
    prm[_QA], prm[_R] = cfg.accel_noise ** 2, cfg.position_std ** 2
    return prm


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
        (the next state as an array, the angular velocity in the base frame with the
        bias removed).
    """
    prm = fusion_params(dt=dt, gravity_z=gravity_z, capture_period=capture_period,
                        latency=latency, cfg=cfg)
    f = _f64
    out, w_B = _fusion_kernel(writable(s), f(accel), f(gyro), f(mocap_pose), bool(mocap_valid), prm)
    return out, w_B


# Indices of the kernel's parameter vector.
_DT, _GZ, _TM, _LAT, _K_ATT, _K_BIAS, _QA, _R = range(8)
_IMU_R = 8  # R_BS, 9 row-major: the IMU's axes in the base frame
_IMU_P = _IMU_R + 9  # p_BS: its origin in the base frame [m]
_N_PRM = _IMU_P + 3


def _f64(v) -> np.ndarray:
    return np.asarray(v, dtype=np.float64)


def _fusion_kernel(s, accel, gyro, pose, valid, prm):
    """:func:`fusion_step` on arrays (compiled: :mod:`drake_qmpc.core.jit`)."""
    dt = prm[_DT]
    f_B, gyro = imu_in_base(
        accel, gyro, (prm[_IMU_R], prm[_IMU_R + 1], prm[_IMU_R + 2], prm[_IMU_R + 3],
                      prm[_IMU_R + 4], prm[_IMU_R + 5], prm[_IMU_R + 6], prm[_IMU_R + 7],
                      prm[_IMU_R + 8]), (prm[_IMU_P], prm[_IMU_P + 1], prm[_IMU_P + 2]))
    q = (s[0], s[1], s[2], s[3])
    bgx, bgy, bgz = s[4], s[5], s[6]
    px, py, pz, vx, vy, vz = s[7], s[8], s[9], s[10], s[11], s[12]
    Ppp, Ppv, Pvv = s[13], s[14], s[15]
    wx, wy, wz = gyro[0] - bgx, gyro[1] - bgy, gyro[2] - bgz
    # Predict.
    q = quat_normalized(quat_mul(q, quat_exp(wx * dt, wy * dt, wz * dt)))
    ax, ay, az = quat_rotate(q, f_B)
    az += prm[_GZ]
    h = 0.5 * dt * dt
    px, py, pz = px + vx * dt + ax * h, py + vy * dt + ay * h, pz + vz * dt + az * h
    vx, vy, vz = vx + ax * dt, vy + ay * dt, vz + az * dt
    qa = prm[_QA]
    Ppp, Ppv, Pvv = (Ppp + 2.0 * dt * Ppv + dt * dt * Pvv + qa * dt ** 3 / 3.0,
                     Ppv + dt * Pvv + qa * dt * dt / 2.0,
                     Pvv + qa * dt)
    out = s.copy()
    new = False
    if valid:
        for k in range(7):
            if pose[k] != s[16 + k]:
                new = True
    if new:
        for k in range(7):
            out[16 + k] = pose[k]
        qm = quat_normalized((pose[3], pose[4], pose[5], pose[6]))
        mx, my, mz = pose[0], pose[1], pose[2]
        latency = prm[_LAT]
        if latency > 0:
            mx, my, mz = mx + vx * latency, my + vy * latency, mz + vz * latency
            qm = quat_mul(qm, quat_exp(wx * latency, wy * latency, wz * latency))
        # Attitude: complementary correction and the gyro bias's integral.
        ex, ey, ez = quat_log(quat_mul((q[0], -q[1], -q[2], -q[3]), qm))
        k = prm[_K_ATT]
        q = quat_normalized(quat_mul(q, quat_exp(k * ex, k * ey, k * ez)))
        kb = prm[_K_BIAS] * prm[_TM]
        bgx, bgy, bgz = bgx - kb * ex, bgy - kb * ey, bgz - kb * ez
        # Position: the KF's update (one covariance for the three axes).
        S = Ppp + prm[_R]
        kp, kv = Ppp / S, Ppv / S
        ix, iy, iz = mx - px, my - py, mz - pz
        px, py, pz = px + kp * ix, py + kp * iy, pz + kp * iz
        vx, vy, vz = vx + kv * ix, vy + kv * iy, vz + kv * iz
        Ppp, Ppv, Pvv = (1.0 - kp) * Ppp, (1.0 - kp) * Ppv, Pvv - kv * Ppv
    out[0], out[1], out[2], out[3] = q
    out[4], out[5], out[6] = bgx, bgy, bgz
    out[7], out[8], out[9], out[10], out[11], out[12] = px, py, pz, vx, vy, vz
    out[13], out[14], out[15] = Ppp, Ppv, Pvv
    return out, (wx, wy, wz)


def _estimator_kernel(f, accel, gyro, pose, valid, joint_q, joint_v, prev, prm, alpha, lay,
                      fk, foot_radius, est, feet, f_next):
    """One tick of the mocap-IMU estimator (``systems.mocap_imu``): the fused state into
    ``f_next`` (returned; it may be ``f``), and into ``est`` the estimate (the layout of
    starts ``lay``: quat, p, q, w, v, qd; the encoders' joints, the velocities low-passed
    by ``alpha`` from ``prev``: none if it is empty) and into ``feet`` its contact points
    in world."""
    out, w_B = _fusion_kernel(f, accel, gyro, pose, valid, prm)
    i_quat, i_p, i_q, i_w, i_v, i_qd = lay[0], lay[1], lay[2], lay[3], lay[4], lay[5]
    q = (out[0], out[1], out[2], out[3])
    w_W = quat_rotate(q, w_B)
    for k in range(4):
        est[i_quat + k] = q[k]
    for k in range(3):
        est[i_p + k] = out[7 + k]
        est[i_w + k] = w_W[k]
        est[i_v + k] = out[10 + k]
    for k in range(12):
        est[i_q + k] = joint_q[k]
        est[i_qd + k] = joint_v[k]
    if prev.size > 0:
        for k in range(i_w, est.size):
            est[k] = prev[k] + alpha * (est[k] - prev[k])
    feet_in_world(q, (est[i_p], est[i_p + 1], est[i_p + 2]), est[i_q:i_q + 12], fk,
                  foot_radius, feet)
    for k in range(out.size):  # (f_next may be f: out is complete)
        f_next[k] = out[k]
    return f_next


def estimator_step(f, accel, gyro, mocap_pose, mocap_valid: bool, joint_q, joint_v,
                   previous, prm: np.ndarray, alpha: float, lay: np.ndarray,
                   fk: np.ndarray, foot_radius: float, estimate: np.ndarray,
                   feet: np.ndarray, fused: np.ndarray | None = None) -> np.ndarray:
    """One tick of the estimator (``systems.mocap_imu``): :func:`fusion_step` of the fused
    state ``f`` (returned, in ``fused`` if given: a discrete update's buffer, which may
    hold ``f`` itself), and the estimate into ``estimate`` (the state layout of block
    starts ``lay``, :func:`~drake_qmpc.core.layout.state_block_starts`): the fused pose,
    the encoders' joints, the velocities low-passed by ``alpha`` from ``previous`` (the
    last estimate; None: not filtered), and its feet's contact points in world into
    ``feet`` (as :func:`~drake_qmpc.core.estimation.contact_points_world`; ``fk``: the
    legs' constants ``np.array(geom._fk)``, ``foot_radius``: ``geom.foot_radius``). One
    call of the compiled kernel."""
    g = _f64
    f = writable(f)
    return _estimator_kernel(f, g(accel), g(gyro), g(mocap_pose), bool(mocap_valid),
                             g(joint_q), g(joint_v),
                             _EMPTY if previous is None else writable(previous),
                             prm, float(alpha), lay, fk, float(foot_radius), estimate, feet,
                             np.empty_like(f) if fused is None else fused)


_EMPTY = np.zeros(0)


_fusion_kernel = njit(_fusion_kernel)
_estimator_kernel = njit(_estimator_kernel)
