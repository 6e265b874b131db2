"""A robot checked against its URDF before it runs: ``qmpc robot check`` and the first step
of ``qmpc run``.

:func:`CheckRobot` loads a robot YAML (or takes the plant a run built from it) and returns a
:class:`RobotCheck`: one :class:`Finding` a check, each ``OK``, ``WARNING`` or ``ERROR``
with the robot YAML field it is about, in plain words:

1. **stance**: ``stance.hip_to_foot`` within the legs' reach (thigh + shank, and what the
   knee's limits allow), not near-straight (above :data:`REACH_WARNING` of the reach), and
   reached by the legs' IK; ``stance.joint_angles`` and the nominal joint angles inside
   the joint limits;
2. **knees**: each leg's ``legs.<leg>.knee`` (backward / forward: the sign of the angle from
   the thigh to the shank, :data:`~drake_qmpc.core.leg_kinematics.KNEE_BACKWARD`) allowed
   by its knee joint's limits, and the stance's knee bent that way;
3. **masses and inertias**: the total mass positive and finite, every body's mass >= 0,
   every inertia about its center of mass positive semidefinite and within the triangle
   inequality, the composite inertia positive definite;
4. **effort**: the joint torques that hold the robot up at its stance, its weight on the
   four feet (vertical forces balancing it about its center of mass, ``tau = -(tau_g +
   J^T f)`` with Drake's foot Jacobians and the legs' own gravity), against the effort
   limits, with a margin of :data:`EFFORT_MARGIN`; and on two diagonal feet, as a trot;
5. **feet and base box** (:mod:`drake_qmpc.robots.check_geometry`): the feet in the base
   frame, mirrored left-right and level; the foot spheres where the URDF's collision
   spheres are; ``base_box`` against the URDF's collision geometry of the base; the base's
   contact geometry above the ground at the stance.

The result also holds the model's numbers as a table (:attr:`RobotCheck.table`: mass,
stance height, leg lengths, limits) and the stance as points for a picture
(:func:`drake_qmpc.robots.stance_picture.WriteStancePicture`).

A run calls the same checks on the plant it builds (:meth:`RobotCheck.raise_errors`): a
robot with an error fails in seconds with the reason, not with a fall.
"""

from __future__ import annotations

import logging
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.leg_kinematics import (
    LEG_NAMES,
)
from drake_qmpc.core.robot_scaling import derived_defaults
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.check_geometry import (
    base_contact_boxes,
    check_base_box,
    check_feet,
    stance_frames,
)
from drake_qmpc.robots.check_stance import check_knees, check_stance
from drake_qmpc.robots.loading import AddedQuadruped, AddQuadruped, SetStandingState
from drake_qmpc.robots.spec import RobotSpec, load_robot_spec, resolve_urdf
from drake_qmpc.robots.urdf import WithUrdfGeometry
from drake_qmpc.yaml_schema import merged

__all__ = [
    "EFFORT_MARGIN",
    "ERROR",
    "LIGHT_LINK",
    "OK",
    "WARNING",
    "CheckRobot",
    "Finding",
    "RobotCheck",
]

OK, WARNING, ERROR = "OK", "WARNING", "ERROR"
#: The effort limits should hold the robot standing with this margin (the MPC's forces
#: swing above the static share, and a trot puts the weight on two feet).
EFFORT_MARGIN = 1.5
#: A link lighter than this fraction of the robot's mass with an unphysical inertia is
#: noted, not an error (published URDFs carry such placeholder links of 1e-6 kg, and
#: sensors): Drake replaces the inertia, which changes the dynamics by little.
LIGHT_LINK = 0.01

_ROLES = ("ab/ad", "hip", "knee")


@dataclass(frozen=True)
class Finding:
    """One check's outcome."""

    # OK, WARNING or ERROR.
    level: str
    # The robot YAML field it is about (e.g. "legs.FL.knee", "stance.hip_to_foot").
    field: str
    # What was found, in plain words.
    message: str

    def __str__(self) -> str:
        return f"{self.level:<8} {self.field}: {self.message}"


@dataclass
class RobotCheck:
    """The findings of :func:`CheckRobot`, and what a report and a picture show."""

    # The robot's name and YAML file.
    robot: str
    source: Path | None
    findings: list[Finding] = field(default_factory=list)
    # The model's numbers: (what, value with its unit) rows.
    table: list[tuple[str, str]] = field(default_factory=list)
    # The scenario defaults a run of the robot gets: (field, value, where it comes from:
    # "derived" from the robot, or "robot YAML") rows.
    defaults: list[tuple[str, str, str]] = field(default_factory=list)
    # The stance, in the base frame [m]: per leg (FL, FR, RL, RR) the names and positions
    # of its ab/ad, hip and knee joints and its foot center.
    legs: dict[str, list[tuple[str, tuple[float, float, float]]]] = field(default_factory=dict)
    # The base's contact geometry as boxes (lower and upper corner in B [m]).
    base_boxes: list[tuple[tuple[float, ...], tuple[float, ...]]] = field(default_factory=list)
    foot_radius: float = 0.0
    # Base origin above the ground at the stance [m].
    stance_height: float = 0.0

    def report(self) -> str:
        """The findings, one line each, and the model's table, as ``qmpc robot check``
        prints them."""
        width = max((len(what) for what, _ in self.table), default=0)
        wide = max((len(what) for what, _, _ in self.defaults), default=0)
        wider = max((len(value) for _, value, _ in self.defaults), default=0)
        errors, warnings = len(self.errors), len(self.warnings)
        count = f"{errors} error{'s' * (errors != 1)}, {warnings} warning{'s' * (warnings != 1)}"
        return "\n".join([
            f"robot {self.robot} ({self.source})",
            *(f"  {finding}" for finding in self.findings),
            "", "the model:",
            *(f"  {what.ljust(width)}  {value}" for what, value in self.table),
            "", _DEFAULTS_TITLE,
            *(f"  {what.ljust(wide)}  {value.ljust(wider)}  {source}"
              for what, value, source in self.defaults),
            "", count])

    @property
    def errors(self) -> list[Finding]:
        return [f for f in self.findings if f.level == ERROR]

    @property
    def warnings(self) -> list[Finding]:
        return [f for f in self.findings if f.level == WARNING]

    def raise_errors(self, log: logging.Logger | None = None) -> None:
        """Log each warning once (on ``log``, by default the ``drake_qmpc`` logger) and raise
        on the first errors.

        Raises:
            ConfigError: naming the robot's file, each error's field and what is wrong.
        """
        log = log or logging.getLogger("drake_qmpc")
        where = self.source.name if self.source is not None else self.robot
        for finding in self.warnings:
            log.warning("%s: robot check: %s: %s", where, finding.field, finding.message)
        if self.errors:
            what = "; ".join(f"{f.field}: {f.message}" for f in self.errors)
            raise ConfigError(f"{where}: robot check: {what} (see qmpc robot check "
                              f"{self.source or self.robot})")


def CheckRobot(robot: RobotSpec | str | os.PathLike, added: AddedQuadruped | None = None,
               *, meshes: bool = True) -> RobotCheck:
    """Check a robot (see the module docstring).

    Args:
        robot: a robot YAML's spec, or a robot name (``models/``) or YAML path.
        added: the robot's plant as :func:`~drake_qmpc.robots.loading.AddQuadruped` built
            it from ``robot`` (a run's); None builds one.
        meshes: compare ``base_box`` with a URDF collision mesh too (reads the mesh file,
            which needs the ``robots`` extra; a run skips it).

    Returns:
        The findings, the model's table and the stance's points.

    Raises:
        ConfigError: the robot does not load (unknown robot, bad YAML, a joint or frame
            the URDF lacks): the error a run would give.
    """
    spec = robot if isinstance(robot, RobotSpec) else load_robot_spec(robot)
    if added is None:
        added = AddQuadruped(DiagramBuilder(), spec)
    spec = WithUrdfGeometry(spec)  # (foot_radius, base_box as the plant has them)
    plant, model = added.plant, added.model
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, model)
    urdf = ET.fromstring(resolve_urdf(spec).read_bytes())
    result = RobotCheck(robot=spec.name, source=spec.source, foot_radius=model.foot_radius,
                        stance_height=model.nominal_base_height)
    knees, bad_knees = check_knees(spec, model)
    result.findings += [Finding(*f) for f in knees]
    result.findings += [Finding(*f) for f in check_stance(spec, model, bad_knees)]
    _check_inertias(result, model, urdf)
    _check_effort(result, plant, context, model)
    result.legs = stance_frames(plant, context, model)
    boxes = base_contact_boxes(added)
    result.base_boxes = [(tuple(lo), tuple(hi)) for lo, hi in boxes]
    result.findings += [Finding(*f) for f in check_feet(spec, added, context, urdf, result.legs)]
    result.findings += [Finding(*f) for f in check_base_box(spec, added, urdf, boxes,
                                                            meshes=meshes)]
    result.table = _model_table(model, spec)
    _check_defaults(result, spec, model)
    return result


# ---------------------------------------------------------------------------------------
# 3: masses and inertias.


def _inertia_problem(I: np.ndarray) -> str:
    """What makes a rotational inertia (about its center of mass) unphysical, or ''."""
    if not np.all(np.isfinite(I)):
        return "not finite"
    if np.max(np.abs(I - I.T)) > 1e-9 * max(np.max(np.abs(I)), 1e-12):
        return "not symmetric"
    moments = np.linalg.eigvalsh(I)
    tol = 1e-9 * max(float(np.max(np.abs(moments))), 1e-12)
    if moments[0] < -tol:
        return f"not positive semidefinite (principal moments {_fmt(moments, '.3g')})"
    a, b, c = moments
    if a + b < c - tol:
        return (f"breaks the triangle inequality (principal moments {_fmt(moments, '.3g')}: "
                f"{a:.3g} + {b:.3g} < {c:.3g})")
    return ""


def _urdf_inertials(urdf: ET.Element):
    """Each URDF link's (name, mass [kg], inertia about its center of mass (3, 3) [kg m^2])
    as written (Drake's parser replaces an unphysical inertia by another, with a warning
    that AddQuadruped quiets: the URDF's own numbers are checked)."""
    for link in urdf.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass, inertia = inertial.find("mass"), inertial.find("inertia")
        attrib = inertia.attrib if inertia is not None else {}
        try:
            m = float(mass.get("value")) if mass is not None else 0.0
            i = {k: float(attrib.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        except (TypeError, ValueError):
            m, i = math.nan, dict.fromkeys(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"), math.nan)
        yield link.get("name"), m, np.array([[i["ixx"], i["ixy"], i["ixz"]],
                                             [i["ixy"], i["iyy"], i["iyz"]],
                                             [i["ixz"], i["iyz"], i["izz"]]])


def _check_inertias(result: RobotCheck, model, urdf: ET.Element) -> None:
    found = []
    if not (math.isfinite(model.mass) and model.mass > 0):
        found.append(Finding(ERROR, "urdf", f"the robot's total mass is {model.mass} kg"))
    light = []  # links too light to matter whose inertia is unphysical
    for name, mass, inertia in _urdf_inertials(urdf):
        if not (math.isfinite(mass) and mass >= 0):
            found.append(Finding(ERROR, "urdf", f"link {name!r} has mass {mass} kg"))
            continue
        # (Links of a milligram stand for frames: their inertia does not matter at all.)
        problem = _inertia_problem(inertia) if mass > 1e-3 else ""
        if problem and mass >= LIGHT_LINK * model.mass:
            found.append(Finding(ERROR, "urdf", (
                f"link {name!r} ({mass:.3g} kg): its inertia {problem} (Drake replaces it "
                "by another)")))
        elif problem:
            light.append(name)
    composite = np.array(model.composite_inertia)
    problem = _inertia_problem(composite)
    moments = np.linalg.eigvalsh(composite)
    if problem or not moments[0] > 0:
        found.append(Finding(ERROR, "urdf", (
            f"the robot's composite inertia {problem or 'is singular'}")))
    if not any(f.level != OK for f in found):
        legs = model.leg_inertia.leg_masses if model.leg_inertia is not None else ()
        leg_text = (f", legs {_fmt(legs, '.2f')} kg" if legs else "")
        but = (f" (but for {len(light)} links lighter than {LIGHT_LINK:.0%} of the mass, "
               f"whose inertias Drake replaces: {', '.join(light)})" if light else "")
        found.append(Finding(OK, "urdf", (
            f"mass {model.mass:.2f} kg{leg_text}; every link's mass and inertia "
            f"physical{but}; composite principal moments {_fmt(moments, '.3f')} kg m^2")))
    result.findings += found


# ---------------------------------------------------------------------------------------
# 4: the effort to stand.


def _standing_torques(plant, context, model, feet_forces: np.ndarray) -> np.ndarray:
    """The 12 joint torques (canonical order) holding the legs still with the vertical
    forces ``feet_forces`` (4,) [N] on the feet: ``-(tau_g + sum_i J_i^T f_i)``."""
    world = plant.world_frame()
    tau = np.array(plant.CalcGravityGeneralizedForces(context))
    for leg, f in zip(model.legs, feet_forces):
        J = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, plant.GetFrameByName(leg.foot_frame),
            np.zeros(3), world, world)
        tau += J[2] * f
    return -tau[model.v_indices]


def _feet_forces(plant, context, model) -> np.ndarray:
    """The vertical forces on the four feet that balance the robot standing (its base's
    six equations; the least-norm solution) [N]."""
    world = plant.world_frame()
    base = slice(model.base_v_start, model.base_v_start + 6)
    A = np.stack([plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, plant.GetFrameByName(leg.foot_frame), np.zeros(3),
        world, world)[2, base] for leg in model.legs], axis=1)
    tau_g = np.array(plant.CalcGravityGeneralizedForces(context))[base]
    return np.linalg.lstsq(A, -tau_g, rcond=None)[0]


def _check_effort(result: RobotCheck, plant, context, model) -> None:
    limits = np.array(model.effort_limits)
    forces = _feet_forces(plant, context, model)
    weight = float(np.sum(forces))
    standing = np.abs(_standing_torques(plant, context, model, forces))
    trot = np.maximum.reduce([
        np.abs(_standing_torques(plant, context, model, 0.5 * weight * np.array(pair)))
        for pair in ((1, 0, 0, 1), (0, 1, 1, 0))])
    ratios = limits / np.maximum(standing, 1e-12)
    k = int(np.argmin(ratios))
    leg, joint = LEG_NAMES[k // 3], _ROLES[k % 3]
    fld = "actuators.effort_limits"
    where = (f"the most loaded joint, {leg}'s {joint} {model.joint_names[k]!r}, needs "
             f"{standing[k]:.2f} of {limits[k]:.2f} N m")
    found = []
    if np.min(forces) < 0:
        found.append(Finding(WARNING, "stance", (
            f"the center of mass is past the feet's support: the feet would carry "
            f"{_fmt(forces, '.1f')} N (a foot pulling)")))
    if ratios[k] < 1.0:
        found.append(Finding(ERROR, fld, (
            f"too weak to stand: {where} (the weight {weight:.1f} N on four feet, "
            f"{ratios[k]:.2f}x)")))
    elif ratios[k] < EFFORT_MARGIN:
        found.append(Finding(WARNING, fld, (
            f"standing leaves a margin of {ratios[k]:.2f}x only (under {EFFORT_MARGIN}x): "
            f"{where}")))
    trot_ratios = limits / np.maximum(trot, 1e-12)
    t = int(np.argmin(trot_ratios))
    trot_ratio = float(trot_ratios[t])
    if ratios[k] >= 1.0 and trot_ratio < 1.0:
        found.append(Finding(WARNING, fld, (
            f"it can stand but not trot: on two diagonal feet {LEG_NAMES[t // 3]}'s "
            f"{_ROLES[t % 3]} {model.joint_names[t]!r} needs {trot[t]:.2f} of "
            f"{limits[t]:.2f} N m ({trot_ratio:.2f}x)")))
    if not found:
        found.append(Finding(OK, fld, (
            f"standing, the weight {weight:.1f} N on the feet {_fmt(forces, '.1f')} N, "
            f"{where}: a {ratios[k]:.1f}x margin ({trot_ratio:.1f}x on two diagonal feet, "
            "as in a trot)")))
    result.findings += found


# ---------------------------------------------------------------------------------------
# 6: the model's numbers.


def _model_table(model, spec: RobotSpec) -> list[tuple[str, str]]:
    """The model's numbers, one (what, value) row each; per-leg values grouped by legs."""
    geom = model.geometry
    lengths = [(math.hypot(k[0], k[2]), math.hypot(f[0], f[2]))
               for k, f in zip(geom.knee_offsets, geom.foot_offsets)]
    hips = geom.p_BH
    limits = [tuple((model.q_lower[k], model.q_upper[k]) for k in range(3 * i, 3 * i + 3))
              for i in range(4)]
    return [
        ("mass", f"{model.mass:.2f} kg"),
        ("stance height", f"{model.nominal_base_height:.3f} m (base origin above the ground)"),
        ("thigh, shank", _per_leg(lengths, lambda r: f"{r[0]:.3f}, {r[1]:.3f} m")),
        ("hips (ab/ad joints)", (f"{np.ptp(hips[:, 0]):.3f} m front-rear, "
                                 f"{np.ptp(hips[:, 1]):.3f} m left-right")),
        ("foot radius", f"{model.foot_radius:.3f} m"),
        ("knees", _per_leg([spec.legs[leg].knee for leg in LEG_NAMES], str)),
        ("joint limits (ab/ad, hip, knee)", _per_leg(limits, lambda r: ", ".join(
            f"[{a:.2f}, {b:.2f}]" for a, b in r) + " rad")),
        ("velocity limits", _per_leg(_rows(model.velocity_limits), lambda r: ", ".join(
            f"{v:g}" for v in r) + " rad/s")),
        ("effort limits", _per_leg(_rows(model.effort_limits), lambda r: ", ".join(
            f"{v:g}" for v in r) + " N m")),
        ("composite inertia", (f"principal moments "
                               f"{_fmt(np.linalg.eigvalsh(model.composite_inertia), '.3f')} "
                               "kg m^2")),
    ]


def _flat(tree: dict, prefix: str = "") -> dict[str, object]:
    """A nested mapping's leaves by dotted path."""
    out = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _text(value) -> str:
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_text(v) for v in value) + "]"
    return f"{value:.4g}" if isinstance(value, float) else str(value)


_DEFAULTS_TITLE = ("the defaults a run gets (derived from the robot, the robot YAML's "
                   "defaults over them; a scenario file's over both):")
#: A reference's base height this far from the stance's is a warning [m].
BASE_HEIGHT_TOLERANCE = 0.02


def _check_defaults(result: RobotCheck, spec: RobotSpec, model) -> None:
    """6: the scenario defaults the robot gets (:func:`~drake_qmpc.core.robot_scaling.
    derived_defaults`, its YAML's ``defaults`` over them), and the references' base height
    against the stance's, and inside the command's height range."""
    try:
        derived = derived_defaults(model)
    except ValueError as err:
        result.findings.append(Finding(ERROR, "stance", f"no defaults derive from it: {err}"))
        return
    given, derived_flat = _flat(spec.defaults or {}), _flat(derived)
    gets = _flat(merged(derived, spec.defaults or {}))
    for path, value in gets.items():
        source = "derived"
        if path in given:
            source = "robot YAML" + (f" (derived: {_text(derived_flat[path])})"
                                     if path in derived_flat and derived_flat[path] != value
                                     else "")
        result.defaults.append((path, _text(value), source))
    h, found = model.nominal_base_height, []
    lo, hi = gets.get("command_limits.height_min"), gets.get("command_limits.height_max")
    for path, value in gets.items():
        if not path.endswith(".base_height") or not isinstance(value, (int, float)):
            continue
        if abs(value - h) > BASE_HEIGHT_TOLERANCE:
            found.append(Finding(WARNING, f"defaults.{path}", (
                f"{value:.3f} m, but the stance puts the base at {h:.3f} m: the references "
                f"hold it {abs(value - h):.3f} m {'lower' if value < h else 'higher'}")))
    if lo is not None and hi is not None and not lo <= h <= hi:
        found.append(Finding(WARNING, "defaults.command_limits", (
            f"the command's height range [{lo:.3f}, {hi:.3f}] m leaves out the stance height "
            f"{h:.3f} m: a commanded run moves the base to it")))
    if not found:
        found.append(Finding(OK, "defaults", (
            f"the references' base height is the stance's ({h:.3f} m), inside the command's "
            f"height range [{lo:.3f}, {hi:.3f}] m")))
    result.findings += found


def _rows(values) -> list[tuple[float, ...]]:
    return [tuple(values[3 * i:3 * i + 3]) for i in range(4)]


def _per_leg(rows: list, text) -> str:
    """``text`` of each leg's row, legs with equal texts grouped ("FL, FR: ...; RL, RR:
    ..."); one text when every leg's is the same."""
    groups: dict[str, list[str]] = {}
    for leg, row in zip(LEG_NAMES, rows):
        groups.setdefault(text(row), []).append(leg)
    if len(groups) == 1:
        return next(iter(groups))
    return "; ".join(f"{' '.join(legs)}: {t}" for t, legs in groups.items())


def _fmt(values, spec: str) -> str:
    return "(" + ", ".join(format(float(v), spec) for v in values) + ")"
