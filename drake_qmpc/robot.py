"""The quadruped in a Drake MultibodyPlant: loading, the ground, the standing state, the layout.

The model is ``models/quadruped.urdf`` (package ``drake_qmpc_models``). It is found relative
to this repository: ``<repo>/models``, i.e. ``<this file>/../../models``. That holds for the
editable install (``pip install -e .``) the project uses; a non-editable wheel does not ship
``models/``, so there pass ``models_dir=`` to :func:`AddQuadruped` (or set
``DRAKE_QMPC_MODELS_DIR``).

State layout of the finalized plant (checked by :func:`VerifyStateLayout` at build time)::

    q (19) = [ q_WB quaternion (w, x, y, z) (4) | p_WB base position in W (3) | 12 joints ]
    v (18) = [ w_WB_W angular velocity in W (3) | v_WB_W base velocity in W (3) | 12 rates ]

the joints in leg order ``[FL abad, FL hip_pitch, FL knee, FR ..., RL ..., RR ...]``, and
the actuation input (12) in the same order. Note that the base velocities are both
expressed in the *world* frame (Drake's ``QuaternionFloatingJoint`` with the world as
parent), not in the base frame.
"""


import logging
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    HalfSpace,
    ProximityProperties,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder

from drake_qmpc.core.layout import JOINT_NAMES as STATE_JOINT_NAMES
from drake_qmpc.core.layout import STATE
from drake_qmpc.core.leg_kinematics import (
    DEFAULT_GEOMETRY,
    LEG_NAMES,
    NOMINAL_BASE_HEIGHT,
    nominal_joint_positions,
)
from drake_qmpc.errors import QmpcError

__all__ = [
    "ACTUATOR_NAMES",
    "BASE_BODY_NAME",
    "FOOT_BODY_NAMES",
    "FOOT_RADIUS",
    "JOINT_NAMES",
    "NOMINAL_BASE_HEIGHT",
    "NQ",
    "NV",
    "NX",
    "PACKAGE_NAME",
    "P_CF_C",
    "QUADRUPED_URL",
    "Q_BASE_POS",
    "Q_BASE_QUAT",
    "Q_JOINTS",
    "V_BASE_ANG",
    "V_BASE_LIN",
    "V_JOINTS",
    "AddQuadruped",
    "CalcFootPositionsInWorld",
    "DefaultModelsDir",
    "GetFootBodies",
    "NominalJointPositions",
    "PlantConfig",
    "SetStandingState",
    "VerifyStateLayout",
    "actuator_input_indices",
    "joint_position_indices",
    "joint_velocity_indices",
]

# ---------------------------------------------------------------------------------------
# Names and model facts.

#: Name of the package that ``models/package.xml`` declares.
PACKAGE_NAME = "drake_qmpc_models"
#: URL of the robot model.
QUADRUPED_URL = f"package://{PACKAGE_NAME}/quadruped.urdf"
#: Name of the floating base body (also the name Drake gives its floating joint).
BASE_BODY_NAME = "base"
#: The 12 joints in leg order: FL abad, FL hip_pitch, FL knee, FR ..., RL ..., RR ...
#: (the names of the state layout, drake_qmpc.core.layout.STATE).
JOINT_NAMES: tuple[str, ...] = STATE_JOINT_NAMES
#: The 12 JointActuators, in the same order.
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"{j}_motor" for j in JOINT_NAMES)
#: Bodies carrying the foot spheres (there is no separate foot body), in leg order.
FOOT_BODY_NAMES: tuple[str, ...] = tuple(f"{leg}_calf" for leg in LEG_NAMES)
#: Foot-sphere center F in its calf frame C [m], (3,).
P_CF_C = np.array([0.0, 0.0, -DEFAULT_GEOMETRY.l_calf])
P_CF_C.setflags(write=False)
#: Foot-sphere radius [m]; on flat ground the contact point is this far below the center.
FOOT_RADIUS: float = DEFAULT_GEOMETRY.foot_radius

#: Plant state sizes: positions, velocities, full state (of the layout STATE).
NQ = STATE.w.start
NV = STATE.size - NQ
NX = STATE.size
#: Slices of q: base quaternion (w, x, y, z), base position p_WB in W, joint angles.
Q_BASE_QUAT, Q_BASE_POS, Q_JOINTS = STATE.quat, STATE.p, STATE.q
#: Slices of v (of v, not of x = [q; v]): w_WB_W, v_WB_W, joint rates.
V_BASE_ANG, V_BASE_LIN, V_JOINTS = (slice(s.start - NQ, s.stop - NQ)
                                    for s in (STATE.w, STATE.v, STATE.qd))

_GROUND_VISUAL_SIZE = (20.0, 20.0, 0.02)  # Thin box drawn under z = 0 [m].


def _DefaultMultibodyPlantConfig() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(
        # Discrete update period of the plant [s].
        time_step=0.001,
        # "point": the feet are spheres, the ground a half space.
        contact_model="point",
        # "lagged" (Drake's default; as fast as "sap" here, ~8.5x real time standing at
        # 1 ms, and stable at 1-2 ms), "sap" or "similar". Not "tamsi": deprecated in
        # Drake 1.51, removed after 2026-09-01.
        discrete_contact_approximation="lagged",
        # Outputs computed from the state when asked, not stored at every step: nothing
        # here reads contact results or reaction forces at 1 kHz, and the stored samples
        # cost ~8 % of a closed-loop trot (the step becomes an unrestricted update, after
        # which the simulator re-collects every system's witnesses).
        use_sampled_output_ports=False,
    )


#: The values of ``MultibodyPlantConfig.discrete_contact_approximation`` accepted here.
DISCRETE_CONTACT_APPROXIMATIONS = ("lagged", "sap", "similar")
#: The values of ``MultibodyPlantConfig.contact_model`` accepted here.
CONTACT_MODELS = ("point", "hydroelastic_with_fallback")


@dataclass
class PlantConfig:
    """How the MultibodyPlant and its ground are built.

    The contact parameters were chosen by measurement (standing, 1 ms, explicit joint PD):
    see ``tests/test_robot.py`` and the numbers in the URDF header.
    """

    # Drake's own plant options (time step, contact model and approximation, ...), as in
    # Drake's hardware_sim scenarios; defaults: 1 ms, point contact, "lagged", outputs
    # not sampled (see _DefaultMultibodyPlantConfig).
    multibody: MultibodyPlantConfig = field(default_factory=_DefaultMultibodyPlantConfig)
    # Coulomb friction coefficient of the ground, static = dynamic [-] (Table I: mu 0.5),
    # used when no terrain is given (a scenario's terrain.friction replaces it).
    # Drake combines it with the URDF's 0.5 as 2 mu1 mu2 / (mu1 + mu2) = 0.5.
    ground_friction: float = 0.5
    # Point-contact stiffness of the ground [N/m]. Combines in series with the URDF's
    # 1e6 N/m on the feet and the body: 5e5 N/m per contact, 0.066 mm standing penetration.
    ground_stiffness: float = 1.0e6
    # Hunt-Crossley dissipation of the ground [s/m] (read by "lagged" and "similar"; the
    # pair's value is the stiffness-weighted mean with the URDF's 5 s/m).
    ground_hunt_crossley_dissipation: float = 5.0
    # Kelvin-Voigt relaxation time of the ground [s] (read by "sap"; the pair's value is
    # the sum with the URDF's 0.01 s).
    ground_relaxation_time: float = 0.01

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        mbp = self.multibody
        if not mbp.time_step > 0.0:
            raise ValueError(
                f"multibody.time_step must be > 0 (a discrete plant), got {mbp.time_step}")
        if mbp.discrete_contact_approximation not in DISCRETE_CONTACT_APPROXIMATIONS:
            raise ValueError(
                f"multibody.discrete_contact_approximation must be one of "
                f"{DISCRETE_CONTACT_APPROXIMATIONS}, got {mbp.discrete_contact_approximation!r}")
        if mbp.contact_model not in CONTACT_MODELS:
            raise ValueError(f"multibody.contact_model must be one of {CONTACT_MODELS}, got "
                             f"{mbp.contact_model!r}")
        if not self.ground_friction >= 0.0:
            raise ValueError(f"ground_friction must be >= 0, got {self.ground_friction}")
        for name in ("ground_stiffness", "ground_hunt_crossley_dissipation",
                     "ground_relaxation_time"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")


class _DropDeformableHalfSpaceWarning(logging.Filter):
    """Drake warns once per process that the ground half space takes no part in
    *deformable* contact; there is no deformable body here, so the line is only noise."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "not currently supported for deformable contact" not in record.getMessage()


logging.getLogger("drake").addFilter(_DropDeformableHalfSpaceWarning())


def DefaultModelsDir() -> Path:
    """The directory holding ``package.xml`` and ``quadruped.urdf``.

    ``$DRAKE_QMPC_MODELS_DIR`` if set, else ``<repo>/models`` next to the package.
    """
    env = os.environ.get("DRAKE_QMPC_MODELS_DIR")
    if env:
        return Path(env)
    return Path(__file__).resolve().parent.parent / "models"


def AddQuadruped(
    builder: DiagramBuilder,
    config: PlantConfig | None = None,
    *,
    models_dir: str | os.PathLike | None = None,
    payload=None,
    terrain=None,
) -> tuple[MultibodyPlant, SceneGraph, ModelInstanceIndex]:
    """Adds the quadruped on flat ground to ``builder`` and finalizes the plant.

    Args:
        builder: the diagram builder that receives the plant and scene graph.
        config: plant options; ``PlantConfig()`` if None.
        models_dir: directory with ``package.xml``; :func:`DefaultModelsDir` if None.
        payload: a :class:`drake_qmpc.disturbances.Payload` welded to the base, or None.
        terrain: a :class:`drake_qmpc.disturbances.Terrain` (friction, patches, step); if
            None, flat ground with ``config.ground_friction``.

    Returns:
        ``(plant, scene_graph, model_instance)``; the plant is finalized.

    Raises:
        QmpcError: the model files are missing or the built plant's state layout differs
            from the documented one.
    """
    config = config or PlantConfig()
    config.validate()
    models = Path(models_dir) if models_dir is not None else DefaultModelsDir()
    package_xml = models / "package.xml"
    if not package_xml.is_file():
        raise QmpcError(
            f"robot model not found: {package_xml} does not exist (set models_dir= or "
            "DRAKE_QMPC_MODELS_DIR)"
        )
    plant, scene_graph = AddMultibodyPlant(config.multibody, builder)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(package_xml))
    (model_instance,) = parser.AddModels(url=QUADRUPED_URL)
    _AddGround(plant, config, terrain)
    if payload is not None and payload.mass > 0:
        _AddPayload(plant, payload, model_instance)
    plant.Finalize()
    VerifyStateLayout(plant, model_instance)
    return plant, scene_graph, model_instance


#: Friction coefficient of the feet in the URDF (the ground's combines with it).
FOOT_FRICTION = 0.5


def _GroundProperties(config: PlantConfig, mu: float) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(
        dissipation=config.ground_hunt_crossley_dissipation,
        point_stiffness=config.ground_stiffness,
        friction=CoulombFriction(mu, mu),
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", config.ground_relaxation_time)
    return props


def _AddPayload(plant: MultibodyPlant, payload, model_instance) -> None:
    """A 10 cm cube of the payload's mass welded to the base at its offset."""
    from pydrake.multibody.tree import SpatialInertia

    body = plant.AddRigidBody(
        "payload", model_instance,
        SpatialInertia.SolidBoxWithMass(float(payload.mass), 0.1, 0.1, 0.1))
    plant.WeldFrames(plant.GetBodyByName(BASE_BODY_NAME).body_frame(), body.body_frame(),
                     RigidTransform(np.asarray(payload.offset, dtype=float)))
    plant.RegisterVisualGeometry(body, RigidTransform(), Box(0.1, 0.1, 0.1), "payload_visual",
                                 np.array([0.8, 0.5, 0.1, 1.0]))


def _AddGround(plant: MultibodyPlant, config: PlantConfig, terrain=None) -> None:
    """Registers a half-space ground (collision) and a thin box (visual) at z = 0, and
    the terrain's friction patches (1 mm raised boxes) and step (a box from step_x on)."""
    mu = config.ground_friction
    if terrain is not None:
        from drake_qmpc.disturbances import effective_to_ground_friction

        mu = effective_to_ground_friction(terrain.friction, FOOT_FRICTION)
    props = _GroundProperties(config, mu)
    world = plant.world_body()
    if terrain is not None:
        for i, patch in enumerate(terrain.patches):
            mu_p = effective_to_ground_friction(patch.friction, FOOT_FRICTION)
            sx, sy = patch.size
            X = RigidTransform([patch.center[0], patch.center[1], 0.001 - 0.005])
            plant.RegisterCollisionGeometry(world, X, Box(sx, sy, 0.01), f"patch_{i}",
                                            _GroundProperties(config, mu_p))
            plant.RegisterVisualGeometry(world, X, Box(sx, sy, 0.01), f"patch_{i}_visual",
                                         np.array([0.5, 0.7, 0.9, 1.0]))
        if terrain.step_height > 0:
            h, L = terrain.step_height, 20.0
            X = RigidTransform([terrain.step_x + 0.5 * L, 0.0, 0.5 * h - 0.05])
            shape = Box(L, L, h + 0.1)
            plant.RegisterCollisionGeometry(world, X, shape, "step", props)
            plant.RegisterVisualGeometry(world, X, shape, "step_visual",
                                         np.array([0.6, 0.5, 0.4, 1.0]))
    # The first context made then logs (once per process) that rigid half spaces take no
    # part in *deformable* contact; there is no deformable body here, so it is harmless.
    plant.RegisterCollisionGeometry(world, RigidTransform(), HalfSpace(), "ground", props)
    # Meshcat does not draw a HalfSpace.
    plant.RegisterVisualGeometry(
        world,
        RigidTransform([0.0, 0.0, -0.5 * _GROUND_VISUAL_SIZE[2]]),
        Box(*_GROUND_VISUAL_SIZE),
        "ground_visual",
        np.array([0.55, 0.6, 0.55, 1.0]),
    )


def VerifyStateLayout(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex | None = None
) -> None:
    """Checks that the finalized plant has the state layout of this module's docstring.

    Raises:
        QmpcError: a size, the floating base or a joint or actuator index differs.
    """
    if plant.num_positions() != NQ or plant.num_velocities() != NV:
        raise QmpcError(
            f"plant has nq={plant.num_positions()}, nv={plant.num_velocities()}; "
            f"expected {NQ}, {NV} (is it just the quadruped?)"
        )
    base = _Base(plant, model_instance)
    if not base.is_floating_base_body() or not base.has_quaternion_dofs():
        raise QmpcError("the base is not a quaternion floating body")
    if base.floating_positions_start() != 0 or base.floating_velocities_start_in_v() != 0:
        raise QmpcError(
            "base floating dofs do not start the state: q at "
            f"{base.floating_positions_start()}, v at {base.floating_velocities_start_in_v()}"
        )
    expected = np.arange(12)
    if not np.array_equal(joint_position_indices(plant, model_instance), Q_JOINTS.start + expected):
        raise QmpcError("joint positions are not q[7:19] in leg order")
    if not np.array_equal(joint_velocity_indices(plant, model_instance), V_JOINTS.start + expected):
        raise QmpcError("joint velocities are not v[6:18] in leg order")
    if not np.array_equal(actuator_input_indices(plant, model_instance), expected):
        raise QmpcError("actuation input is not in leg (joint) order")


def _Base(plant: MultibodyPlant, model_instance: ModelInstanceIndex | None):
    if model_instance is None:
        return plant.GetBodyByName(BASE_BODY_NAME)
    return plant.GetBodyByName(BASE_BODY_NAME, model_instance)


def _Joint(plant: MultibodyPlant, name: str, model_instance: ModelInstanceIndex | None):
    if model_instance is None:
        return plant.GetJointByName(name)
    return plant.GetJointByName(name, model_instance)


def joint_position_indices(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex | None = None
) -> np.ndarray:
    """Indices into the plant's q of the 12 joint angles, in leg order.

    Returns:
        (12,) int array; ``q[idx]`` are the joint angles [rad].
    """
    return np.array(
        [_Joint(plant, n, model_instance).position_start() for n in JOINT_NAMES], dtype=int
    )


def joint_velocity_indices(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex | None = None
) -> np.ndarray:
    """Indices into the plant's v of the 12 joint rates, in leg order.

    Returns:
        (12,) int array; ``v[idx]`` are the joint rates [rad/s]. Add ``plant.num_positions()``
        to index the full state x = [q; v].
    """
    return np.array(
        [_Joint(plant, n, model_instance).velocity_start() for n in JOINT_NAMES], dtype=int
    )


def actuator_input_indices(
    plant: MultibodyPlant, model_instance: ModelInstanceIndex | None = None
) -> np.ndarray:
    """Indices into the plant's actuation input u of the 12 motors, in leg order.

    Returns:
        (12,) int array; ``u[idx] = tau_legs`` puts leg-order torques [N m] in place.
    """
    indices = []
    for name in ACTUATOR_NAMES:
        if model_instance is None:
            actuator = plant.GetJointActuatorByName(name)
        else:
            actuator = plant.GetJointActuatorByName(name, model_instance)
        indices.append(actuator.input_start())
    return np.array(indices, dtype=int)


def NominalJointPositions() -> np.ndarray:
    """Joint angles of the nominal stance, feet straight below the hip-pitch joints.

    Returns:
        (12,) angles in leg order [rad]: per leg abad 0, hip pitch ~ +0.881, knee ~ -1.762.
    """
    return nominal_joint_positions(DEFAULT_GEOMETRY)


def SetStandingState(
    plant: MultibodyPlant,
    plant_context: Context,
    base_height: float | None = None,
    q_legs: np.ndarray | None = None,
    *,
    model_instance: ModelInstanceIndex | None = None,
) -> None:
    """Puts the robot level at (0, 0, base_height), at rest, legs at ``q_legs``.

    Args:
        plant: the finalized quadruped plant.
        plant_context: its context (mutated).
        base_height: base origin height above the ground [m]; ``NOMINAL_BASE_HEIGHT``
            (feet just touching with the nominal legs) if None.
        q_legs: (12,) joint angles in leg order [rad]; :func:`NominalJointPositions` if None.
        model_instance: the quadruped's model instance, if the plant has several.
    """
    z = NOMINAL_BASE_HEIGHT if base_height is None else float(base_height)
    q_j = NominalJointPositions() if q_legs is None else np.asarray(q_legs, dtype=float)
    if q_j.shape != (12,):
        raise ValueError(f"q_legs must have shape (12,), got {q_j.shape}")
    base = _Base(plant, model_instance)
    plant.SetFreeBodyPose(plant_context, base, RigidTransform([0.0, 0.0, z]))
    plant.SetFreeBodySpatialVelocity(plant_context, base, SpatialVelocity(np.zeros(6)))
    for name, angle in zip(JOINT_NAMES, q_j):
        joint = _Joint(plant, name, model_instance)
        joint.set_angle(plant_context, float(angle))
        joint.set_angular_rate(plant_context, 0.0)


def GetFootBodies(plant: MultibodyPlant, model_instance: ModelInstanceIndex | None = None) -> list:
    """The four bodies carrying the foot spheres (the calves), in leg order."""
    if model_instance is None:
        return [plant.GetBodyByName(n) for n in FOOT_BODY_NAMES]
    return [plant.GetBodyByName(n, model_instance) for n in FOOT_BODY_NAMES]


def CalcFootPositionsInWorld(
    plant: MultibodyPlant,
    plant_context: Context,
    model_instance: ModelInstanceIndex | None = None,
) -> np.ndarray:
    """Foot-sphere centers ``p_WF`` in the world frame.

    Returns:
        (4, 3) positions in leg order [m]; subtract ``FOOT_RADIUS`` from z for the contact
        point on flat ground.
    """
    return np.stack(
        [
            plant.EvalBodyPoseInWorld(plant_context, body).multiply(P_CF_C)
            for body in GetFootBodies(plant, model_instance)
        ]
    )
