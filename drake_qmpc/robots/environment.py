"""The world the robot stands in: the MultibodyPlant's options (:class:`PlantConfig`), the
ground and its terrain (:class:`Terrain`: friction, friction patches, a step) and a payload
the controller does not know about (:class:`Payload`), each configuration beside the function
that builds it into the plant (:func:`AddGround`, :func:`AddPayload`)."""

import logging
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import AddContactMaterial, Box, HalfSpace, ProximityProperties
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction, MultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia

from drake_qmpc.core.friction import effective_to_ground_friction
from drake_qmpc.core.terrain import Box as TerrainBox
from drake_qmpc.core.terrain import Rough, Slope, Stairs, TerrainLayout, TerrainMap, layout

__all__ = [
    "CONTACT_MODELS",
    "DISCRETE_CONTACT_APPROXIMATIONS",
    "FOOT_FRICTION",
    "AddGround",
    "AddPayload",
    "ContactProperties",
    "FrictionPatch",
    "Payload",
    "PlantConfig",
    "Terrain",
]

_GROUND_VISUAL_SIZE = (20.0, 20.0, 0.02)  # Thin box drawn under z = 0 [m].
_GROUND_BOX_SIZE = (400.0, 400.0, 1.0)  # The ground's collision box on uneven terrain [m].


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

#: Friction coefficient of the feet in the URDF (the ground's combines with it).
FOOT_FRICTION = 0.5


@dataclass
class Payload:
    """Extra mass on the base that the controller does not model (0 kg = none)."""

    # Mass [kg].
    mass: float = 0.0
    # Position of the payload's center in the base frame [m].
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.05])

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not self.mass >= 0:
            raise ValueError(f"mass must be >= 0, got {self.mass}")
        if len(self.offset) != 3 or not np.all(np.isfinite(self.offset)):
            raise ValueError(f"offset must be 3 finite numbers, got {self.offset}")


@dataclass
class FrictionPatch:
    """A rectangle of the ground with another friction coefficient (1 mm raised box)."""

    # Center (x, y) [m] and size (x, y) [m] of the patch.
    center: list[float] = field(default_factory=lambda: [1.0, 0.0])
    size: list[float] = field(default_factory=lambda: [1.0, 1.0])
    # Effective foot-ground friction coefficient on the patch.
    friction: float = 0.2

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not self.friction > 0:
            raise ValueError(f"friction must be > 0, got {self.friction}")
        if len(self.center) != 2 or not np.all(np.isfinite(self.center)):
            raise ValueError(f"center must be 2 finite numbers (x, y), got {self.center}")
        if len(self.size) != 2 or not min(self.size) > 0:
            raise ValueError(f"size must be 2 positive numbers (x, y), got {self.size}")


@dataclass
class Terrain:
    """The ground under the robot."""

    # Effective foot-ground friction coefficient (Table I: 0.5).
    friction: float = 0.5
    patches: list[FrictionPatch] = field(default_factory=list)
    # Height of a step up [m], in [0, 0.15] (no step down): the ground is raised by this
    # much from x = step_x [m] on, everywhere beyond; 0 = flat ground.
    step_height: float = 0.0
    step_x: float = 1.0
    # Slopes, flights of stairs and (at most one) rough area, each built of boxes
    # (drake_qmpc.core.terrain; its classes give the fields and their units).
    slopes: list[Slope] = field(default_factory=list)
    stairs: list[Stairs] = field(default_factory=list)
    rough: list[Rough] = field(default_factory=list)

    @property
    def is_flat(self) -> bool:
        """True for flat ground (friction patches aside)."""
        return self.step_height <= 0 and not (self.slopes or self.stairs or self.rough)

    def layout(self) -> TerrainLayout:
        """The terrain's boxes (the step's too) and the ground half space's height."""
        extra = []
        if self.step_height > 0:
            h, L = self.step_height, 20.0
            extra.append(TerrainBox((self.step_x + 0.5 * L, 0.0, 0.5 * h - 0.05),
                             tuple(map(tuple, np.eye(3))), (L, L, h + 0.1), "step"))
        return layout(self.slopes, self.stairs, self.rough, extra)

    def map(self) -> TerrainMap:
        """The ground's height and normal under a point (:class:`TerrainMap`)."""
        return self.layout().map()

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        for kind in ("slopes", "stairs", "rough"):
            for i, feature in enumerate(getattr(self, kind)):
                try:
                    feature.validate()
                except ValueError as err:
                    raise ValueError(f"{kind}[{i}].{err}") from err
        if len(self.rough) > 1:
            raise ValueError(f"rough: at most one rough area, got {len(self.rough)}")
        for path, mu in [("friction", self.friction)] + [
                (f"patches[{i}].friction", p.friction) for i, p in enumerate(self.patches)]:
            if not 0 < mu < 2 * FOOT_FRICTION:
                raise ValueError(f"{path} must be in (0, {2 * FOOT_FRICTION}) (reachable "
                                 f"against the feet's {FOOT_FRICTION}), got {mu}")
        for i, patch in enumerate(self.patches):
            try:
                patch.validate()
            except ValueError as err:
                raise ValueError(f"patches[{i}].{err}") from err
        if not 0 <= self.step_height <= 0.15:
            raise ValueError(f"step_height must be in [0, 0.15] m, got {self.step_height}")
        if not np.isfinite(self.step_x):
            raise ValueError(f"step_x must be finite, got {self.step_x}")



def ContactProperties() -> ProximityProperties:
    """The contact material of the robot's feet and body, as the paper's robot's URDF gives
    them (friction FOOT_FRICTION, point stiffness 1e6 N/m, Hunt-Crossley dissipation 5 s/m,
    relaxation time 0.01 s): the geometry added to a URDF whose own is replaced."""
    props = ProximityProperties()
    AddContactMaterial(dissipation=5.0, point_stiffness=1.0e6,
                       friction=CoulombFriction(FOOT_FRICTION, FOOT_FRICTION),
                       properties=props)
    props.AddProperty("material", "relaxation_time", 0.01)
    return props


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


def AddPayload(plant: MultibodyPlant, payload: Payload, base_body) -> None:
    """A 10 cm cube of the payload's mass welded to ``base_body`` at its offset, in a
    model instance of its own (``payload``), so that the robot's mass leaves it out."""
    model_instance = plant.AddModelInstance("payload")
    body = plant.AddRigidBody(
        "payload", model_instance,
        SpatialInertia.SolidBoxWithMass(float(payload.mass), 0.1, 0.1, 0.1))
    plant.WeldFrames(base_body.body_frame(), body.body_frame(),
                     RigidTransform(np.asarray(payload.offset, dtype=float)))
    plant.RegisterVisualGeometry(body, RigidTransform(), Box(0.1, 0.1, 0.1), "payload_visual",
                                 np.array([0.8, 0.5, 0.1, 1.0]))


def _TerrainColor(name: str) -> np.ndarray:
    """Steps and stairs brown, slopes sand, rough tiles in two greys (a checker, so the
    relief shows), the flat slabs around rough ground as the ground."""
    if name.startswith("rough") and "_ground_" in name:
        return np.array([0.55, 0.6, 0.55, 1.0])
    if name.startswith("rough"):
        i, j = (int(k) for k in name.split("_")[1:3])
        return np.array([0.5, 0.5, 0.48, 1.0]) if (i + j) % 2 else np.array([0.62, 0.62, 0.6, 1.0])
    if name.startswith("slope"):
        return np.array([0.72, 0.65, 0.5, 1.0])
    return np.array([0.6, 0.5, 0.4, 1.0])


def AddGround(plant: MultibodyPlant, config: PlantConfig, terrain: Terrain | None = None
              ) -> None:
    """Registers a half-space ground (collision) and a thin box (visual) at z = 0, the
    terrain's friction patches (1 mm raised boxes), and its boxes (the step, slopes,
    stairs, rough tiles: :meth:`Terrain.layout`; with rough ground the half space is
    lowered under it)."""
    mu = config.ground_friction
    if terrain is not None:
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
        built = terrain.layout()
        for box in built.boxes:
            X = RigidTransform(RotationMatrix(np.array(box.rotation)), np.array(box.center))
            shape = Box(*box.size)
            plant.RegisterCollisionGeometry(world, X, shape, box.name, props)
            plant.RegisterVisualGeometry(world, X, shape, f"{box.name}_visual",
                                         _TerrainColor(box.name))
        half_space_z = built.half_space_z
    else:
        half_space_z = 0.0
    # The first context made then logs (once per process) that rigid half spaces take no
    # part in *deformable* contact; there is no deformable body here, so it is harmless.
    if terrain is None or not (terrain.slopes or terrain.stairs or terrain.rough):
        plant.RegisterCollisionGeometry(world, RigidTransform([0.0, 0.0, half_space_z]),
                                        HalfSpace(), "ground", props)
    else:
        # With many anchored boxes, FCL's half space (its infinite bounding box) corrupts
        # the broadphase and Drake crashes (RobotLocomotion/drake#19263): the ground is a
        # large box instead.
        size = _GROUND_BOX_SIZE
        plant.RegisterCollisionGeometry(
            world, RigidTransform([0.0, 0.0, half_space_z - 0.5 * size[2]]), Box(*size),
            "ground", props)
    # Meshcat does not draw a HalfSpace.
    plant.RegisterVisualGeometry(
        world,
        RigidTransform([0.0, 0.0, half_space_z - 0.5 * _GROUND_VISUAL_SIZE[2]]),
        Box(*_GROUND_VISUAL_SIZE),
        "ground_visual",
        np.array([0.55, 0.6, 0.55, 1.0]),
    )
