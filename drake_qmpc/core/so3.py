"""SO(3) helpers: hat/vee, exponential and logarithm maps, roll-pitch-yaw.

Numpy (and Drake's ``RotationMatrix`` for the matrix-to-quaternion conversion). The
exponential coordinates are those of the paper's Eqs. (13)-(17):
``R_k = exp(hat(theta)) R_{k-1}``. Roll-pitch-yaw follow Drake's ``RollPitchYaw``
convention, ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RotationMatrix

from drake_qmpc.core.jit import jitable

_SMALL = 1e-8


@jitable
def quat_to_rotation_floats(quat_wxyz) -> tuple[float, ...]:
    """Row-major rotation matrix (9 floats) of a (not necessarily unit) quaternion
    [w, x, y, z] of floats; NaN for the zero quaternion. On plain floats: it runs several
    times per 2 ms tick."""
    w, x, y, z = quat_wxyz
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n if n > 0.0 else math.nan
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz = s * x * y, s * x * z, s * y * z
    wx, wy, wz = s * w * x, s * w * y, s * w * z
    return (1.0 - (yy + zz), xy - wz, xz + wy,
            xy + wz, 1.0 - (xx + zz), yz - wx,
            xz - wy, yz + wx, 1.0 - (xx + yy))


@jitable
def quat_mul(a, b):
    """The product ``a (x) b`` of two quaternions (w, x, y, z) of floats."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


@jitable
def quat_exp(rx: float, ry: float, rz: float):
    """The unit quaternion (w, x, y, z) of the rotation vector (rx, ry, rz) [rad]."""
    th = math.sqrt(rx * rx + ry * ry + rz * rz)
    if th < 1e-12:
        return (1.0, 0.5 * rx, 0.5 * ry, 0.5 * rz)
    s = math.sin(0.5 * th) / th
    return (math.cos(0.5 * th), s * rx, s * ry, s * rz)


@jitable
def quat_log(q):
    """The rotation vector [rad] of a unit quaternion (w, x, y, z) (the shorter way
    round)."""
    w, x, y, z = q
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    if n < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    s = 2.0 * math.atan2(n, w) / n
    return (s * x, s * y, s * z)


@jitable
def quat_normalized(q):
    """The quaternion (w, x, y, z) scaled to unit norm."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


@jitable
def quat_rotate(q, v):
    """``R(q) v`` for a unit quaternion q (w, x, y, z) and a 3-vector v, on floats."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 (q_vec x v); v' = v + w t + q_vec x t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


def hat(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrix of a 3-vector, ``hat(a) @ b == cross(a, b)``.

    Args:
        v: (3,) vector.

    Returns:
        (3, 3) skew-symmetric matrix (the paper's ``^`` operator).
    """
    # One product with the Levi-Civita symbol (exact: its entries are 0 and +-1), which
    # costs a third of building the matrix from its entries (it runs in the 100 Hz MPC).
    if type(v) is not np.ndarray or v.shape != (3,) or v.dtype != np.float64:
        v = np.asarray(v, dtype=float).reshape(3)
    return (v @ _LEVI_CIVITA).reshape(3, 3)


# _LEVI_CIVITA[s] = hat(e_s), flattened: hat(v) = sum_s v_s hat(e_s).
_LEVI_CIVITA = np.array([[0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
                         [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0],
                         [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
_LEVI_CIVITA.setflags(write=False)


def vee(S: np.ndarray) -> np.ndarray:
    """Inverse of :func:`hat`; takes the skew-symmetric part of a (3, 3) matrix."""
    S = np.asarray(S, dtype=float)
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def exp_so3(theta: np.ndarray) -> np.ndarray:
    """Rodrigues' formula: rotation matrix ``exp(hat(theta))`` (Eq. (13) summed in closed form).

    Args:
        theta: (3,) exponential coordinates [rad].

    Returns:
        (3, 3) rotation matrix.
    """
    theta = np.asarray(theta, dtype=float).reshape(3)
    angle = float(np.linalg.norm(theta))
    K = hat(theta)
    if angle < 1e-4:
        # Taylor series; accurate to ~1e-17 at this angle.
        a = 1.0 - angle**2 / 6.0 + angle**4 / 120.0
        b = 0.5 - angle**2 / 24.0 + angle**4 / 720.0
    else:
        a = np.sin(angle) / angle
        b = (1.0 - np.cos(angle)) / angle**2
    return np.eye(3) + a * K + b * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Exponential coordinates of a rotation matrix, the inverse of :func:`exp_so3`; of one
    rotation or of a stack of them (:func:`log_so3_floats` of each).

    Args:
        R: (3, 3) rotation matrix, or (..., 3, 3) rotation matrices.

    Returns:
        (3,) vector theta with ``|theta| <= pi`` (or (..., 3), one per rotation).
    """
    R = np.asarray(R, dtype=float)
    flat = R.reshape(-1, 9).tolist()
    out = np.empty((len(flat), 3))
    for i, r in enumerate(flat):
        out[i] = log_so3_floats(r)
    return out.reshape(R.shape[:-2] + (3,))


@jitable
def log_so3_floats(r):
    """Exponential coordinates (3 floats, ``|theta| <= pi``) of one rotation matrix given
    as 9 floats, row-major; the formula of :func:`log_so3` and of the MPC's reference.

    Robust near the identity (series expansion) and near an angle of pi (axis taken
    from the symmetric part of R), the two places where the textbook formula loses
    precision. NaN in, NaN out.
    """
    c = 0.5 * (r[0] + r[4] + r[8] - 1.0)
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    angle = math.acos(c)
    # vee(R) = sin(angle) * axis.
    wx, wy, wz = 0.5 * (r[7] - r[5]), 0.5 * (r[2] - r[6]), 0.5 * (r[3] - r[1])
    if math.pi - angle <= 1e-3:
        # Near pi: R + R^T = 2 cos I + 2 (1 - cos) a a^T, so read the axis off the
        # largest diagonal entry of B = (R + I) / 2 ~ a a^T, and its sign off vee(R).
        i = 0
        if r[4] > r[0]:
            i = 1
        if r[8] > r[4 * i]:
            i = 2
        # Column i of the symmetric part of B.
        ax = 0.25 * (r[i] + r[3 * i]) + (0.5 if i == 0 else 0.0)
        ay = 0.25 * (r[3 + i] + r[3 * i + 1]) + (0.5 if i == 1 else 0.0)
        az = 0.25 * (r[6 + i] + r[3 * i + 2]) + (0.5 if i == 2 else 0.0)
        bii = ax if i == 0 else (ay if i == 1 else az)
        scale = 1.0 / math.sqrt(max(bii, _SMALL))
        ax, ay, az = ax * scale, ay * scale, az * scale
        norm = math.sqrt(ax * ax + ay * ay + az * az)
        if ax * wx + ay * wy + az * wz < 0.0:
            norm = -norm
        return (ax / norm * angle, ay / norm * angle, az / norm * angle)
    if angle < 1e-4:
        scale = 1.0 + angle * angle / 6.0
    else:
        scale = angle / math.sin(angle)
    return (wx * scale, wy * scale, wz * scale)


def rot_z(a: float) -> np.ndarray:
    """Rotation by angle ``a`` [rad] about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rpy_to_rotation(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix from roll-pitch-yaw, ``Rz(yaw) Ry(pitch) Rx(roll)`` (Drake's convention).

    Args:
        rpy: (3,) roll, pitch, yaw [rad], or (K, 3) for K rotations.

    Returns:
        (3, 3), or (K, 3, 3).
    """
    rpy = _triples("rpy", rpy)
    cos, sin = np.cos(rpy), np.sin(rpy)
    cr, cp, cy = cos[..., 0], cos[..., 1], cos[..., 2]
    sr, sp, sy = sin[..., 0], sin[..., 1], sin[..., 2]
    R = np.empty(rpy.shape[:-1] + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def rotation_to_rpy(R: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw of a rotation matrix (inverse of :func:`rpy_to_rotation`).

    Pitch is in [-pi/2, pi/2]; at the gimbal-lock singularity roll is set to zero.

    Returns:
        (3,) roll, pitch, yaw [rad].
    """
    R = np.asarray(R, dtype=float)
    pitch = float(np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])))
    if np.hypot(R[0, 0], R[1, 0]) < 1e-9:
        roll = 0.0
        yaw = float(np.arctan2(-R[0, 1], R[1, 1]))
    else:
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    return np.array([roll, pitch, yaw])


def rpy_rates_to_angular_velocity(rpy: np.ndarray, rpy_dot: np.ndarray) -> np.ndarray:
    """World-frame angular velocity ``w_WB_W`` from roll-pitch-yaw and their time derivatives.

    Args:
        rpy: (3,) roll, pitch, yaw [rad], or (K, 3).
        rpy_dot: their rates [rad/s], the same shape.

    Returns:
        (3,) or (K, 3) angular velocity expressed in the world frame [rad/s].
    """
    rpy, rpy_dot = _triples("rpy", rpy), _triples("rpy_dot", rpy_dot)
    p, y = rpy[..., 1], rpy[..., 2]
    rd, pd, yd = rpy_dot[..., 0], rpy_dot[..., 1], rpy_dot[..., 2]
    # w = yd z + pd Rz(y) y + rd Rz(y) Ry(p) x
    cp, sp = np.cos(p), np.sin(p)
    cy, sy = np.cos(y), np.sin(y)
    return np.stack([rd * cp * cy - pd * sy, rd * cp * sy + pd * cy, yd - rd * sp], axis=-1)


def _triples(name: str, a) -> np.ndarray:
    """``a`` as a float array of shape (3,) or (K, 3)."""
    a = np.asarray(a, dtype=float)
    if a.ndim not in (1, 2) or a.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (K, 3), got {a.shape}")
    return a


def wrap_angle(a):
    """Angle(s) wrapped to [-pi, pi) [rad]: a float for a float, else an array."""
    if isinstance(a, float):
        return wrap_angle_float(a)
    return (np.asarray(a) + math.pi) % (2.0 * math.pi) - math.pi


@jitable
def wrap_angle_float(a: float) -> float:
    """A float angle wrapped to [-pi, pi) [rad] (the 500 Hz leg inverse kinematics)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def quat_wxyz_to_rotation(q) -> np.ndarray:
    """Rotation matrix (3, 3) of a (not necessarily unit) quaternion [w, x, y, z]."""
    return np.array(quat_to_rotation_floats(np.asarray(q, dtype=float).tolist())).reshape(3, 3)


def rotation_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] with w >= 0 of a rotation matrix."""
    q = RotationMatrix(np.asarray(R, dtype=float)).ToQuaternion().wxyz()
    return q if q[0] >= 0 else -q
