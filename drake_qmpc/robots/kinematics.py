"""A robot's leg kinematics read from its ``MultibodyPlant``.

:func:`LegGeometryFromPlant` fills the core's :class:`~drake_qmpc.core.leg_kinematics.
LegGeometry` from the plant's own numbers: at the zero configuration of the legs, each
joint's axis and origin in the base frame (``RevoluteJoint.revolute_axis()`` is expressed
in the joint's ``frame_on_parent``; the plant composes the frame poses) and the foot
frame's origin, and the joint limits. ``tests/robots/test_kinematics.py`` checks the
result against the plant's forward kinematics and Jacobians for table1 and the real
robots of ``example-robot-data``.

The names of the legs' joints and feet in their URDFs (URDF leg -> the leg here)::

    robot       base_body   ab/ad, hip, knee joints               foot frame
    go1, a1,    trunk       FL_hip_joint, FL_thigh_joint,         FL_foot
    b1, laikago             FL_calf_joint (FR, RL, RR alike)
    go2         base        FL_hip_joint, ... (as go1)            FL_foot
    solo12      base_link   FL_HAA, FL_HFE, FL_KFE                FL_FOOT
                            (legs FL, FR, HL -> RL, HR -> RR)
    anymal_c,   base        LF_HAA, LF_HFE, LF_KFE                LF_FOOT
    anymal_b                (legs LF -> FL, RF -> FR, LH -> RL, RH -> RR)
    hyq         trunk       lf_haa_joint, lf_hfe_joint,           lf_foot
                            lf_kfe_joint (lf, rf, lh, rh)

For example (Go1, a plant with the URDF loaded)::

    geom = LegGeometryFromPlant(
        plant, plant.CreateDefaultContext(), base_body="trunk", foot_radius=0.02,
        legs={leg: (f"{leg}_hip_joint", f"{leg}_thigh_joint", f"{leg}_calf_joint",
                    f"{leg}_foot") for leg in LEG_NAMES})
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from pydrake.multibody.tree import RevoluteJoint

from drake_qmpc.core.leg_kinematics import (
    KNEE_BACKWARD,
    KNEE_FORWARD,
    LEG_NAMES,
    LegGeometry,
    foot_positions,
)

#: Tolerance on the axis directions (unit vectors) of an ab/ad-hip-knee leg.
AXIS_TOLERANCE: float = 1e-6

#: Offsets are rounded to this [m]: it removes the rounding of the frame compositions,
#: so that a URDF's numbers come back as written.
_OFFSET_DECIMALS = 12

# Structure check: the leg model's foot against the plant's at a bent configuration [m].
# Wrong joints or frames miss by centimetres; axes tilted within AXIS_TOLERANCE by microns.
_CHAIN_TOLERANCE = 1e-5

_JOINT_ROLES = ("ab/ad", "hip", "knee")
_EXPECTED_AXES = (0, 1, 1)  # base axis index of each role: x, y, y


def LegGeometryFromPlant(plant, plant_context, *, base_body: str,
                         legs: Mapping[str, tuple[str, str, str, str]], foot_radius: float,
                         knee_directions: Mapping[str, int] | Sequence[int] | None = None
                         ) -> LegGeometry:
    """The leg geometry of a quadruped in a finalized ``MultibodyPlant``.

    Each leg must be an ab/ad joint whose axis is +-x of the base at the zero
    configuration, then a hip and a knee joint with axes +-y (revolute joints, the three
    in a chain from the base to the foot frame). The offsets and axis signs are read at
    the zero configuration of the legs (the other joints as in ``plant_context``), the
    limits from the joints (an unbounded one is taken as [-pi, pi]).

    The knee direction of a leg (which IK branch; see
    :data:`~drake_qmpc.core.leg_kinematics.KNEE_BACKWARD`) is, in this order: the one
    given in ``knee_directions``; else the side of straight the knee's joint limits
    allow, when they allow one side only (Unitree robots, HyQ); else the side the knee is
    bent to in ``plant_context``, the angle from the thigh to the shank (ANYmal's curved
    shanks are bent at the zero configuration already; Solo12's straight legs need the
    standing configuration in the context); else a ``ValueError``. With each robot's
    standing pose of example-robot-data (SRDF "standing") in the context, the rule gives
    that pose's branch for all of go1, a1, go2, b1, laikago, solo12, anymal_b/c and hyq.

    Args:
        plant: a finalized ``MultibodyPlant``.
        plant_context: its context; not modified.
        base_body: the name of the base body, whose frame is B.
        legs: leg name (FL, FR, RL, RR) -> (ab/ad joint, hip joint, knee joint, foot frame)
            names; the foot frame's origin is the foot sphere's center.
        foot_radius: the foot sphere's radius [m].
        knee_directions: per leg KNEE_BACKWARD (-1) or KNEE_FORWARD (+1), as a mapping
            (legs left out follow the rule above) or 4 values in leg order; None: the rule.

    Returns:
        The geometry, legs in ``LEG_NAMES`` order.

    Raises:
        ValueError: naming the leg and joint or frame, if a name is unknown, a joint is
            not revolute, the axes are not +-x, +-y, +-y ("not an ab/ad-hip-knee leg"),
            the joints are not a chain to the foot, or a knee direction cannot be told.
    """
    if not plant.is_finalized():
        raise ValueError("LegGeometryFromPlant: the plant must be finalized")
    if sorted(legs) != sorted(LEG_NAMES):
        raise ValueError(f"LegGeometryFromPlant: legs must name the legs {', '.join(LEG_NAMES)}"
                         f", got {', '.join(map(str, legs)) or 'none'}")
    given = _given_knee_directions(knee_directions)
    if not plant.HasBodyNamed(base_body):
        raise ValueError(f"LegGeometryFromPlant: the plant has no body {base_body!r} "
                         f"(base_body)")
    frame_B = plant.GetBodyByName(base_body).body_frame()

    # The zero configuration of the legs, on a copy of the caller's context.
    context = plant.CreateDefaultContext()
    context.SetTimeStateAndParametersFrom(plant_context)
    joints = {leg: [_revolute_joint(plant, leg, role, name)
                    for role, name in zip(_JOINT_ROLES, legs[leg][:3])] for leg in LEG_NAMES}
    feet = {leg: _frame(plant, leg, legs[leg][3]) for leg in LEG_NAMES}
    q_standing = {leg: [j.get_angle(plant_context) for j in joints[leg]] for leg in LEG_NAMES}
    for leg in LEG_NAMES:
        for joint in joints[leg]:
            joint.set_angle(context, 0.0)

    fields = {k: [] for k in ("hip_positions", "hip_offsets", "knee_offsets", "foot_offsets",
                              "axis_signs", "q_lower", "q_upper")}
    for leg in LEG_NAMES:
        for name, value in _leg_fields(leg, joints[leg], feet[leg], context, frame_B,
                                       base_body).items():
            fields[name].append(value)
    knees = _knee_directions(fields, given, q_standing, joints)
    try:
        geom = LegGeometry(**{k: tuple(tuple(r) for r in v) for k, v in fields.items()},
                           knee_directions=tuple(knees), foot_radius=foot_radius)
    except ValueError as e:
        raise ValueError(f"LegGeometryFromPlant: {e}") from None
    _check_chain(plant, context, frame_B, geom, joints, feet)
    return geom


def _leg_fields(leg: str, joints: list, foot, context, frame_B, base_body: str) -> dict:
    """One leg's row of each LegGeometry field but the knee direction, read at the zero
    configuration in ``context``: the ab/ad joint's origin, the offsets to the hip joint,
    the knee joint and the foot, the axis signs and the joint limits (an unbounded one is
    [-pi, pi]).

    Raises:
        ValueError: naming the leg and joint, if an axis is not +-x, +-y, +-y.
    """
    origins, signs = [], []
    for role, joint, k in zip(_JOINT_ROLES, joints, _EXPECTED_AXES):
        X_BF = joint.frame_on_parent().CalcPose(context, frame_B)
        axis = X_BF.rotation().matrix() @ joint.revolute_axis()
        sign = 1.0 if axis[k] > 0 else -1.0
        if np.max(np.abs(axis - sign * np.eye(3)[k])) > AXIS_TOLERANCE:
            raise ValueError(
                f"LegGeometryFromPlant: leg {leg}, {role} joint {joint.name()!r}: axis "
                f"{np.round(axis, 9).tolist()} in {base_body!r} at the zero "
                f"configuration, not +-{'xyz'[k]}: not an ab/ad-hip-knee leg "
                "(axes +-x, +-y, +-y)")
        origins.append(X_BF.translation())
        signs.append(int(sign))
    origins.append(foot.CalcPose(context, frame_B).translation())
    row = {"hip_positions": _rounded(origins[0])}
    for name, k in (("hip_offsets", 1), ("knee_offsets", 2), ("foot_offsets", 3)):
        row[name] = _rounded(origins[k] - origins[k - 1])
    row["axis_signs"] = signs
    row["q_lower"] = [_finite(j.position_lower_limits()[0], -math.pi) for j in joints]
    row["q_upper"] = [_finite(j.position_upper_limits()[0], math.pi) for j in joints]
    return row


def _knee_directions(fields: dict, given: dict[str, int], q_standing: dict, joints: dict
                     ) -> list[int]:
    """Each leg's knee direction: the one given, else :func:`_knee_direction`'s.

    Raises:
        ValueError: naming the leg and its knee joint, if neither tells.
    """
    knees = []
    for i, leg in enumerate(LEG_NAMES):
        kd = given.get(leg)
        if kd is None:
            kd = _knee_direction(fields, i, q_standing[leg][2])
        if kd is None:
            raise ValueError(
                f"LegGeometryFromPlant: leg {leg}: cannot tell the knee direction of "
                f"{joints[leg][2].name()!r}: its joint limits allow both sides and "
                "plant_context has it straight; pass knee_directions (KNEE_BACKWARD or "
                "KNEE_FORWARD) or set the standing configuration in plant_context")
        knees.append(kd)
    return knees


def _given_knee_directions(knee_directions) -> dict[str, int]:
    """The knee directions given, as leg -> +-1."""
    if knee_directions is None:
        return {}
    if isinstance(knee_directions, Mapping):
        given = dict(knee_directions)
        unknown = [k for k in given if k not in LEG_NAMES]
        if unknown:
            raise ValueError(f"LegGeometryFromPlant: knee_directions names unknown legs "
                             f"{unknown} (legs are {', '.join(LEG_NAMES)})")
    else:
        values = list(knee_directions)
        if len(values) != 4:
            raise ValueError("LegGeometryFromPlant: knee_directions must have 4 values, one "
                             f"per leg, got {knee_directions!r}")
        given = dict(zip(LEG_NAMES, values))
    for leg, kd in given.items():
        if kd not in (KNEE_BACKWARD, KNEE_FORWARD):
            raise ValueError(f"LegGeometryFromPlant: knee_directions[{leg!r}] must be "
                             f"KNEE_BACKWARD (-1) or KNEE_FORWARD (+1), got {kd!r}")
    return {leg: int(kd) for leg, kd in given.items()}


def _revolute_joint(plant, leg: str, role: str, name: str):
    """The plant's revolute joint ``name``, or a ValueError naming the leg and joint."""
    if not plant.HasJointNamed(name):
        raise ValueError(f"LegGeometryFromPlant: leg {leg}: the plant has no {role} joint "
                         f"{name!r}")
    joint = plant.GetJointByName(name)
    if not isinstance(joint, RevoluteJoint):  # bad model input: a ValueError, as the others
        raise ValueError(  # noqa: TRY004
            f"LegGeometryFromPlant: leg {leg}, {role} joint {name!r} is a "
            f"{joint.type_name()} joint, not revolute: not an ab/ad-hip-knee leg")
    return joint


def _frame(plant, leg: str, name: str):
    """The plant's frame ``name``, or a ValueError naming the leg and frame."""
    if not plant.HasFrameNamed(name):
        raise ValueError(f"LegGeometryFromPlant: leg {leg}: the plant has no foot frame "
                         f"{name!r}")
    return plant.GetFrameByName(name)


def _rounded(v: np.ndarray) -> list[float]:
    """``v`` rounded to 1e-12 m, without negative zeros."""
    return (np.round(v, _OFFSET_DECIMALS) + 0.0).tolist()


def _finite(limit: float, default: float) -> float:
    return float(limit) if math.isfinite(limit) else default


def _knee_direction(fields: dict, i: int, q_knee: float) -> int | None:
    """Leg i's knee direction from its knee's limits, else from the angle ``q_knee``; None
    when neither tells."""
    (dkx, _, dkz), (dfx, _, dfz) = fields["knee_offsets"][i], fields["foot_offsets"][i]
    sign = fields["axis_signs"][i][2]
    delta = math.atan2(dkx, dkz) - math.atan2(dfx, dfz)

    def bend(q: float) -> float:
        """The angle from the thigh to the shank about +y at knee angle q [rad]."""
        return sign * q - delta

    lo, hi = fields["q_lower"][i][2], fields["q_upper"][i][2]
    a, b = sorted((bend(lo), bend(hi)))
    a_wrapped = (a + math.pi) % (2.0 * math.pi) - math.pi
    b_wrapped = a_wrapped + (b - a)
    if a_wrapped >= 0.0 and b_wrapped <= math.pi:
        return KNEE_FORWARD
    if b_wrapped <= 0.0:
        return KNEE_BACKWARD
    s = math.sin(bend(q_knee))
    if abs(s) > 1e-3:
        return KNEE_FORWARD if s > 0 else KNEE_BACKWARD
    return None


def _check_chain(plant, context, frame_B, geom: LegGeometry, joints: dict, feet: dict) -> None:
    """Raise if the leg model's feet differ from the plant's at a bent configuration: the
    joints named are not a chain base -> ab/ad -> hip -> knee -> foot."""
    fractions = (0.4, 0.7, 0.35)
    q12 = []
    for i, leg in enumerate(LEG_NAMES):
        for j, joint in enumerate(joints[leg]):
            lo, hi = geom.q_lower[i][j], geom.q_upper[i][j]
            q = lo + fractions[j] * (hi - lo)
            joint.set_angle(context, q)
            q12.append(q)
    p_model = foot_positions(q12, geom)
    for i, leg in enumerate(LEG_NAMES):
        p_plant = feet[leg].CalcPose(context, frame_B).translation()
        err = float(np.max(np.abs(p_plant - p_model[i])))
        if not err <= _CHAIN_TOLERANCE:
            names = ", ".join(repr(j.name()) for j in joints[leg])
            raise ValueError(
                f"LegGeometryFromPlant: leg {leg}: joints {names} and foot frame "
                f"{feet[leg].name()!r} are not a chain base -> ab/ad -> hip -> knee -> foot "
                f"(the plant's foot differs from the leg model's by {err:.3g} m): not an "
                "ab/ad-hip-knee leg")
