"""Robots as files: the robot YAML schema (:class:`RobotSpec`), where robots are found, and
the scenario values that scale with the robot.

A robot YAML (``models/<name>.yaml``, ``<name>.yaml`` in a folder of the search path
``$DRAKE_QMPC_ROBOT_PATH``, or any path) names the URDF, how its legs, joints and feet are
called, the foot radius and nominal stance, what the URDF lacks (actuators' effort
limits, rotor inertia), and ``defaults``: the scenario values that must scale with the
robot (gains, MPC weights and force bounds, swing height, gait period, the experiments'
speeds and attitude amplitudes, base height), as a partial scenario::

    name: go1
    urdf: example-robot-data:robots/go1_description/urdf/go1.urdf
    base_body: base
    legs:
      FL: {joints: [FL_hip_joint, FL_thigh_joint, FL_calf_joint], foot_frame: FL_foot}
      ...
    foot_radius: 0.02
    stance: {hip_to_foot: 0.25}
    imu_frame: imu_link                 # where the IMU is (the sensor estimators)
    defaults:
      mpc: {f_max: 150.0, inertia_source: composite}
      references:                       # per trajectory; "all" applies to every one
        all: {base_height: 0.27}
        trot_straight: {cruise_speed: 0.4}

A scenario is loaded as code defaults -> its robot's ``defaults`` -> the scenario file
(:func:`drake_qmpc.scenario.load_scenario`), so a value the scenario file gives wins. This
module reads ``defaults`` as a mapping; :func:`drake_qmpc.scenario.check_robot_defaults`
checks it against the scenario's schema.

``urdf`` is a path relative to the YAML's folder, or ``example-robot-data:<path>``: a file
of the installed ``example-robot-data`` distribution (PyPI; ``pip install -e '.[robots]'``),
found through the installed package, never downloaded.
"""


import dataclasses
import math
import os
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, distribution
from importlib.resources import files
from pathlib import Path

from pydrake.common.yaml import yaml_dump, yaml_load_typed

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.errors import ConfigError
from drake_qmpc.yaml_schema import check_yaml, read_yaml_mapping

__all__ = [
    "DEFAULT_ROBOT",
    "ERD_PREFIX",
    "ROBOT_PATH_ENV",
    "ActuatorSpec",
    "LegSpec",
    "RobotSpec",
    "StanceSpec",
    "example_robot_data_root",
    "find_robots",
    "list_robots",
    "load_robot_spec",
    "models_dir",
    "resolve_urdf",
    "robot_path",
]

#: The robot of a scenario that names none: the paper's (Table I).
DEFAULT_ROBOT = "table1"
#: A ``urdf`` starting with this names a file of the installed example-robot-data.
ERD_PREFIX = "example-robot-data:"
#: Knee directions: the knee behind the hip-foot line (Unitree, the paper's robot) or in
#: front of it.
KNEE_DIRECTIONS = ("backward", "forward")


@dataclass
class LegSpec:
    """One leg of the robot YAML."""

    # The robot's [ab/ad, hip, knee] joint names (revolute joints of the URDF).
    joints: list[str] = field(default_factory=list)
    # The frame (or body) of the URDF at the foot sphere's center, or, with `foot_offset`,
    # the frame the center is fixed in.
    foot_frame: str = ""
    # The foot sphere's center in `foot_frame` [m]; a nonzero offset adds a frame
    # "<leg>_foot_center" there.
    foot_offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # "backward": the knee lies behind the hip-foot line (Unitree); "forward": in front.
    knee: str = "backward"


@dataclass
class StanceSpec:
    """The nominal stance: either a depth of the feet below the hip-pitch joints, or the
    joint angles of each leg."""

    # Depth of each foot center straight below its hip-pitch joint [m] (0: use
    # `joint_angles`).
    hip_to_foot: float = 0.0
    # Joint angles [ab/ad, hip, knee] [rad] by leg name (FL, FR, RL, RR).
    joint_angles: dict[str, list[float]] = field(default_factory=dict)


@dataclass
class ActuatorSpec:
    """What the leg actuators need beyond the URDF."""

    # Effort limits [ab/ad, hip, knee] [N m] replacing the URDF's (empty: the URDF's).
    effort_limits: list[float] = field(default_factory=list)
    # Rotor inertia [kg m^2] and gear ratio set on every leg actuator; the reflected
    # inertia gear_ratio^2 * rotor_inertia is added to the joint (0: keep the URDF's).
    rotor_inertia: float = 0.0
    gear_ratio: float = 0.0


@dataclass
class RobotSpec:
    """A quadruped robot as a file (see the module docstring)."""

    # Robot name (as `robot:` of a scenario names it).
    name: str = ""
    # One line for `qmpc list`.
    description: str = ""
    # The URDF: a path relative to this YAML, or example-robot-data:<path in the package>.
    urdf: str = ""
    # The floating base body.
    base_body: str = "base"
    # The legs FL, FR, RL, RR.
    legs: dict[str, LegSpec] = field(default_factory=dict)
    # Foot sphere radius [m] (the contact sphere added at each foot frame); 0: the radius
    # of the collision sphere the URDF gives the feet's links.
    foot_radius: float = 0.0
    stance: StanceSpec = field(default_factory=StanceSpec)
    actuators: ActuatorSpec = field(default_factory=ActuatorSpec)
    # Replace the URDF's collision geometry by one sphere per foot and `base_box` (true for
    # the published URDFs, whose meshes Drake cannot use for contact); false keeps the
    # URDF's (the paper's robot carries its own spheres and box).
    replace_collision: bool = True
    # Size [m] and center in the base frame [m] of the base's contact box (the fall
    # monitor's body contact), used with `replace_collision`; empty: the collision box the
    # URDF gives the base link (and its center).
    base_box: list[float] = field(default_factory=list)
    base_box_center: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # The URDF's frame (or body) of the IMU, fixed on the base (e.g. Unitree's "imu_link");
    # empty: the base frame. The simulated IMU sits there (a scenario's sensors.imu
    # position and rpy are relative to it), and the estimators read it there.
    imu_frame: str = ""

    # Not in the YAML: where it was read from, and its `defaults` (a partial scenario).
    source: Path | None = None
    defaults: dict | None = None

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if not self.name:
            raise ValueError("name: must not be empty")
        if not self.urdf:
            raise ValueError("urdf: must name a URDF file")
        if sorted(self.legs) != sorted(LEG_NAMES):
            raise ValueError(f"legs: must name the legs {', '.join(LEG_NAMES)}, got "
                             f"{', '.join(self.legs) or 'none'}")
        owner: dict[str, str] = {}  # joint -> the leg naming it first
        for leg, spec in self.legs.items():
            if len(spec.joints) != 3:
                raise ValueError(f"legs.{leg}.joints: must name 3 joints [ab/ad, hip, knee], "
                                 f"got {spec.joints}")
            for joint in spec.joints:
                if joint in owner:
                    other = "twice" if owner[joint] == leg else f"by legs.{owner[joint]} too"
                    raise ValueError(f"legs.{leg}.joints: joint {joint!r} is named {other}")
                owner[joint] = leg
            if not spec.foot_frame:
                raise ValueError(f"legs.{leg}.foot_frame: must name a frame")
            if len(spec.foot_offset) != 3:
                raise ValueError(f"legs.{leg}.foot_offset: must be 3 numbers")
            if spec.knee not in KNEE_DIRECTIONS:
                raise ValueError(f"legs.{leg}.knee: must be one of {KNEE_DIRECTIONS}, got "
                                 f"{spec.knee!r}")
        if not (self.foot_radius >= 0 and math.isfinite(self.foot_radius)):
            raise ValueError(f"foot_radius: must be > 0 (or 0: the URDF's), got "
                             f"{self.foot_radius}")
        st = self.stance
        if st.hip_to_foot > 0 and st.joint_angles:
            raise ValueError("stance: give hip_to_foot or joint_angles, not both")
        if not st.hip_to_foot > 0:
            if sorted(st.joint_angles) != sorted(LEG_NAMES):
                raise ValueError("stance: give hip_to_foot > 0 or joint_angles of every leg")
            for leg, q in st.joint_angles.items():
                if len(q) != 3:
                    raise ValueError(f"stance.joint_angles.{leg}: must be 3 angles")
        act = self.actuators
        if act.effort_limits and (len(act.effort_limits) != 3
                                  or min(act.effort_limits) <= 0):
            raise ValueError(f"actuators.effort_limits: must be 3 positive limits, got "
                             f"{act.effort_limits}")
        if act.rotor_inertia < 0 or act.gear_ratio < 0:
            raise ValueError("actuators: rotor_inertia and gear_ratio must be >= 0")
        if self.base_box and (len(self.base_box) != 3 or min(self.base_box) <= 0):
            raise ValueError(f"base_box: must be 3 positive sizes (or empty: the URDF's), got "
                             f"{self.base_box}")
        if len(self.base_box_center) != 3:
            raise ValueError("base_box_center: must be 3 numbers")

    @property
    def is_example_robot_data(self) -> bool:
        return self.urdf.startswith(ERD_PREFIX)


# ---------------------------------------------------------------------------------------
# Where robots are.


#: The environment variable of the robot search path: folders of robot YAMLs, separated by
#: ``os.pathsep`` (":" on Linux), searched before the shipped ``models/``.
ROBOT_PATH_ENV = "DRAKE_QMPC_ROBOT_PATH"


def models_dir() -> Path:
    """The folder of the shipped robot YAMLs (and the paper's robot's URDF): the package
    data ``drake_qmpc.models`` (the repository's ``models/`` in an editable install, a copy
    in a wheel)."""
    return Path(str(files("drake_qmpc.models")))


def robot_path() -> list[Path]:
    """The folders robots are found in, in order: each folder of ``$DRAKE_QMPC_ROBOT_PATH``
    (empty entries skipped), then the shipped :func:`models_dir`."""
    env = os.environ.get(ROBOT_PATH_ENV, "")
    return [*(Path(p) for p in env.split(os.pathsep) if p), models_dir()]


def find_robots() -> dict[str, list[Path]]:
    """Robot name -> every YAML file of that name (``<name>.yaml``) along
    :func:`robot_path`, in its order (a folder that does not exist is skipped); sorted by
    name."""
    found: dict[str, list[Path]] = {}
    for folder in robot_path():
        if folder.is_dir():
            for p in sorted(folder.glob("*.yaml")):
                found.setdefault(p.stem, []).append(p)
    return dict(sorted(found.items()))


def list_robots() -> dict[str, Path]:
    """Robot name -> YAML file, for every ``*.yaml`` along :func:`robot_path`.

    A name found in several folders is the first folder's: a robot of
    ``$DRAKE_QMPC_ROBOT_PATH`` hides a shipped one of the same name (``qmpc list`` shows
    its file).
    """
    return {name: paths[0] for name, paths in find_robots().items()}


def example_robot_data_root() -> Path:
    """The share folder of the installed ``example-robot-data`` (its ``package://``
    root: ``<root>/robots/go1_description/...``).

    Raises:
        ConfigError: it is not installed (``pip install -e '.[robots]'``).
    """
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        raise ConfigError("example-robot-data is not installed (the real robots' URDFs): "
                          "pip install -e '.[robots]'") from None
    root = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (root / "robots").is_dir():
        raise ConfigError(f"example-robot-data is installed but has no robots folder at {root}")
    return root


def resolve_urdf(spec: RobotSpec) -> Path:
    """The URDF file of ``spec``.

    Raises:
        ConfigError: the file does not exist, or example-robot-data is not installed.
    """
    where = spec.source or "the robot"
    if spec.is_example_robot_data:
        path = example_robot_data_root() / spec.urdf[len(ERD_PREFIX):]
    else:
        base = spec.source.parent if spec.source is not None else models_dir()
        path = (base / spec.urdf).resolve()
    if not path.is_file():
        raise ConfigError(f"{where}: urdf: file not found: {path}")
    return path


# ---------------------------------------------------------------------------------------
# Loading.


def load_robot_spec(name_or_path: str | os.PathLike) -> RobotSpec:
    """Load a robot YAML by name (a file along :func:`robot_path`: ``models/`` and
    ``$DRAKE_QMPC_ROBOT_PATH``) or path.

    Raises:
        ConfigError: unknown robot (listing the known ones), unreadable file, unknown or
            mistyped key (named with its path), bad value.
    """
    path, raw = read_yaml_mapping(name_or_path, list_robots(), "robot")
    defaults = raw.pop("defaults", None) or {}
    for hidden in ("source",):
        if hidden in raw:
            raise ConfigError(f"{path}: {hidden}: unknown key")
    problem = check_yaml(raw, RobotSpec)
    if problem:
        raise ConfigError(f"{path}: {problem}")
    if not isinstance(defaults, dict):
        raise ConfigError(f"{path}: defaults: expected a mapping of scenario fields")
    try:
        spec = yaml_load_typed(schema=RobotSpec, data=yaml_dump(raw), defaults=RobotSpec())
    except Exception as err:  # anything check_yaml lets through
        raise ConfigError(f"{path}: {type(err).__name__}: {err}") from err
    spec = dataclasses.replace(spec, source=path.resolve(), defaults=defaults)
    try:
        spec.validate()
    except ValueError as err:
        raise ConfigError(f"{path}: {err}") from None
    return spec
