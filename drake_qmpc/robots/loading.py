"""A robot YAML into a Drake MultibodyPlant, and the :class:`QuadrupedModel` read back from it.

:func:`AddQuadruped` parses the robot's URDF and makes good, in code, what published URDFs
lack:

- **actuators**: one per leg joint that has none, with the URDF's effort limit (or the
  YAML's ``actuators.effort_limits``); the YAML's rotor inertia and gear ratio on every leg
  actuator (Drake adds the reflected inertia ``gear_ratio^2 * rotor_inertia`` to the joint,
  which keeps explicit joint PD stable at a 1 ms step with light links);
- **contact geometry** (``replace_collision``): the URDF's collision geometry (often meshes
  Drake cannot use for contact) is dropped, and one sphere at each foot frame and one box
  on the base (the fall monitor's body contact) take its place; collisions among the
  robot's own geometries are filtered out;
- **visual meshes**: a copy of the URDF whose meshes Drake reads
  (:func:`drake_qmpc.robots.meshes.DrakeReadableUrdf`) where that module is available;
  else meshes Drake cannot read are dropped with one warning line.

:func:`QuadrupedModelFromPlant` then fills the model from the finalized plant: indices,
limits, leg geometry, nominal stance and height, mass, composite and base inertia, and
the legs' mass distribution (:class:`~drake_qmpc.core.model.LegInertia`, for the joint
torques' gravity compensation).
"""

import logging
import math
from typing import NamedTuple

import numpy as np
from pydrake.geometry import (
    Box,
    CollisionFilterDeclaration,
    GeometrySet,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, JointActuatorIndex, ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder

from drake_qmpc.core.leg_kinematics import (
    KNEE_BACKWARD,
    KNEE_FORWARD,
    LEG_NAMES,
    LegGeometry,
    nominal_joint_positions,
)
from drake_qmpc.core.model import LegInertia, LegModel, QuadrupedModel
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.environment import AddGround, AddPayload, ContactProperties, PlantConfig
from drake_qmpc.robots.kinematics import LegGeometryFromPlant
from drake_qmpc.robots.spec import (
    DEFAULT_ROBOT,
    RobotSpec,
    example_robot_data_root,
    load_robot_spec,
    resolve_urdf,
)
from drake_qmpc.robots.urdf import (
    HarmlessParserWarnings,
    ReadableUrdf,
    UrdfEffortLimits,
    UrdfText,
    WithUrdfGeometry,
)

__all__ = [
    "AddQuadruped",
    "AddRobot",
    "AddedQuadruped",
    "CalcFootPositionsInWorld",
    "LoadQuadrupedModel",
    "QuadrupedModelFromPlant",
    "SetStandingState",
]

_log = logging.getLogger(__name__)

#: Mesh files Drake's renderers and Meshcat read.
_READABLE_MESHES = (".obj", ".gltf")


class AddedQuadruped(NamedTuple):
    """What :func:`AddQuadruped` built (unpacks as a tuple)."""

    plant: MultibodyPlant
    scene_graph: SceneGraph
    model_instance: ModelInstanceIndex
    model: QuadrupedModel


def AddQuadruped(
    builder: DiagramBuilder,
    spec: RobotSpec | str = DEFAULT_ROBOT,
    plant_config: PlantConfig | None = None,
    *,
    payload=None,
    terrain=None,
) -> AddedQuadruped:
    """Adds the robot of ``spec`` on the ground to ``builder``, finalizes the plant and
    reads its model.

    Args:
        builder: receives the plant and scene graph.
        spec: a robot YAML's spec, or a robot name or YAML path.
        plant_config: plant options; ``PlantConfig()`` if None.
        payload: a :class:`drake_qmpc.robots.environment.Payload` welded to the base (not part
            of the model's mass), or None.
        terrain: a :class:`drake_qmpc.robots.environment.Terrain`, or None for flat ground.

    Raises:
        ConfigError: the robot is unknown, its URDF is missing, or the YAML names a joint,
            frame or body the URDF lacks (naming the YAML field).
    """
    if not isinstance(spec, RobotSpec):
        spec = load_robot_spec(spec)
    spec = WithUrdfGeometry(spec)
    config = plant_config or PlantConfig()
    config.validate()
    plant, scene_graph = AddMultibodyPlant(config.multibody, builder)
    model_instance = AddRobot(plant, spec)
    AddGround(plant, config, terrain)
    if payload is not None and payload.mass > 0:
        AddPayload(plant, payload, plant.GetBodyByName(spec.base_body, model_instance))
    plant.Finalize()
    _FilterSelfCollisions(plant, scene_graph, model_instance)
    model = QuadrupedModelFromPlant(plant, spec, model_instance)
    return AddedQuadruped(plant, scene_graph, model_instance, model)


def LoadQuadrupedModel(spec: RobotSpec) -> QuadrupedModel:
    """The :class:`QuadrupedModel` of ``spec`` alone (on flat ground, no payload), as
    :func:`AddQuadruped` reads it; remembered per robot (its spec and its URDF's
    modification time), so that a scenario's robot-derived defaults and the run's diagram
    do not each parse the URDF.

    Raises:
        ConfigError: as :func:`AddQuadruped`.
    """
    key = (repr(spec), resolve_urdf(spec).stat().st_mtime_ns)
    model = _MODELS.get(key)
    if model is None:
        if len(_MODELS) >= 16:
            _MODELS.pop(next(iter(_MODELS)))
        model = _MODELS[key] = AddQuadruped(DiagramBuilder(), spec).model
    return model


#: LoadQuadrupedModel's models by (repr of the spec, URDF modification time).
_MODELS: dict[tuple[str, int], QuadrupedModel] = {}


def AddRobot(plant: MultibodyPlant, spec: RobotSpec) -> ModelInstanceIndex:
    """Parses the robot's URDF into ``plant`` (not finalized) and adds what it lacks:
    actuators, foot frames, contact geometry (see the module docstring)."""
    spec = WithUrdfGeometry(spec)
    urdf, text = UrdfText(spec)
    parser = Parser(plant)
    packages = {}
    if spec.is_example_robot_data:
        packages["example-robot-data"] = example_robot_data_root()
    for name, root in packages.items():
        parser.package_map().Add(name, str(root))
    readable = ReadableUrdf(urdf, text, packages, drop_collisions=spec.replace_collision)
    drake_log = logging.getLogger("drake")
    quiet = HarmlessParserWarnings()
    drake_log.addFilter(quiet)
    try:
        (model_instance,) = parser.AddModels(file_name=str(readable))
    except RuntimeError as err:
        raise ConfigError(f"{spec.source}: urdf: Drake cannot parse {urdf.name}: "
                          f"{' '.join(str(err).split())}") from None
    finally:
        drake_log.removeFilter(quiet)
    where = spec.source.name if spec.source is not None else spec.name
    if not plant.HasBodyNamed(spec.base_body, model_instance):
        raise ConfigError(f"{where}: base_body: no body {spec.base_body!r} in {urdf.name}")
    efforts = UrdfEffortLimits(urdf)
    _AddActuators(plant, spec, model_instance, efforts, where, urdf.name)
    for leg in LEG_NAMES:
        frame = _FootFrame(plant, spec, leg, model_instance, where, urdf.name)
        if spec.replace_collision:
            X_BF = frame.GetFixedPoseInBodyFrame()
            plant.RegisterCollisionGeometry(frame.body(), X_BF, Sphere(spec.foot_radius),
                                            f"{leg}_foot_collision", ContactProperties())
    if spec.replace_collision:
        base = plant.GetBodyByName(spec.base_body, model_instance)
        plant.RegisterCollisionGeometry(base, RigidTransform(np.array(spec.base_box_center)),
                                        Box(*spec.base_box), "base_collision",
                                        ContactProperties())
    return model_instance


def _LegJoint(plant, spec: RobotSpec, leg: str, k: int, model_instance, where, urdf_name):
    name = spec.legs[leg].joints[k]
    if not plant.HasJointNamed(name, model_instance):
        raise ConfigError(f"{where}: legs.{leg}.joints[{k}]: no joint {name!r} in {urdf_name}")
    joint = plant.GetJointByName(name, model_instance)
    if joint.num_velocities() != 1 or joint.type_name() != "revolute":
        raise ConfigError(f"{where}: legs.{leg}.joints[{k}]: {name!r} is a "
                          f"{joint.type_name()} joint, not a revolute one")
    return joint


def _AddActuators(plant, spec: RobotSpec, model_instance, efforts: dict, where: str,
                  urdf_name: str) -> None:
    existing = {}
    for i in range(plant.num_actuators()):  # (GetJointActuatorIndices needs a finalized plant)
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        if actuator.model_instance() == model_instance:
            existing[actuator.joint().name()] = actuator
    act = spec.actuators
    for leg in LEG_NAMES:
        for k in range(3):
            joint = _LegJoint(plant, spec, leg, k, model_instance, where, urdf_name)
            actuator = existing.get(joint.name())
            limit = act.effort_limits[k] if act.effort_limits else efforts.get(joint.name())
            if actuator is None:
                if limit is None or not limit > 0:
                    raise ConfigError(
                        f"{where}: actuators.effort_limits: {urdf_name} gives joint "
                        f"{joint.name()!r} no effort limit; set actuators.effort_limits")
                actuator = plant.AddJointActuator(f"{joint.name()}_motor", joint, limit)
            elif act.effort_limits:
                actuator.set_effort_limit(limit)
            if not math.isfinite(actuator.effort_limit()):
                raise ConfigError(f"{where}: actuators.effort_limits: joint {joint.name()!r} "
                                  "has no finite effort limit; set actuators.effort_limits")
            if act.rotor_inertia > 0:
                actuator.set_default_rotor_inertia(act.rotor_inertia)
            if act.gear_ratio > 0:
                actuator.set_default_gear_ratio(act.gear_ratio)


def _FootFrameName(spec: RobotSpec, leg: str) -> str:
    leg_spec = spec.legs[leg]
    return leg_spec.foot_frame if not any(leg_spec.foot_offset) else f"{leg}_foot_center"


def _FootFrame(plant, spec: RobotSpec, leg: str, model_instance, where: str, urdf_name: str):
    """The frame at the foot sphere's center (added if the YAML gives an offset)."""
    leg_spec = spec.legs[leg]
    if not plant.HasFrameNamed(leg_spec.foot_frame, model_instance):
        raise ConfigError(f"{where}: legs.{leg}.foot_frame: no frame {leg_spec.foot_frame!r} "
                          f"in {urdf_name}")
    frame = plant.GetFrameByName(leg_spec.foot_frame, model_instance)
    if not any(leg_spec.foot_offset):
        return frame
    return plant.AddFrame(FixedOffsetFrame(
        _FootFrameName(spec, leg), frame, RigidTransform(np.array(leg_spec.foot_offset)),
        model_instance))


def _FilterSelfCollisions(plant: MultibodyPlant, scene_graph: SceneGraph,
                          model_instance) -> None:
    """No contact among the robot's own geometries (legs and body)."""
    ids = [g for body in plant.GetBodyIndices(model_instance)
           for g in plant.GetCollisionGeometriesForBody(plant.get_body(body))]
    if len(ids) > 1:
        scene_graph.collision_filter_manager().Apply(
            CollisionFilterDeclaration().ExcludeWithin(GeometrySet(ids)))


# ---------------------------------------------------------------------------------------
# The model.


def QuadrupedModelFromPlant(plant: MultibodyPlant, spec: RobotSpec,
                            model_instance: ModelInstanceIndex) -> QuadrupedModel:
    """The :class:`QuadrupedModel` of the robot ``spec`` in the finalized ``plant``.

    Raises:
        ConfigError: the base is not the plant's floating body, or the legs' kinematics
            cannot be read (naming the YAML field).
    """
    spec = WithUrdfGeometry(spec)
    where = spec.source.name if spec.source is not None else spec.name
    base = plant.GetBodyByName(spec.base_body, model_instance)
    if not base.is_floating_base_body() or not base.has_quaternion_dofs():
        raise ConfigError(f"{where}: base_body: {spec.base_body!r} is not the plant's "
                          "quaternion floating body (name the URDF's root link)")
    legs, lower, upper, vmax, effort = [], [], [], [], []
    actuators = {plant.get_joint_actuator(i).joint().index(): plant.get_joint_actuator(i)
                 for i in plant.GetJointActuatorIndices(model_instance)}
    for leg in LEG_NAMES:
        joints = [plant.GetJointByName(n, model_instance) for n in spec.legs[leg].joints]
        acts = [actuators[j.index()] for j in joints]
        legs.append(LegModel(
            name=leg, joints=tuple(j.name() for j in joints),
            q_index=tuple(int(j.position_start()) for j in joints),
            v_index=tuple(int(j.velocity_start()) for j in joints),
            u_index=tuple(int(a.input_start()) for a in acts),
            foot_frame=_FootFrameName(spec, leg)))
        lower += [float(j.position_lower_limits()[0]) for j in joints]
        upper += [float(j.position_upper_limits()[0]) for j in joints]
        vmax += [float(j.velocity_upper_limits()[0]) for j in joints]
        effort += [float(a.effort_limit()) for a in acts]
    context = plant.CreateDefaultContext()
    geometry = _LegGeometry(plant, context, spec, legs, where)
    leg_inertia = _LegInertia(plant, context, base, legs, geometry, model_instance, where)
    q_nominal = _NominalJointAngles(spec, geometry)
    partial = {
        "name": spec.name, "base_body": spec.base_body, "legs": tuple(legs),
        "geometry": geometry, "foot_radius": float(spec.foot_radius),
        "q_lower": tuple(lower), "q_upper": tuple(upper), "velocity_limits": tuple(vmax),
        "effort_limits": tuple(effort), "q_nominal": tuple(float(a) for a in q_nominal),
        "plant_nq": plant.num_positions(), "plant_nv": plant.num_velocities(),
        "plant_nu": plant.num_actuated_dofs(),
        "base_q_start": int(base.floating_positions_start()),
        "base_v_start": int(base.floating_velocities_start_in_v()),
        "leg_inertia": leg_inertia}
    # Height: the lowest foot sphere touching flat ground, to a micrometre (so that a
    # YAML's 0.28 m depth and 0.02 m radius make 0.30 m, not 0.30000000000000004).
    stub = QuadrupedModel(**partial, nominal_base_height=1.0, mass=1.0, com_B=(0.0,) * 3,
                          composite_inertia=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)),
                          base_inertia=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)))
    SetStandingState(plant, context, stub, base_height=0.0)
    z_feet = CalcFootPositionsInWorld(plant, context, stub)[:, 2]
    height = round(float(spec.foot_radius - np.min(z_feet)), 6)
    SetStandingState(plant, context, stub, base_height=height)
    mass = float(plant.CalcTotalMass(context, [model_instance]))
    robot_bodies = list(plant.GetBodyIndices(model_instance))
    M = plant.CalcSpatialInertia(context, base.body_frame(), robot_bodies)
    welded = [b.index() for b in plant.GetBodiesWeldedTo(base)
              if b.model_instance() == model_instance]
    M_base = plant.CalcSpatialInertia(context, base.body_frame(), welded)
    imu = {}
    if spec.imu_frame:
        if not plant.HasFrameNamed(spec.imu_frame, model_instance):
            raise ConfigError(f"{where}: imu_frame: no frame {spec.imu_frame!r} in the URDF")
        frame = plant.GetFrameByName(spec.imu_frame, model_instance)
        if frame.body().index() not in [b.index() for b in plant.GetBodiesWeldedTo(base)]:
            raise ConfigError(f"{where}: imu_frame: {spec.imu_frame!r} is not fixed on the "
                              f"base body {spec.base_body!r}")
        X_BI = frame.CalcPose(context, base.body_frame())
        imu = {"imu_rotation_B": tuple(float(a) for a in X_BI.rotation().matrix().reshape(-1)),
               "imu_position_B": tuple(float(a) for a in X_BI.translation())}
    return QuadrupedModel(
        **partial, **imu, nominal_base_height=height, mass=mass,
        com_B=tuple(float(a) for a in M.get_com()),
        composite_inertia=_Rows(M.Shift(M.get_com()).CalcRotationalInertia()),
        base_inertia=_Rows(M_base.Shift(M_base.get_com()).CalcRotationalInertia()))


def _LegInertia(plant, context, base, legs: list[LegModel], geometry: LegGeometry,
                model_instance, where: str) -> LegInertia:
    """The legs' mass distribution: each body of the robot goes to the stage of the first
    leg joint on its path to the base (the bodies welded to a leg link, such as rotors and
    feet, merge into it; bodies welded to the base belong to no leg), with its default
    mass and center of mass expressed in the base frame at the zero configuration,
    relative to the joint origins of ``geometry``."""
    context = context.Clone()
    stage_of = {}
    for i, leg in enumerate(legs):
        for k, name in enumerate(leg.joints):
            joint = plant.GetJointByName(name, model_instance)
            stage_of[joint.index()] = (i, k)
            joint.set_angle(context, 0.0)
    inboard = {}
    for index in plant.GetJointIndices(model_instance):
        joint = plant.get_joint(index)
        inboard[joint.child_body().index()] = joint
    moment = np.zeros((4, 3, 3))
    masses = np.zeros((4, 3))
    X_BW = plant.EvalBodyPoseInWorld(context, base).inverse()
    for index in plant.GetBodyIndices(model_instance):
        body = plant.get_body(index)
        stage, b = None, body
        while stage is None and b.index() != base.index() and b.index() in inboard:
            joint = inboard[b.index()]
            if joint.index() in stage_of:
                stage = stage_of[joint.index()]
            elif joint.num_velocities() == 0:
                b = joint.parent_body()
            else:
                raise ConfigError(f"{where}: legs: body {body.name()!r} hangs from the "
                                  f"{joint.type_name()} joint {joint.name()!r}, which is not "
                                  "a leg joint (only the legs' 12 joints may move)")
        if stage is None:
            continue
        mass = float(body.default_mass())
        if not math.isfinite(mass) or mass == 0.0:
            continue
        X_BBody = X_BW @ plant.EvalBodyPoseInWorld(context, body)
        p_B = X_BBody @ np.asarray(body.default_com(), dtype=float)
        i, k = stage
        masses[i, k] += mass
        moment[i, k] += mass * p_B
    coms = np.zeros((4, 3, 3))
    for i in range(4):
        dh, dk = np.array(geometry.hip_offsets[i]), np.array(geometry.knee_offsets[i])
        origins = np.array(geometry.hip_positions[i]) + np.array([0 * dh, dh, dh + dk])
        for k in range(3):
            if masses[i, k] > 0:
                coms[i, k] = moment[i, k] / masses[i, k] - origins[k]
    return LegInertia(masses=masses.tolist(), coms=coms.tolist(),
                      gravity_W=tuple(float(a) for a in plant.gravity_field().gravity_vector()))


def _Rows(inertia) -> tuple[tuple[float, float, float], ...]:
    return tuple(tuple(float(a) for a in row) for row in inertia.CopyToFullMatrix3())


def _LegGeometry(plant, context, spec: RobotSpec, legs: list[LegModel], where: str
                 ) -> LegGeometry:
    """The legs' kinematics read from the plant."""
    knees = {"backward": KNEE_BACKWARD, "forward": KNEE_FORWARD}
    try:
        return LegGeometryFromPlant(
            plant, context, base_body=spec.base_body,
            legs={leg.name: (*leg.joints, leg.foot_frame) for leg in legs},
            foot_radius=spec.foot_radius,
            knee_directions={leg: knees[spec.legs[leg].knee] for leg in LEG_NAMES})
    except ValueError as err:
        raise ConfigError(f"{where}: legs: {err}") from None


def _NominalJointAngles(spec: RobotSpec, geometry: LegGeometry) -> np.ndarray:
    if spec.stance.hip_to_foot > 0:
        return nominal_joint_positions(geometry, spec.stance.hip_to_foot)
    return np.concatenate([spec.stance.joint_angles[leg] for leg in LEG_NAMES])


# ---------------------------------------------------------------------------------------
# The state of the plant.


def SetStandingState(
    plant: MultibodyPlant,
    plant_context: Context,
    model: QuadrupedModel,
    base_height: float | None = None,
    q_legs: np.ndarray | None = None,
) -> None:
    """Puts the robot level at (0, 0, base_height), at rest, legs at ``q_legs``.

    Args:
        plant: the finalized plant; plant_context: its context (mutated).
        model: the robot's model.
        base_height: base origin height above the ground [m]; the model's nominal height
            (feet just touching in the nominal stance) if None.
        q_legs: (12,) joint angles in canonical order [rad]; the nominal stance if None.
    """
    z = model.nominal_base_height if base_height is None else float(base_height)
    q_j = np.array(model.q_nominal) if q_legs is None else np.asarray(q_legs, dtype=float)
    if q_j.shape != (model.n_joints,):
        raise ValueError(f"q_legs must have shape ({model.n_joints},), got {q_j.shape}")
    base = plant.GetBodyByName(model.base_body)
    plant.SetFreeBodyPose(plant_context, base, RigidTransform([0.0, 0.0, z]))
    plant.SetFreeBodySpatialVelocity(plant_context, base, SpatialVelocity(np.zeros(6)))
    for name, angle in zip(model.joint_names, q_j):
        joint = plant.GetJointByName(name)
        joint.set_angle(plant_context, float(angle))
        joint.set_angular_rate(plant_context, 0.0)


def CalcFootPositionsInWorld(plant: MultibodyPlant, plant_context: Context,
                             model: QuadrupedModel) -> np.ndarray:
    """Foot-sphere centers ``p_WF`` in the world frame.

    Returns:
        (4, 3) positions in canonical leg order [m]; subtract ``model.foot_radius`` from z
        for the contact point on flat ground.
    """
    return np.stack([plant.GetFrameByName(name).CalcPoseInWorld(plant_context).translation()
                     for name in model.foot_frames])
