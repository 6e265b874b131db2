"""Analytic kinematics of a quadruped's 3-DoF legs, in the base frame B.

Pure Python and numpy. :class:`LegGeometry` holds the numbers of any leg made of an
ab/ad joint, a hip joint and a knee joint (the legs of Unitree's Go1, A1, Go2, B1,
Solo12, ANYmal, HyQ, ...); its defaults are those of ``models/quadruped.urdf`` (the
paper's robot, ``table1``), and :func:`drake_qmpc.robots.kinematics.LegGeometryFromPlant`
reads them from a ``MultibodyPlant``. ``tests/core/test_leg_kinematics.py`` and
``tests/robots/test_kinematics.py`` check them against the plant's own kinematics.

Each leg, at the zero configuration, is an ab/ad joint at ``p_BH`` whose axis is
``s0 * x`` of the base, then a hip joint (axis ``s1 * y``) at the offset ``d_hip``, a
knee joint (axis ``s2 * y``) at ``d_knee`` further and the foot's center at ``d_foot``
from the knee: offset vectors in B at the zero configuration, with x, y and z components
(Solo12 and ANYmal have all three), and axis signs ``s = +-1`` (a URDF axis ``0 -1 0``
turns the angle the other way). Per leg (the product of exponentials)::

    p_BF = p_BH + Rx(s0 q0) @ (d_hip + Ry(s1 q1) @ (d_knee + Ry(s2 q2) @ d_foot))

For the default robot ``p_BH = (+-0.19, +-0.07, 0)``, ``d_hip = (0, +-0.08, 0)``,
``d_knee = d_foot = (0, 0, -0.22)`` and every ``s = +1``: with zero angles the legs point
straight down; a positive hip angle swings the foot backward (-x).

The rotations about y keep the y components, so in the ab/ad joint's frame the foot
lies at the constant lateral offset ``w = d_hip.y + d_knee.y + d_foot.y``, and the
inverse kinematics is analytic: the ab/ad angle from the y-z plane, the knee from the law
of cosines between the thigh ``d_knee`` and the shank ``d_foot`` (x-z parts; their own
directions give a constant offset angle), the hip from the direction to the foot. The
knee's two solutions are told apart by ``knee_directions``: the sign of the angle that
turns the thigh onto the shank about the base's +y (``KNEE_BACKWARD = -1``: the knee
points backward, behind the hip-foot line, as on table1, Unitree robots and ANYmal's
front legs; ``KNEE_FORWARD = +1``: as on ANYmal's, Solo12's and HyQ's hind legs).

Angles are ordered ``q_leg = [abad, hip, knee]``; all-legs vectors stack the legs in the
order of :data:`LEG_NAMES`.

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
For legs in the x-z plane of the default robot the formulas reduce, operation by
operation, to those of the earlier fixed-geometry code (the same floating-point numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.jit import jitable
from drake_qmpc.core.leg_formulas import foot_and_jacobian, leg_angles, leg_ik_and_rates
from drake_qmpc.core.so3 import quat_to_rotation_floats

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

#: Knee directions (:attr:`LegGeometry.knee_directions`): the sign of the angle from the
#: thigh to the shank about the base's +y. Backward: the knee behind the hip-foot line.
KNEE_BACKWARD: int = -1
KNEE_FORWARD: int = 1

_Rows3 = tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class LegGeometry:
    """Kinematic parameters of the four legs (defaults equal ``models/quadruped.urdf``).

    Every per-leg field has four rows in :data:`LEG_NAMES` order; vectors are in the base
    frame B at the zero configuration. Lists are accepted and stored as tuples, so that
    the dataclass stays hashable; the properties return arrays. Bad values raise
    ``ValueError`` naming the field.
    """

    # Ab/ad joint origins p_BH (a point on the ab/ad axis) [m], (4, 3).
    hip_positions: _Rows3 = (
        (0.19, 0.07, 0.0),
        (0.19, -0.07, 0.0),
        (-0.19, 0.07, 0.0),
        (-0.19, -0.07, 0.0),
    )
    # d_hip: from the ab/ad joint origin to the hip joint's (a point on its axis) [m], (4, 3).
    hip_offsets: _Rows3 = (
        (0.0, 0.08, 0.0),
        (0.0, -0.08, 0.0),
        (0.0, 0.08, 0.0),
        (0.0, -0.08, 0.0),
    )
    # d_knee: from the hip joint's origin to the knee joint's (the thigh) [m], (4, 3).
    knee_offsets: _Rows3 = ((0.0, 0.0, -0.22),) * 4
    # d_foot: from the knee joint's origin to the foot center (the shank) [m], (4, 3).
    foot_offsets: _Rows3 = ((0.0, 0.0, -0.22),) * 4
    # Axis signs [ab/ad (axis s0 x), hip (s1 y), knee (s2 y)], each +1 or -1, (4, 3).
    axis_signs: tuple[tuple[int, int, int], ...] = ((1, 1, 1),) * 4
    # Knee branch of the IK per leg: KNEE_BACKWARD (-1) or KNEE_FORWARD (+1), (4,).
    knee_directions: tuple[int, int, int, int] = (KNEE_BACKWARD,) * 4
    # Foot sphere radius [m]; the contact point lies this far below the foot center.
    foot_radius: float = 0.02
    # Lower joint limits [abad, hip, knee] per leg [rad], (4, 3).
    q_lower: _Rows3 = ((-0.8, -1.5, -2.7),) * 4
    # Upper joint limits [abad, hip, knee] per leg [rad], (4, 3).
    q_upper: _Rows3 = ((0.8, 3.0, -0.5),) * 4

    def __post_init__(self):
        rows = {}
        for name in ("hip_positions", "hip_offsets", "knee_offsets", "foot_offsets",
                     "q_lower", "q_upper"):
            rows[name] = _float_rows(getattr(self, name), name)
        signs = _float_rows(self.axis_signs, "axis_signs")
        if any(s not in (1.0, -1.0) for row in signs for s in row):
            raise ValueError(f"LegGeometry.axis_signs must be +1 or -1, got {self.axis_signs}")
        try:
            knees = tuple(int(k) for k in self.knee_directions if k in (1, -1))
        except TypeError:  # not a sequence
            knees = ()
        if len(knees) != 4 or len(self.knee_directions) != 4:
            raise ValueError("LegGeometry.knee_directions must be 4 of KNEE_BACKWARD (-1) or "
                             f"KNEE_FORWARD (+1), got {self.knee_directions!r}")
        if not (isinstance(self.foot_radius, (int, float)) and self.foot_radius >= 0.0):
            raise ValueError(f"LegGeometry.foot_radius must be a number >= 0, "
                             f"got {self.foot_radius}")
        for i, leg in enumerate(LEG_NAMES):
            for j, joint in enumerate(("abad", "hip", "knee")):
                if not rows["q_lower"][i][j] < rows["q_upper"][i][j]:
                    raise ValueError(
                        f"LegGeometry: leg {leg} {joint}: q_lower {rows['q_lower'][i][j]} is "
                        f"not below q_upper {rows['q_upper'][i][j]}")
            for name in ("knee_offsets", "foot_offsets"):
                x, _, z = rows[name][i]
                if math.hypot(x, z) < 1e-6:
                    raise ValueError(f"LegGeometry.{name}: leg {leg} has no length in the x-z "
                                     f"plane (the knee cannot move the foot)")
        for name, value in rows.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "axis_signs", tuple(tuple(int(s) for s in r) for r in signs))
        object.__setattr__(self, "knee_directions", knees)
        object.__setattr__(self, "foot_radius", float(self.foot_radius))
        # The per-leg constants of the formulas, computed once (not a field: not compared).
        object.__setattr__(self, "_fk", tuple(_fk_consts(self, i) for i in range(4)))
        object.__setattr__(self, "_ik", tuple(_ik_consts(self, i) for i in range(4)))
        # The same as arrays (4, 13) and (4, 27), for the compiled kernels.
        object.__setattr__(self, "_fk_array", np.array(self._fk, dtype=float))
        object.__setattr__(self, "_ik_array", np.array(self._ik, dtype=float))

    @property
    def p_BH(self) -> np.ndarray:
        """(4, 3) ab/ad joint positions in the base frame [m]."""
        return np.array(self.hip_positions, dtype=float)

    @property
    def lateral_offsets(self) -> np.ndarray:
        """(4,) the foot's constant y in each ab/ad joint's frame, ``w`` [m]."""
        return np.array([c[5] for c in self._fk])

    @property
    def abad_to_hip(self) -> tuple[float, float, float, float]:
        """The y components of :attr:`hip_offsets`, per leg [m]."""
        return tuple(row[1] for row in self.hip_offsets)

    @property
    def l_thigh(self) -> float:
        """FL's thigh length, ``|d_knee|`` [m] (the legs of most robots are alike)."""
        return math.hypot(*self.knee_offsets[0])

    @property
    def l_calf(self) -> float:
        """FL's shank length, knee to foot center, ``|d_foot|`` [m]."""
        return math.hypot(*self.foot_offsets[0])

    @property
    def q_lower_all(self) -> np.ndarray:
        """(12,) lower joint limits of all legs in leg order [rad]."""
        return np.array(self.q_lower, dtype=float).reshape(12)

    @property
    def q_upper_all(self) -> np.ndarray:
        """(12,) upper joint limits of all legs in leg order [rad]."""
        return np.array(self.q_upper, dtype=float).reshape(12)


def _float_rows(value, name: str) -> _Rows3:
    """``value`` as 4 rows of 3 finite floats, else a ValueError naming the field."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (4, 3) or not np.all(np.isfinite(a)):
        raise ValueError(f"LegGeometry.{name} must be 4 rows (legs {', '.join(LEG_NAMES)}) "
                         f"of 3 finite numbers, got {value!r}")
    return tuple(tuple(float(x) for x in row) for row in a.tolist())


def _fk_consts(geom: LegGeometry, i: int) -> tuple:
    """Leg i's constants of :func:`~drake_qmpc.core.leg_formulas.foot_and_jacobian`, in the
    order it unpacks them."""
    hx, hy, hz = geom.hip_positions[i]
    dhx, dhy, dhz = geom.hip_offsets[i]
    dkx, dky, dkz = geom.knee_offsets[i]
    dfx, dfy, dfz = geom.foot_offsets[i]
    g0, g1, g2 = (float(s) for s in geom.axis_signs[i])
    return (hx, hy, hz, dhx, dhz, dhy + dky + dfy, dkx, dkz, dfx, dfz, g0, g1, g2)


def _ik_consts(geom: LegGeometry, i: int) -> tuple:
    """Leg i's constants of :func:`~drake_qmpc.core.leg_formulas.leg_angles`, in the order
    it unpacks them."""
    hx, hy, hz, dhx, dhz, w, dkx, dkz, dfx, dfz, g0, g1, g2 = _fk_consts(geom, i)
    lk, lf = math.hypot(dkx, dkz), math.hypot(dfx, dfz)
    # The thigh-to-shank angle is the knee's (signed) angle plus this constant.
    delta = math.atan2(dkx, dkz) - math.atan2(dfx, dfz)
    lo, hi = geom.q_lower[i], geom.q_upper[i]
    # Wrapping windows [lo_w, lo_w + 2 pi) of the hip and knee: centred on the limits when
    # those span more than a turn (the angle nearest their middle), else from the lower one.
    lo1w = max(lo[1], 0.5 * (lo[1] + hi[1]) - math.pi)
    lo2w = max(lo[2], 0.5 * (lo[2] + hi[2]) - math.pi)
    hi2w = min(hi[2], lo2w + 2.0 * math.pi)
    return (hx, hy, hz, w, dhx, dhz, dkx, dkz, dfx, dfz, g0, g1, g2,
            float(geom.knee_directions[i]), delta, lk * lk, lf * lf, 2.0 * lk * lf,
            lo[0], lo[1], lo[2], hi[0], hi[1], hi[2], lo1w, lo2w, hi2w)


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
    q, c = _joint_angles(q12), geom._fk
    return [foot_and_jacobian(q[3 * i], q[3 * i + 1], q[3 * i + 2], c[i], False)[0]
            for i in range(4)]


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
    q, c = _joint_angles(q12), geom._fk
    legs = [foot_and_jacobian(q[3 * i], q[3 * i + 1], q[3 * i + 2], c[i], True) for i in range(4)]
    return [p for p, _ in legs], [J for _, J in legs]


@jitable
def feet_in_world(quat, p, q12, fk, foot_radius: float, out) -> None:
    """The feet's ground contact points in world, ``p_WB + R_WB p_BF - r e_z`` (the foot
    sphere's center less its radius along z), into ``out`` (12).

    Args:
        quat: the base's orientation (w, x, y, z); p: its position (x, y, z) [m].
        q12: the 12 joint angles [rad]; fk: the legs' constants (``geom._fk``, or it as a
            (4, 13) array); foot_radius: ``geom.foot_radius`` [m].
    """
    r = quat_to_rotation_floats(quat)
    px, py, pz = p
    pz = pz - foot_radius
    for i in range(4):
        j = 3 * i
        f, _ = foot_and_jacobian(q12[j], q12[j + 1], q12[j + 2], fk[i], False)
        fx, fy, fz = f
        out[j] = px + (r[0] * fx + r[1] * fy + r[2] * fz)
        out[j + 1] = py + (r[3] * fx + r[4] * fy + r[5] * fz)
        out[j + 2] = pz + (r[6] * fx + r[7] * fy + r[8] * fz)


def leg_ik(p_feet, v_feet=None, *, damping: float = DLS_DAMPING,
           geom: LegGeometry = DEFAULT_GEOMETRY) -> tuple[list[float], list[float] | None]:
    """Analytic inverse kinematics of all legs, and the joint velocities that move the
    feet at ``v_feet``.

    The solution is the one with the foot below the ab/ad axis (in the leg's plane) and
    the knee bent as ``geom.knee_directions`` says (the default robot: knee backward,
    ``q_knee < 0``); the hip and knee angles are taken modulo 2 pi into their limits (for
    limits spanning more than a turn, the value nearest their middle). A target outside
    the workspace is projected onto it: the ab/ad-plane distance is held at least the
    lateral offset, the knee is clipped to its limits (which bounds the hip-to-foot
    distance to [0.096, 0.426] m for the default geometry) and every angle to the joint
    limits. The angles are always finite (for finite targets) and within the limits; for
    a reachable target ``foot_positions(leg_ik(p)[0]) == p``.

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
    c_fk, c_ik = geom._fk, geom._ik
    p = p_feet.tolist() if isinstance(p_feet, np.ndarray) else p_feet
    v = v_feet.tolist() if isinstance(v_feet, np.ndarray) else v_feet
    if v is not None and not damping > 0:
        raise ValueError(f"damping must be > 0, got {damping}")
    q_out, qd_out = [], []
    try:
        if len(p) != 4 or (v is not None and len(v) != 4):
            raise ValueError
        for i in range(4):
            if v is None:
                q_out += leg_angles(*p[i], c_ik[i])
            else:
                q, qd = leg_ik_and_rates(*p[i], *v[i], c_ik[i], c_fk[i], damping)
                q_out += q
                qd_out += qd
    except (TypeError, ValueError):  # not 4 rows of 3 numbers
        raise ValueError(f"p_feet and v_feet must have shape (4, 3), got {np.shape(p_feet)} "
                         f"and {np.shape(v_feet)}") from None
    return q_out, (None if v is None else qd_out)


def hip_pitch_positions_base(geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Hip(-pitch) joint positions in the base frame at zero ab/ad angle: where the
    Raibert heuristic centres a foot.

    Returns:
        (4, 3) the ab/ad joints plus each leg's offset ``d_hip`` [m].
    """
    return geom.p_BH + np.array(geom.hip_offsets)


def foothold_centers_base(geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Where the Raibert heuristic centres each foot, in the base frame: below the hip
    joint at the leg's natural lateral position (the ab/ad joint plus the hip offset, with
    the lateral offset of the whole leg at zero ab/ad angle: for in-plane legs the hip
    joint itself; Solo12's and ANYmal's feet sit farther out than their hips).

    Returns:
        (4, 3) positions [m] (z: the hip joints').
    """
    p = hip_pitch_positions_base(geom)
    p[:, 1] = geom.p_BH[:, 1] + np.asarray(geom.lateral_offsets)
    return p


def nominal_foot_positions_base(
    geom: LegGeometry = DEFAULT_GEOMETRY, hip_to_foot: float = NOMINAL_HIP_TO_FOOT
) -> np.ndarray:
    """Nominal stance: each foot center straight below its hip(-pitch) joint, at the leg's
    lateral offset (ab/ad angle 0).

    Args:
        geom: leg geometry.
        hip_to_foot: depth of the foot center below the hip-pitch joint [m].

    Returns:
        (4, 3) foot centers in the base frame [m].
    """
    d = np.array(geom.hip_offsets)
    d[:, 1] = geom.lateral_offsets
    p = geom.p_BH + d
    p[:, 2] -= hip_to_foot
    return p


def nominal_joint_positions(
    geom: LegGeometry = DEFAULT_GEOMETRY, hip_to_foot: float = NOMINAL_HIP_TO_FOOT
) -> np.ndarray:
    """Joint angles of the nominal stance (default robot: abad 0, hip ~ +0.88, knee ~ -1.76
    rad).

    Args:
        geom: leg geometry.
        hip_to_foot: depth of the foot center below the hip-pitch joint [m].

    Returns:
        (12,) joint angles in leg order [rad].
    """
    return np.array(leg_ik(nominal_foot_positions_base(geom, hip_to_foot), geom=geom)[0])


def _joint_angles(q12) -> list:
    """q12 as a list of 12 numbers (a list is taken as it is)."""
    q = q12 if type(q12) is list else np.asarray(q12, dtype=float).reshape(-1).tolist()
    if len(q) != 12:
        raise ValueError(f"q12 must have 12 entries, got shape {np.shape(q12)}")
    return q
