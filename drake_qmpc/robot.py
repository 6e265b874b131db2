"""The paper's robot (``table1``) through the old interface: a thin compatibility layer.

New code uses :mod:`drake_qmpc.robots` (any robot from its YAML, and its
:class:`~drake_qmpc.core.model.QuadrupedModel`); this module keeps the names of the
table1-only interface working on top of it, for table1:

    q (19) = [ q_WB quaternion (w, x, y, z) (4) | p_WB base position in W (3) | 12 joints ]
    v (18) = [ w_WB_W angular velocity in W (3) | v_WB_W base velocity in W (3) | 12 rates ]

the joints in leg order ``[FL abad, FL hip_pitch, FL knee, FR ..., RL ..., RR ...]``, and
the actuation input (12) in the same order.
"""

import os
from functools import lru_cache
from pathlib import Path

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.framework import Context, DiagramBuilder

from drake_qmpc.core.layout import JOINT_NAMES as STATE_JOINT_NAMES
from drake_qmpc.core.layout import STATE
from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LEG_NAMES, NOMINAL_BASE_HEIGHT
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.errors import QmpcError
from drake_qmpc.robots import loading
from drake_qmpc.robots.environment import (  # noqa: F401 (re-exported)
    CONTACT_MODELS,
    DISCRETE_CONTACT_APPROXIMATIONS,
    FOOT_FRICTION,
    PlantConfig,
)
from drake_qmpc.robots.spec import load_robot_spec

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
    "P_CF_C",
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
    "Table1Model",
    "VerifyStateLayout",
    "actuator_input_indices",
    "joint_position_indices",
    "joint_velocity_indices",
]

#: Name of the floating base body (also the name Drake gives its floating joint).
BASE_BODY_NAME = "base"
#: The 12 joints in leg order: FL abad, FL hip_pitch, FL knee, FR ..., RL ..., RR ...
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


def DefaultModelsDir() -> Path:
    """The directory holding the robot YAMLs and ``quadruped.urdf``
    (:func:`drake_qmpc.robots.spec.models_dir`)."""
    from drake_qmpc.robots.spec import models_dir

    return models_dir()


def _Spec(models_dir=None):
    folder = Path(models_dir) if models_dir is not None else DefaultModelsDir()
    path = folder / "table1.yaml"
    if not path.is_file():
        raise QmpcError(f"robot model not found: {path} does not exist (set models_dir= or "
                        "DRAKE_QMPC_MODELS_DIR)")
    return load_robot_spec(path)


def AddQuadruped(
    builder: DiagramBuilder,
    config: PlantConfig | None = None,
    *,
    models_dir: str | os.PathLike | None = None,
    payload=None,
    terrain=None,
) -> tuple[MultibodyPlant, SceneGraph, ModelInstanceIndex]:
    """Adds the paper's robot on flat ground to ``builder`` and finalizes the plant
    (:func:`drake_qmpc.robots.AddQuadruped` with ``table1``).

    Returns:
        ``(plant, scene_graph, model_instance)``; the plant is finalized.

    Raises:
        QmpcError: the model files are missing or the built plant's state layout differs
            from the documented one.
    """
    plant, scene_graph, model_instance, _ = loading.AddQuadruped(
        builder, _Spec(models_dir), config, payload=payload, terrain=terrain)
    VerifyStateLayout(plant, model_instance)
    return plant, scene_graph, model_instance


@lru_cache(maxsize=1)
def Table1Model() -> QuadrupedModel:
    """The :class:`QuadrupedModel` of the paper's robot (built once)."""
    return loading.AddQuadruped(DiagramBuilder(), _Spec()).model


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
    return np.array(Table1Model().q_nominal)


def SetStandingState(
    plant: MultibodyPlant,
    plant_context: Context,
    base_height: float | None = None,
    q_legs: np.ndarray | None = None,
    *,
    model_instance: ModelInstanceIndex | None = None,
) -> None:
    """Puts the robot level at (0, 0, base_height), at rest, legs at ``q_legs``
    (:func:`drake_qmpc.robots.SetStandingState` with the table1 model)."""
    loading.SetStandingState(plant, plant_context, Table1Model(), base_height, q_legs)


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

