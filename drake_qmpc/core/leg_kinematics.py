"""Analytic kinematics of the quadruped's 3-DoF legs, in the base frame B.

Pure numpy; the numbers in :class:`LegGeometry` equal those of ``models/quadruped.urdf``
(``tests/core/test_leg_kinematics.py`` checks this against the Drake plant).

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Leg order used everywhere (x forward, y left, z up): front-left, front-right, rear-left,
#: rear-right.
LEG_NAMES: tuple[str, str, str, str] = ("FL", "FR", "RL", "RR")

#: Vertical distance from the hip-pitch joint down to the foot center in the nominal
#: stance [m].
NOMINAL_HIP_TO_FOOT: float = 0.28

#: Base height above flat ground in the nominal stance, feet just touching [m]
#: (hip-pitch joints lie in the base's z = 0 plane: 0.28 + foot radius 0.02).
NOMINAL_BASE_HEIGHT: float = 0.30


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


def leg_index(leg: int | str) -> int:
    """Index 0..3 of a leg given as an index or as one of :data:`LEG_NAMES`.

    Raises:
        ValueError: ``leg`` is neither.
    """
    if isinstance(leg, str):
        if leg not in LEG_NAMES:
            raise ValueError(f"leg must be one of {LEG_NAMES}, got {leg!r}")
        return LEG_NAMES.index(leg)
    i = int(leg)
    if not 0 <= i < 4:
        raise ValueError(f"leg index must be in 0..3, got {leg!r}")
    return i


def foot_position_base(
    q_leg: np.ndarray, leg: int | str, geom: LegGeometry = DEFAULT_GEOMETRY
) -> np.ndarray:
    """Forward kinematics: foot-sphere center ``p_BF`` in the base frame.

    Args:
        q_leg: (3,) [abad, hip_pitch, knee] angles [rad].
        leg: leg index 0..3 or name ("FL", "FR", "RL", "RR").
        geom: leg geometry.

    Returns:
        (3,) foot center in the base frame [m].
    """
    i = leg_index(leg)
    q0, q1, q2 = np.asarray(q_leg, dtype=float).reshape(3)
    # Foot in the (rotated) abad frame, before the abad rotation.
    x = -geom.l_thigh * np.sin(q1) - geom.l_calf * np.sin(q1 + q2)
    y = geom.abad_to_hip[i]
    z = -geom.l_thigh * np.cos(q1) - geom.l_calf * np.cos(q1 + q2)
    c0, s0 = np.cos(q0), np.sin(q0)
    return geom.p_BH[i] + np.array([x, c0 * y - s0 * z, s0 * y + c0 * z])


def leg_jacobian_base(
    q_leg: np.ndarray, leg: int | str, geom: LegGeometry = DEFAULT_GEOMETRY
) -> np.ndarray:
    """Translational Jacobian ``d p_BF / d q_leg`` of the foot center, in the base frame.

    With the base fixed, ``v_BF_B = J @ qdot_leg``; the joint torques that make the foot
    push on the ground with force ``f`` (expressed in B) are ``tau = J.T @ f``.

    Args:
        q_leg: (3,) [abad, hip_pitch, knee] angles [rad].
        leg: leg index 0..3 or name.
        geom: leg geometry.

    Returns:
        (3, 3) Jacobian [m/rad]; column j is the derivative with respect to ``q_leg[j]``.
    """
    i = leg_index(leg)
    q0, q1, q2 = np.asarray(q_leg, dtype=float).reshape(3)
    l1, l2 = geom.l_thigh, geom.l_calf
    s1, c1 = np.sin(q1), np.cos(q1)
    s12, c12 = np.sin(q1 + q2), np.cos(q1 + q2)
    y = geom.abad_to_hip[i]
    z = -l1 * c1 - l2 * c12
    # Partials of the pre-abad foot coordinates (x, z); y is constant.
    dx_dq1, dx_dq2 = -l1 * c1 - l2 * c12, -l2 * c12
    dz_dq1, dz_dq2 = l1 * s1 + l2 * s12, l2 * s12
    c0, s0 = np.cos(q0), np.sin(q0)
    return np.array(
        [
            [0.0, dx_dq1, dx_dq2],
            [-s0 * y - c0 * z, -s0 * dz_dq1, -s0 * dz_dq2],
            [c0 * y - s0 * z, c0 * dz_dq1, c0 * dz_dq2],
        ]
    )


def leg_ik(
    p_foot_base: np.ndarray, leg: int | str, geom: LegGeometry = DEFAULT_GEOMETRY
) -> np.ndarray:
    """Analytic inverse kinematics of one leg, knee-backward branch (``q_knee < 0``).

    A target outside the workspace is projected onto it: the abad-plane distance is held
    at least the hip offset, the knee is clipped to its limits (which bounds the
    hip-to-foot distance to [0.096, 0.426] m for the default geometry) and every angle to
    the joint limits. The result is always finite and within limits; for a reachable
    target ``foot_position_base(leg_ik(p)) == p``.

    Args:
        p_foot_base: (3,) desired foot-sphere center in the base frame [m].
        leg: leg index 0..3 or name.
        geom: leg geometry.

    Returns:
        (3,) [abad, hip_pitch, knee] angles [rad].
    """
    i = leg_index(leg)
    l1, l2 = geom.l_thigh, geom.l_calf
    d = np.asarray(p_foot_base, dtype=float).reshape(3) - geom.p_BH[i]
    dist = np.hypot(np.hypot(d[0], d[1]), d[2])
    if dist > _FAR_TARGET:
        # Only the direction of a target far beyond reach matters; shrinking it keeps the
        # squares below from overflowing.
        d = d * (_FAR_TARGET / dist)
    px, py, pz = d
    y = geom.abad_to_hip[i]
    lo, hi = np.array(geom.q_lower), np.array(geom.q_upper)

    # Abad: (py, pz) = Rx(q0) (y, z), z the foot's depth in the leg plane. Two branches,
    # z = -+sqrt(.); take the foot-below-hip one (z <= 0) unless only the other respects
    # the abad limits (the two differ by more than the 1.6 rad abad range).
    depth = np.sqrt(max(py * py + pz * pz - y * y, 0.0))
    q0 = _wrap(np.arctan2(pz, py) - np.arctan2(-depth, y))
    if not lo[0] <= q0 <= hi[0]:
        q0_up = _wrap(np.arctan2(pz, py) - np.arctan2(depth, y))
        q0 = q0_up if lo[0] <= q0_up <= hi[0] else float(np.clip(q0, lo[0], hi[0]))
    # Leg-plane depth for the (possibly clipped) abad angle.
    z = -np.sin(q0) * py + np.cos(q0) * pz

    # Knee from the law of cosines; r^2 = l1^2 + l2^2 + 2 l1 l2 cos(q2).
    cos_q2 = (px * px + z * z - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    q2 = -float(np.arccos(np.clip(cos_q2, -1.0, 1.0)))
    q2 = float(np.clip(q2, lo[2], hi[2]))
    # Hip pitch: the foot direction angle (from -z toward -x) minus the knee's share,
    # taken modulo 2 pi into the limits (or to the nearer limit).
    phi = np.arctan2(-px, -z)
    q1 = _wrap_into(phi - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2)), lo[1], hi[1])
    return np.array([q0, q1, q2])


def foot_positions_base(q12: np.ndarray, geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Forward kinematics of all legs.

    Args:
        q12: (12,) joint angles in leg order [rad].
        geom: leg geometry.

    Returns:
        (4, 3) foot centers in the base frame, rows in :data:`LEG_NAMES` order [m].
    """
    q = _as_q12(q12)
    return np.stack([foot_position_base(q[3 * i : 3 * i + 3], i, geom) for i in range(4)])


def leg_jacobians_base(q12: np.ndarray, geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Per-leg foot Jacobians of all legs.

    Args:
        q12: (12,) joint angles in leg order [rad].
        geom: leg geometry.

    Returns:
        (4, 3, 3) ``J[i] = d p_BF_i / d q_leg_i`` [m/rad].
    """
    q = _as_q12(q12)
    return np.stack([leg_jacobian_base(q[3 * i : 3 * i + 3], i, geom) for i in range(4)])


def leg_ik_all(p_feet_base: np.ndarray, geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Inverse kinematics of all legs (see :func:`leg_ik`).

    Args:
        p_feet_base: (4, 3) desired foot centers in the base frame [m].
        geom: leg geometry.

    Returns:
        (12,) joint angles in leg order [rad].
    """
    p = np.asarray(p_feet_base, dtype=float)
    if p.shape != (4, 3):
        raise ValueError(f"p_feet_base must have shape (4, 3), got {p.shape}")
    return np.concatenate([leg_ik(p[i], i, geom) for i in range(4)])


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
    p = geom.p_BH.copy()
    p[:, 1] += np.array(geom.abad_to_hip)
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
    return leg_ik_all(nominal_foot_positions_base(geom, hip_to_foot), geom)


def _wrap(a: float) -> float:
    """Angle wrapped to [-pi, pi) [rad]."""
    return float((a + np.pi) % (2.0 * np.pi) - np.pi)


def _wrap_into(a: float, lo: float, hi: float) -> float:
    """The angle equal to ``a`` modulo 2 pi in [lo, hi], else the limit nearer to it [rad]."""
    a = lo + float((a - lo) % (2.0 * np.pi))
    if a <= hi:
        return a
    return hi if a - hi < lo + 2.0 * np.pi - a else lo


def _as_q12(q12: np.ndarray) -> np.ndarray:
    q = np.asarray(q12, dtype=float).reshape(-1)
    if q.shape != (12,):
        raise ValueError(f"q12 must have 12 entries, got shape {np.shape(q12)}")
    return q
