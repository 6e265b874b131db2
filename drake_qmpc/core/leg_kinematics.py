"""Analytic kinematics of the quadruped's 3-DoF legs, in the base frame B.

Pure Python and numpy; the numbers in :class:`LegGeometry` equal those of
``models/quadruped.urdf`` (``tests/core/test_leg_kinematics.py`` checks this against the
Drake plant).

Each leg is an abduction/adduction joint about +x at the hip ``p_BH``, then, offset by
``(0, s * abad_to_hip, 0)`` (``s = +1`` for left legs, ``-1`` for right ones), a hip-pitch
joint about +y, a thigh of length ``l_thigh`` along -z, a knee about +y, and a calf of
length ``l_calf`` along -z ending at the foot sphere's center. With zero angles the leg
points straight down; a positive hip pitch swings the foot backward (-x). Per leg::

    p_BF = p_BH + Rx(q_abad) @ (
        [0, s * abad_to_hip, 0]
        + Ry(q_hip) @ [0, 0, -l_thigh]
        + Ry(q_hip + q_knee) @ [0, 0, -l_calf])

Angles are ordered ``q_leg = [abad, hip_pitch, knee]``; all-legs vectors stack the legs in
the order of :data:`LEG_NAMES`.

Three operations, on all four legs at once:

* :func:`foot_positions`: forward kinematics, 12 angles -> 4 foot centers (x, y, z);
* :func:`foot_positions_and_jacobians`: the same and the four legs' 3x3 Jacobians;
* :func:`leg_ik`: inverse kinematics, 4 foot centers -> 12 angles, and with foot
  velocities the joint velocities by damped least squares.

They take arrays or lists and return plain Python floats (tuples and lists; wrap them in
``np.array`` for arrays): they run at 500 Hz in the leg references, the joint torques and
the estimator, which compute on floats, and with 3 numbers per leg numpy's ~1 us per call
outweighs the arithmetic (measured: IK of four legs 34 us vectorized, 6 us on floats;
returning arrays would add ~12 us a tick, ~2 % of the closed loop). A matrix is its 9
entries row-major, as :func:`~drake_qmpc.core.so3.quat_to_rotation_floats` gives it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from drake_qmpc.core.so3 import wrap_angle

#: Leg order used everywhere (x forward, y left, z up): front-left, front-right, rear-left,
#: rear-right.
LEG_NAMES: tuple[str, str, str, str] = ("FL", "FR", "RL", "RR")

#: Vertical distance from the hip-pitch joint down to the foot center in the nominal
#: stance [m].
NOMINAL_HIP_TO_FOOT: float = 0.28

#: Base height above flat ground in the nominal stance, feet just touching [m]
#: (hip-pitch joints lie in the base's z = 0 plane: 0.28 + foot radius 0.02).
NOMINAL_BASE_HEIGHT: float = 0.30

#: Damping of the joint-velocity least squares of :func:`leg_ik` [m^2].
DLS_DAMPING: float = 1e-4

#: A point (x, y, z) and a 3x3 matrix (9 entries, row-major), on floats.
Vec3 = tuple[float, float, float]
Mat3 = tuple[float, float, float, float, float, float, float, float, float]

_FAR_TARGET = 10.0  # IK targets farther than this from the hip are shrunk to it [m].


@dataclass(frozen=True)
class LegGeometry:
    """Kinematic parameters of the four legs (defaults equal ``models/quadruped.urdf``).

    Stored as tuples so that the dataclass stays hashable; the properties return arrays.
    """

    # Abad joint positions p_BH in the base frame, rows in LEG_NAMES order [m], (4, 3).
    hip_positions: tuple[tuple[float, float, float], ...] = (
        (0.19, 0.07, 0.0),
        (0.19, -0.07, 0.0),
        (-0.19, 0.07, 0.0),
        (-0.19, -0.07, 0.0),
    )
    # Signed y offset from the abad joint to the hip-pitch joint, per leg [m], (4,).
    abad_to_hip: tuple[float, float, float, float] = (0.08, -0.08, 0.08, -0.08)
    # Thigh length, hip-pitch joint to knee joint [m].
    l_thigh: float = 0.22
    # Calf length, knee joint to foot-sphere center [m].
    l_calf: float = 0.22
    # Foot sphere radius [m]; the contact point lies this far below the foot center.
    foot_radius: float = 0.02
    # Lower joint limits [abad, hip_pitch, knee] [rad], same for every leg.
    q_lower: tuple[float, float, float] = (-0.8, -1.5, -2.7)
    # Upper joint limits [abad, hip_pitch, knee] [rad], same for every leg.
    q_upper: tuple[float, float, float] = (0.8, 3.0, -0.5)

    @property
    def p_BH(self) -> np.ndarray:
        """(4, 3) abad joint positions in the base frame [m]."""
        return np.array(self.hip_positions, dtype=float)

    @property
    def q_lower_all(self) -> np.ndarray:
        """(12,) lower joint limits of all legs in leg order [rad]."""
        return np.tile(np.array(self.q_lower, dtype=float), 4)

    @property
    def q_upper_all(self) -> np.ndarray:
        """(12,) upper joint limits of all legs in leg order [rad]."""
        return np.tile(np.array(self.q_upper, dtype=float), 4)


DEFAULT_GEOMETRY = LegGeometry()


def foot_positions(q12, geom: LegGeometry = DEFAULT_GEOMETRY) -> list[Vec3]:
    """Forward kinematics: the foot-sphere centers ``p_BF`` of all legs in the base frame.

    Args:
        q12: (12,) joint angles in leg order [rad] (an array or a list).
        geom: leg geometry.

    Returns:
        Four (x, y, z) foot centers in :data:`LEG_NAMES` order [m]: ``np.array`` of it is
        (4, 3).
    """
    q, c = _joint_angles(q12), _consts(geom)
    return [_fk_jac(q[3 * i], q[3 * i + 1], q[3 * i + 2], i, c, False)[0] for i in range(4)]


def foot_positions_and_jacobians(q12, geom: LegGeometry = DEFAULT_GEOMETRY
                                 ) -> tuple[list[Vec3], list[Mat3]]:
    """:func:`foot_positions` and the translational Jacobians ``J_i = d p_BF_i / d q_leg_i``.

    With the base fixed, ``v_BF_B = J_i @ qdot_leg``; the joint torques that make foot i
    push on the ground with force ``f`` (expressed in B) are ``tau = J_i^T f``.

    Args:
        q12: (12,) joint angles in leg order [rad] (an array or a list).
        geom: leg geometry.

    Returns:
        The four foot centers (as :func:`foot_positions`) [m] and the four Jacobians, each
        its 9 entries row-major [m/rad] (``np.array(J).reshape(4, 3, 3)``; column j of
        ``J_i`` is the derivative with respect to leg i's joint j).
    """
    q, c = _joint_angles(q12), _consts(geom)
    legs = [_fk_jac(q[3 * i], q[3 * i + 1], q[3 * i + 2], i, c, True) for i in range(4)]
    return [p for p, _ in legs], [J for _, J in legs]


def leg_ik(p_feet, v_feet=None, *, damping: float = DLS_DAMPING,
           geom: LegGeometry = DEFAULT_GEOMETRY) -> tuple[list[float], list[float] | None]:
    """Analytic inverse kinematics of all legs, knee-backward branch (``q_knee < 0``), and
    the joint velocities that move the feet at ``v_feet``.

    A target outside the workspace is projected onto it: the abad-plane distance is held
    at least the hip offset, the knee is clipped to its limits (which bounds the
    hip-to-foot distance to [0.096, 0.426] m for the default geometry) and every angle to
    the joint limits. The angles are always finite (for finite targets) and within the
    limits; for a reachable target ``foot_positions(leg_ik(p)[0]) == p``.

    The velocities are damped least squares at the solution q,
    ``qd = (J^T J + damping I)^-1 J^T v`` per leg, which stays bounded near the
    stretched-leg singularity.

    Args:
        p_feet: (4, 3) desired foot centers in the base frame [m] (an array or lists).
        v_feet: (4, 3) desired foot velocities in the base frame [m/s], or None.
        damping: damping of the least squares [m^2], > 0.
        geom: leg geometry.

    Returns:
        12 joint angles [rad] and 12 joint velocities [rad/s] (None without ``v_feet``),
        lists in leg order.

    Raises:
        ValueError: if ``p_feet`` or ``v_feet`` is not 4 rows of 3 numbers, or the damping
            is not > 0.
    """
    c = _consts(geom)
    p = p_feet.tolist() if isinstance(p_feet, np.ndarray) else p_feet
    v = v_feet.tolist() if isinstance(v_feet, np.ndarray) else v_feet
    if v is not None and not damping > 0:
        raise ValueError(f"damping must be > 0, got {damping}")
    q_out, qd_out = [], []
    try:
        if len(p) != 4 or (v is not None and len(v) != 4):
            raise ValueError
        for i in range(4):
            q = _ik(*p[i], i, c)
            q_out += q
            if v is not None:
                qd_out += _damped_solve(_fk_jac(*q, i, c, True)[1], v[i], damping)
    except (TypeError, ValueError):  # not 4 rows of 3 numbers
        raise ValueError(f"p_feet and v_feet must have shape (4, 3), got {np.shape(p_feet)} "
                         f"and {np.shape(v_feet)}") from None
    return q_out, (None if v is None else qd_out)


def hip_pitch_positions_base(geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Hip-pitch joint positions in the base frame: where the Raibert heuristic centres a foot.

    Returns:
        (4, 3) the abad joints plus each leg's lateral abad-to-hip offset [m].
    """
    p = geom.p_BH.copy()
    p[:, 1] += np.array(geom.abad_to_hip)
    return p


def nominal_foot_positions_base(
    geom: LegGeometry = DEFAULT_GEOMETRY, hip_to_foot: float = NOMINAL_HIP_TO_FOOT
) -> np.ndarray:
    """Nominal stance: each foot center straight below its hip-pitch joint.

    Args:
        geom: leg geometry.
        hip_to_foot: depth of the foot center below the hip-pitch joint [m].

    Returns:
        (4, 3) foot centers in the base frame [m].
    """
    p = hip_pitch_positions_base(geom)
    p[:, 2] -= hip_to_foot
    return p


def nominal_joint_positions(
    geom: LegGeometry = DEFAULT_GEOMETRY, hip_to_foot: float = NOMINAL_HIP_TO_FOOT
) -> np.ndarray:
    """Joint angles of the nominal stance (abad 0, hip ~ +0.88, knee ~ -1.76 rad).

    Args:
        geom: leg geometry.
        hip_to_foot: depth of the foot center below the hip-pitch joint [m].

    Returns:
        (12,) joint angles in leg order [rad].
    """
    return np.array(leg_ik(nominal_foot_positions_base(geom, hip_to_foot), geom=geom)[0])


# -- the formulas, one leg on floats ------------------------------------------------------


def _damped_solve(J, v, damping: float) -> tuple[float, float, float]:
    """(J^T J + damping I)^-1 J^T v for a row-major (9,) J, by a 3x3 Cholesky."""
    a0, a1, a2, b0, b1, b2, c0, c1, c2 = J
    v0, v1, v2 = v
    m00 = a0 * a0 + b0 * b0 + c0 * c0 + damping
    m01 = a0 * a1 + b0 * b1 + c0 * c1
    m02 = a0 * a2 + b0 * b2 + c0 * c2
    m11 = a1 * a1 + b1 * b1 + c1 * c1 + damping
    m12 = a1 * a2 + b1 * b2 + c1 * c2
    m22 = a2 * a2 + b2 * b2 + c2 * c2 + damping
    r0 = a0 * v0 + b0 * v1 + c0 * v2
    r1 = a1 * v0 + b1 * v1 + c1 * v2
    r2 = a2 * v0 + b2 * v1 + c2 * v2
    try:
        l00 = math.sqrt(m00)
        l10, l20 = m01 / l00, m02 / l00
        l11 = math.sqrt(m11 - l10 * l10)
        l21 = (m12 - l20 * l10) / l11
        l22 = math.sqrt(m22 - l20 * l20 - l21 * l21)
    except (ValueError, ZeroDivisionError):  # non-finite input
        return (math.nan, math.nan, math.nan)
    y0 = r0 / l00
    y1 = (r1 - l10 * y0) / l11
    y2 = (r2 - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return (x0, x1, x2)



@dataclass(frozen=True)
class _Consts:
    p_BH: tuple[tuple[float, float, float], ...]
    y: tuple[float, ...]
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    l1: float
    l2: float


@lru_cache(maxsize=16)
def _consts(geom: LegGeometry) -> _Consts:
    return _Consts(tuple(tuple(float(a) for a in row) for row in geom.hip_positions),
                   tuple(float(a) for a in geom.abad_to_hip),
                   tuple(float(a) for a in geom.q_lower), tuple(float(a) for a in geom.q_upper),
                   float(geom.l_thigh), float(geom.l_calf))


def _fk_jac(q0: float, q1: float, q2: float, i: int, c: _Consts, jacobian: bool):
    """Foot center (3 floats) and, if asked, the Jacobian (9 floats, row-major) of leg i."""
    l1, l2 = c.l1, c.l2
    try:
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        c0, s0 = math.cos(q0), math.sin(q0)
    except ValueError:  # an infinite angle: NaN out, as numpy would
        s1 = c1 = s12 = c12 = c0 = s0 = math.nan
    # Foot in the (rotated) abad frame, before the abad rotation.
    x = -l1 * s1 - l2 * s12
    y = c.y[i]
    z = -l1 * c1 - l2 * c12
    hx, hy, hz = c.p_BH[i]
    p = (hx + x, hy + (c0 * y - s0 * z), hz + (s0 * y + c0 * z))
    if not jacobian:
        return p, None
    # Partials of the pre-abad foot coordinates (x, z); y is constant. dx/dq1 = z.
    dz_dq1, dz_dq2 = l1 * s1 + l2 * s12, l2 * s12
    J = (0.0, z, -l2 * c12,
         -s0 * y - c0 * z, -s0 * dz_dq1, -s0 * dz_dq2,
         c0 * y - s0 * z, c0 * dz_dq1, c0 * dz_dq2)
    return p, J


def _ik(px: float, py: float, pz: float, i: int, c: _Consts) -> tuple[float, float, float]:
    """Joint angles of leg i reaching the foot center (px, py, pz) (see :func:`leg_ik`)."""
    l1, l2, lo, hi = c.l1, c.l2, c.lo, c.hi
    hx, hy, hz = c.p_BH[i]
    px, py, pz = px - hx, py - hy, pz - hz
    dist = math.hypot(math.hypot(px, py), pz)
    if dist > _FAR_TARGET:
        # Only the direction of a target far beyond reach matters; shrinking it keeps the
        # squares below from overflowing.
        scale = _FAR_TARGET / dist
        px, py, pz = px * scale, py * scale, pz * scale
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
        return (math.nan, math.nan, math.nan)
    y = c.y[i]

    # Abad: (py, pz) = Rx(q0) (y, z), z the foot's depth in the leg plane. Two branches,
    # z = -+sqrt(.); take the foot-below-hip one (z <= 0) unless only the other respects
    # the abad limits (the two differ by more than the 1.6 rad abad range).
    depth = math.sqrt(max(py * py + pz * pz - y * y, 0.0))
    angle_p = math.atan2(pz, py)
    q0 = wrap_angle(angle_p - math.atan2(-depth, y))
    if not lo[0] <= q0 <= hi[0]:
        q0_up = wrap_angle(angle_p - math.atan2(depth, y))
        q0 = q0_up if lo[0] <= q0_up <= hi[0] else min(max(q0, lo[0]), hi[0])
    # Leg-plane depth for the (possibly clipped) abad angle.
    z = -math.sin(q0) * py + math.cos(q0) * pz

    # Knee from the law of cosines; r^2 = l1^2 + l2^2 + 2 l1 l2 cos(q2).
    cos_q2 = (px * px + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    q2 = -math.acos(min(max(cos_q2, -1.0), 1.0))
    q2 = min(max(q2, lo[2]), hi[2])
    # Hip pitch: the foot direction angle (from -z toward -x) minus the knee's share,
    # taken modulo 2 pi into the limits (or to the nearer limit).
    phi = math.atan2(-px, -z)
    q1 = _wrap_into(phi - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2)), lo[1], hi[1])
    return (q0, q1, q2)


def _wrap_into(a: float, lo: float, hi: float) -> float:
    """The angle equal to ``a`` modulo 2 pi in [lo, hi], else the limit nearer to it [rad]."""
    a = lo + (a - lo) % (2.0 * math.pi)
    if a <= hi:
        return a
    return hi if a - hi < lo + 2.0 * math.pi - a else lo


def _joint_angles(q12) -> list:
    """q12 as a list of 12 numbers (a list is taken as it is)."""
    q = q12 if type(q12) is list else np.asarray(q12, dtype=float).reshape(-1).tolist()
    if len(q) != 12:
        raise ValueError(f"q12 must have 12 entries, got shape {np.shape(q12)}")
    return q
