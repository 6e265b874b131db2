"""The stance and the knees of a robot against its URDF: checks 1 and 2 of
:func:`drake_qmpc.robots.check.CheckRobot`.

- the stance (``stance.hip_to_foot`` or ``stance.joint_angles``): each foot's distance from
  its hip joint, in the leg's plane, within the leg's reach (thigh + shank) and what its knee's
  limits allow on its knee's side, not near-straight (above :data:`REACH_WARNING` of the
  reach); the legs' IK (what the leg references run) reaching it; the nominal joint angles
  inside the joint limits;
- the knees (``legs.<leg>.knee``): the angle from the thigh to the shank about the base's +y
  has the knee direction's sign (:data:`~drake_qmpc.core.leg_kinematics.KNEE_BACKWARD` -1,
  ``KNEE_FORWARD`` +1), as :func:`~drake_qmpc.core.leg_formulas.leg_angles` takes it; the
  knee joint's limits must allow that side, and the stance must bend the knee to it.
"""

from __future__ import annotations

import math

import numpy as np

from drake_qmpc.core.leg_kinematics import (
    KNEE_BACKWARD,
    LEG_NAMES,
    foot_positions,
    leg_ik,
    nominal_foot_positions_base,
)
from drake_qmpc.robots.spec import RobotSpec

__all__ = ["IK_TOLERANCE", "REACH_WARNING", "check_knees", "check_stance"]

#: What a check returns: (level, robot YAML field, message) per finding, the fields of
#: :class:`drake_qmpc.robots.check.Finding`.
Found = list[tuple[str, str, str]]

#: A stance deeper than this fraction of the legs' reach is near-straight: a warning (the
#: knee near its singularity cannot push the base up, nor absorb a step).
REACH_WARNING = 0.95
#: The legs' IK must put each foot within this of the stance's [m].
IK_TOLERANCE = 1e-4

OK, WARNING, ERROR = "OK", "WARNING", "ERROR"
_ROLES = ("ab/ad", "hip", "knee")
_KNEE_WORDS = {KNEE_BACKWARD: "backward", -KNEE_BACKWARD: "forward"}


def _bend(geom, i: int, q_knee):
    """Leg i's angle from the thigh to the shank about +y at knee angle(s) q_knee [rad] (its
    sign is the knee direction, as the IK takes it)."""
    (dkx, _, dkz), (dfx, _, dfz) = geom.knee_offsets[i], geom.foot_offsets[i]
    return geom.axis_signs[i][2] * q_knee - (math.atan2(dkx, dkz) - math.atan2(dfx, dfz))


def _knee_sides(geom, i: int, lo: float, hi: float) -> set[int]:
    """The knee directions (+-1) that leg i's knee limits [lo, hi] allow."""
    sines = np.sin(_bend(geom, i, np.linspace(lo, hi, 721)))
    return {int(np.sign(s)) for s in sines[np.abs(sines) > 1e-3]}


def check_knees(spec: RobotSpec, model) -> tuple[Found, set[str]]:
    """Each leg's knee direction against its knee joint's limits and the stance.

    Returns:
        The findings, and the legs found wrong.
    """
    geom, bad, found = model.geometry, set(), []
    for i, leg in enumerate(LEG_NAMES):
        kd, word = geom.knee_directions[i], spec.legs[leg].knee
        lo, hi = geom.q_lower[i][2], geom.q_upper[i][2]
        joint = model.legs[i].joints[2]
        sides = _knee_sides(geom, i, lo, hi)
        bend = _bend(geom, i, model.q_nominal[3 * i + 2])
        if kd not in sides:
            other = " or ".join(_KNEE_WORDS[s] for s in sorted(sides)) or "no"
            fix = f" (set legs.{leg}.knee: {_KNEE_WORDS[-kd]})" if -kd in sides else ""
            found.append((ERROR, f"legs.{leg}.knee", (
                f"{word}, but the limits [{lo:.3f}, {hi:.3f}] rad of {joint!r} bend the knee "
                f"{other} only{fix}: the legs' IK cannot reach the stance nor a swing")))
            bad.add(leg)
        elif not spec.stance.hip_to_foot > 0 and math.sin(bend) * kd <= 1e-3:
            q = model.q_nominal[3 * i + 2]
            found.append((ERROR, f"legs.{leg}.knee", (
                f"{word}, but stance.joint_angles.{leg} bends it "
                f"{_KNEE_WORDS[-kd] if math.sin(bend) * kd < -1e-3 else 'straight'} "
                f"(knee {q:.3f} rad): the legs' IK would flip it")))
            bad.add(leg)
    if not bad:
        words = [spec.legs[leg].knee for leg in LEG_NAMES]
        summary = (f"all {words[0]}" if len(set(words)) == 1 else
                   ", ".join(f"{leg} {w}" for leg, w in zip(LEG_NAMES, words)))
        found.append((OK, "legs.*.knee", (
            f"{summary}, as the knee joints' limits allow and the stance bends them")))
    return found, bad


def _reach(geom, i: int) -> tuple[float, float, float, float]:
    """Leg i's thigh and shank lengths in its plane, and the shortest and longest
    hip-to-foot distances its knee limits allow on its knee's side [m]."""
    (dkx, _, dkz), (dfx, _, dfz) = geom.knee_offsets[i], geom.foot_offsets[i]
    lk, lf = math.hypot(dkx, dkz), math.hypot(dfx, dfz)
    kd = geom.knee_directions[i]
    q = np.linspace(geom.q_lower[i][2], geom.q_upper[i][2], 2001)
    bend = _bend(geom, i, q)
    side = np.sin(bend) * kd >= -1e-9
    d = np.sqrt(np.maximum(lk * lk + lf * lf + 2.0 * lk * lf * np.cos(bend[side]), 0.0))
    if d.size == 0:
        return lk, lf, 0.0, lk + lf
    return lk, lf, float(d.min()), float(d.max())


def _stance_depths(spec: RobotSpec, model) -> tuple[list[float], np.ndarray]:
    """Each foot's distance from its hip joint in the leg's plane at the stance [m], and the
    stance's foot centers in the base frame (4, 3) [m]."""
    geom, st = model.geometry, spec.stance
    if st.hip_to_foot > 0:
        return [st.hip_to_foot] * 4, nominal_foot_positions_base(geom, st.hip_to_foot)
    target = np.array(foot_positions(np.array(model.q_nominal), geom))
    hips = geom.p_BH + np.array(geom.hip_offsets)
    depths = []
    for i in range(4):
        # The lateral part along the hip axis does not count (ab/ad turns the plane).
        v = target[i] - hips[i]
        w = geom.lateral_offsets[i] - geom.hip_offsets[i][1]
        depths.append(math.sqrt(max(float(v @ v) - w * w, 0.0)))
    return depths, target


def _reach_problem(geom, i: int, h: float) -> tuple[str, str] | None:
    """(level, message) when leg i cannot hold its foot ``h`` from its hip (or only
    straight), else None."""
    lk, lf, d_min, d_max = _reach(geom, i)
    if h > lk + lf + 1e-9:
        return ERROR, (f"the foot {h:.3f} m from the hip is beyond the leg's reach "
                       f"{lk + lf:.3f} m (thigh {lk:.3f} + shank {lf:.3f} m)")
    if h > d_max + 1e-6:
        return ERROR, (f"the foot {h:.3f} m from the hip needs a straighter knee than its "
                       f"limits allow (at most {d_max:.3f} m)")
    if h < d_min - 1e-6:
        return ERROR, (f"the foot {h:.3f} m from the hip needs the knee bent beyond its "
                       f"limits (at least {d_min:.3f} m)")
    if h > REACH_WARNING * (lk + lf):
        return WARNING, (f"the leg nearly straight: {h:.3f} m is {h / (lk + lf):.0%} of its "
                         f"reach {lk + lf:.3f} m (the knee near its singularity cannot push "
                         "the base up)")
    return None


def check_stance(spec: RobotSpec, model, bad_knees: set[str]) -> Found:
    """The stance's depth against each leg's reach, its IK, and the joint limits (the legs
    ``bad_knees`` left out of the first two)."""
    geom = model.geometry
    by_angles = not spec.stance.hip_to_foot > 0
    fld = "stance.joint_angles" if by_angles else "stance.hip_to_foot"
    depths, target = _stance_depths(spec, model)
    per_leg: dict[tuple[str, str, str], list[str]] = {}
    unreachable = set(bad_knees)
    for i, leg in enumerate(LEG_NAMES):
        problem = None if leg in bad_knees else _reach_problem(geom, i, depths[i])
        if problem is None:
            continue
        if problem[0] == ERROR:
            unreachable.add(leg)
        per_leg.setdefault((problem[0], f"{fld}.{leg}" if by_angles else fld, problem[1]),
                           []).append(leg)
    for leg, message in _stance_ik_misses(model, target, unreachable):
        per_leg.setdefault((ERROR, f"{fld}.{leg}" if by_angles else fld, message),
                           []).append(leg)
    # Legs alike give one line: "FL FR RL RR: the foot ...".
    found = [(level, f, f"{' '.join(legs)}: {message}")
             for (level, f, message), legs in per_leg.items()]
    found += _check_joint_limits(spec, model, fld)
    if not found:
        lk, lf, _, _ = _reach(geom, 0)
        depth = (f"{depths[0]:.3f} m" if max(depths) - min(depths) < 5e-4 else
                 f"{min(depths):.3f}-{max(depths):.3f} m")
        found.append((OK, fld, (
            f"the feet {depth} from the hips: "
            f"{max(depths) / (lk + lf):.0%} of the legs' reach {lk + lf:.3f} m (thigh "
            f"{lk:.3f} + shank {lf:.3f} m), inside the joint limits; base at "
            f"{model.nominal_base_height:.3f} m")))
    return found


def _stance_ik_misses(model, target: np.ndarray, skip: set[str]) -> list[tuple[str, str]]:
    """(leg, message) for each leg but ``skip`` whose IK (what the leg references run)
    does not put its foot at the stance's."""
    geom = model.geometry
    q_ik = leg_ik(target, geom=geom)[0]
    miss = np.linalg.norm(np.array(foot_positions(q_ik, geom)) - target, axis=1)
    found = []
    for i, leg in enumerate(LEG_NAMES):
        if leg in skip or not miss[i] > IK_TOLERANCE:
            continue
        at_limit = [f"{_ROLES[j]} {model.legs[i].joints[j]!r} at its limit "
                    f"{q_ik[3 * i + j]:.3f} rad" for j in range(3)
                    if min(abs(q_ik[3 * i + j] - geom.q_lower[i][j]),
                           abs(q_ik[3 * i + j] - geom.q_upper[i][j])) < 1e-9]
        found.append((leg, f"the legs' IK misses the stance's foot by {miss[i]:.3f} m"
                      + (f" ({', '.join(at_limit)})" if at_limit else "")))
    return found


def _check_joint_limits(spec: RobotSpec, model, fld: str) -> Found:
    """The nominal joint angles inside [q_lower, q_upper]."""
    found = []
    for i, leg in enumerate(LEG_NAMES):
        for j in range(3):
            k = 3 * i + j
            q, lo, hi = model.q_nominal[k], model.q_lower[k], model.q_upper[k]
            if not lo - 1e-9 <= q <= hi + 1e-9:
                f = f"stance.joint_angles.{leg}" if fld == "stance.joint_angles" else fld
                found.append((ERROR, f, (
                    f"{leg}'s {_ROLES[j]} angle {q:.3f} rad is outside the limits "
                    f"[{lo:.3f}, {hi:.3f}] rad of {model.legs[i].joints[j]!r}")))
    return found
