"""Scenarios: every knob of a run in one typed dataclass, loaded from YAML.

Loaded with Drake's ``yaml_load_typed`` (as Drake's ``hardware_sim`` example does). Before
that, the parsed YAML is checked against the schema's type hints (:func:`check_yaml`), so
that a wrong key or value is a :class:`~drake_qmpc.errors.ConfigError` naming the file and
the field's full path, e.g. ``mpc.horizon: expected an integer, got 'ten'``. Each
component's ``validate()`` then checks ranges; :meth:`Scenario.validate` prefixes its
messages with the section (``mpc.horizon must be a positive integer, got 0``).

The body reference is a tagged union (:data:`~drake_qmpc.core.experiments.ReferenceParams`):
the YAML tag names the trajectory's parameter class::

    reference: !TrotStraightParams {cruise_speed: 0.4}
"""


import dataclasses
import re
import typing
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

from pydrake.common.yaml import yaml_dump, yaml_dump_typed, yaml_load, yaml_load_typed
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_qmpc.core.body_reference import BodyReference
from drake_qmpc.core.centroidal import VARIANTS
from drake_qmpc.core.command import CommandLimits, CommandTimelineParams
from drake_qmpc.core.disturbances import Faults, Push
from drake_qmpc.core.estimation import EstimatorConfig, TruthEstimatorNoise
from drake_qmpc.core.experiments import ReferenceParams, StandParams, make_reference
from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import GaitConfig
from drake_qmpc.core.modes import ModeConfig
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.push_recovery import PushRecoveryConfig
from drake_qmpc.core.robot_scaling import derived_defaults
from drake_qmpc.core.sensors import LatencyConfig, SensorsConfig
from drake_qmpc.core.torques import TorqueGains
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.environment import Payload, PlantConfig, Terrain
from drake_qmpc.robots.loading import LoadQuadrupedModel
from drake_qmpc.robots.spec import DEFAULT_ROBOT, RobotSpec, load_robot_spec
from drake_qmpc.yaml_schema import check_yaml, merged, read_mapping_file, read_yaml_mapping

#: The MPC variants a scenario runs with (drake_qmpc.core.centroidal.VARIANTS).
CONTROLLERS = VARIANTS


@dataclass
class Scenario:
    """A complete simulated experiment."""

    # Short name (used for output folders).
    name: str = "stand"
    # One line shown by `qmpc list`.
    description: str = "Stand still on four feet."
    # The robot: a name in models/ (`qmpc list` lists them: table1, the paper's, go1, ...)
    # or a path to a robot YAML. Its `defaults` apply under the scenario file's values.
    robot: str = DEFAULT_ROBOT
    # Simulated time [s]; 0 means the length of the reference.
    duration: float = 0.0
    # The offline body reference (Sec. IV-A: generated offline): one parameter dataclass
    # per trajectory, chosen by its YAML tag, e.g. `!TrotStraightParams {cruise_speed: 0.4}`
    # (see drake_qmpc.core.experiments).
    reference: ReferenceParams = field(default_factory=StandParams)
    gait: GaitConfig = field(default_factory=lambda: GaitConfig(name="stand"))
    # What a velocity command may ask (a command timeline, `qmpc drive`, the diagram's
    # command port) and how fast it changes; the robot's, from its size, unless its YAML
    # gives them.
    command_limits: CommandLimits = field(default_factory=CommandLimits)
    foothold: FootholdConfig = field(default_factory=FootholdConfig)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    # MPC update period [s] (the paper: 100 Hz).
    mpc_period: float = 0.01
    # Reference generator update period [s] (the paper: 500 Hz).
    reference_period: float = 0.002
    # The state estimator (estimator.kind: truth, mocap_imu, kinematic_inertial).
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    # The simulated sensors the mocap_imu and kinematic_inertial estimators read (IMU,
    # encoders, joint torques, motion capture), and the loop's delays (sensing, actuation).
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    latency: LatencyConfig = field(default_factory=LatencyConfig)
    torque: TorqueGains = field(default_factory=TorqueGains)
    # The controller's modes (passive, damping, locomotion), the e-stop's damping, and
    # the faults that end locomotion (drake_qmpc.core.modes).
    modes: ModeConfig = field(default_factory=ModeConfig)
    # Push recovery by stepping, standing (drake_qmpc.core.push_recovery; off by default;
    # needs the reference to follow a command: a command timeline, or qmpc drive).
    push_recovery: PushRecoveryConfig = field(default_factory=PushRecoveryConfig)
    plant: PlantConfig = field(default_factory=PlantConfig)
    # Drake's simulator options. The diagram is discrete (no continuous state), so only
    # target_realtime_rate (0 = as fast as possible; 1 to watch in Meshcat at real time)
    # and publish_every_time_step matter; the integrator fields are unused.
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    # Use the plant's total mass in the MPC instead of mpc.mass (legs are light, not zero);
    # an unknown payload is never counted.
    mpc_mass_from_plant: bool = True
    # Disturbances (see drake_qmpc.core.disturbances and drake_qmpc.robots.environment): external pushes on the base, a payload
    # the controller does not know about, the terrain, estimator noise, injected faults.
    pushes: list[Push] = field(default_factory=list)
    payload: Payload = field(default_factory=Payload)
    terrain: Terrain = field(default_factory=Terrain)
    sensor_noise: TruthEstimatorNoise = field(default_factory=TruthEstimatorNoise)
    faults: Faults = field(default_factory=Faults)

    def validate(self) -> None:
        """Raise ConfigError naming the first bad value by its path, e.g. ``mpc.horizon``.

        Calls every section's ``validate()`` and prefixes its message with the section.
        """
        if not isinstance(self.reference, typing.get_args(ReferenceParams)):
            raise ConfigError(
                f"reference: expected one of "
                f"{', '.join(c.__name__ for c in typing.get_args(ReferenceParams))}, "
                f"got {type(self.reference).__name__}")
        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError(f"robot: expected a robot name or a robot YAML path, got "
                              f"{self.robot!r}")
        for name in ("duration", "mpc_period", "reference_period"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ConfigError(f"{name}: expected a number, got {value!r}")
        if not self.duration >= 0:
            raise ConfigError(f"duration must be >= 0, got {self.duration}")
        for name in ("mpc_period", "reference_period"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        sections = [(name, getattr(self, name)) for name in (
            "reference", "gait", "command_limits", "foothold", "mpc", "estimator", "sensors",
            "latency",
            "torque", "modes", "push_recovery", "plant")]
        sections.append(("simulator", _SimulatorChecks(self.simulator)))
        sections += [(f"pushes[{i}]", push) for i, push in enumerate(self.pushes)]
        sections += [(name, getattr(self, name)) for name in (
            "payload", "terrain", "sensor_noise", "faults")]
        for path, section in sections:
            _validate_section(path, section)
        _check_periods(self)

    def make_reference(self) -> BodyReference:
        """The body reference of :attr:`reference` (validated first).

        Raises:
            ConfigError: naming the bad parameter as ``reference.NAME``.
        """
        _validate_section("reference", self.reference)
        return make_reference(self.reference)

    @property
    def has_command(self) -> bool:
        """True if the reference is a velocity-command timeline (closed loop)."""
        return isinstance(self.reference, CommandTimelineParams)

    def sim_duration(self, reference: BodyReference | None = None) -> float:
        if self.duration > 0:
            return self.duration
        if self.has_command:
            return self.reference.duration
        return (reference or self.make_reference()).duration

    def with_controller(self, controller: str) -> "Scenario":
        """The scenario as ``controller`` (an MPC variant) runs it: ``mpc.variant`` set and
        the variant's settings ``mpc.variants.<v>`` and ``torque.variants.<v>`` applied over
        the shared ``mpc`` and ``torque``, with no variants left (so its YAML dump records
        the values used).

        Raises:
            ConfigError: an unknown controller; a bad value in its settings (named by its
                path, e.g. ``mpc.variants.mit.w_p``).
        """
        if controller not in CONTROLLERS:
            raise ConfigError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
        for path, section in (("mpc", self.mpc), ("torque", self.torque)):
            _validate_section(path, section)
        return dataclasses.replace(self, mpc=self.mpc.resolved(controller),
                                   torque=self.torque.resolved(controller))


def _validate_section(path: str, section) -> None:
    """``section.validate()``, its ValueError (or TypeError, from a value of the wrong type
    set in Python) re-raised as a ConfigError prefixed with ``path``."""
    try:
        section.validate()
    except ValueError as err:  # ConfigError included
        raise ConfigError(f"{path}.{err}") from err
    except TypeError as err:
        raise ConfigError(f"{path}: a value has the wrong type ({err})") from err


def _check_periods(sc: Scenario) -> None:
    """Every period and delay of the loop a whole number of the plant's steps (to 1e-9,
    relative): the plant advances in steps, so an update between two of them sees the last
    step's state, and a delay line delays whole steps. An ``mpc_period`` of 0.0125 s at 1 ms
    would solve on a plant state up to 0.5 ms old, and a latency of 2.5 ms would be 3 ms.
    (Motion capture runs off the step grid on purpose: ``sensors.mocap``.)

    Raises:
        ConfigError: naming the first such field, e.g. ``mpc_period``.
    """
    step = sc.plant.multibody.time_step
    periods = {"mpc_period": sc.mpc_period, "reference_period": sc.reference_period,
               "estimator.period": sc.estimator.period, "torque.period": sc.torque.period,
               "latency.sensing": sc.latency.sensing,
               "latency.actuation": sc.latency.actuation}
    for name, settings in sc.torque.variants.items():
        if settings.period is not None:
            periods[f"torque.variants.{name}.period"] = settings.period
    for name, value in periods.items():
        if value > 0 and not _whole_steps(value, step):
            raise ConfigError(f"{name} must be a whole number of the plant's steps "
                              f"(plant.multibody.time_step {step:g} s), got {value:g}")
    rate = sc.sensors.imu.rate_hz
    if not _whole_steps(1.0 / rate, step):
        raise ConfigError(f"sensors.imu.rate_hz: its period must be a whole number of the "
                          f"plant's steps (plant.multibody.time_step {step:g} s), got "
                          f"{rate:g} Hz")


def _whole_steps(period: float, step: float) -> bool:
    """``period`` [s] is k >= 1 steps of ``step`` [s], to 1e-9 relative."""
    k = round(period / step)
    return k >= 1 and abs(period - k * step) <= 1e-9 * period


@dataclass
class _SimulatorChecks:
    """``validate()`` for Drake's SimulatorConfig (a bound struct without one)."""

    config: SimulatorConfig

    def validate(self) -> None:
        c = self.config
        if c.integration_scheme not in GetIntegrationSchemes():
            raise ValueError(f"integration_scheme must be one of {GetIntegrationSchemes()}, "
                             f"got {c.integration_scheme!r}")
        for name in ("max_step_size", "accuracy"):
            if not getattr(c, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(c, name)}")
        if not c.target_realtime_rate >= 0:
            raise ValueError(f"target_realtime_rate must be >= 0, got {c.target_realtime_rate}")
        if c.start_time != 0:
            raise ValueError(f"start_time must be 0 (the references and the gait start at "
                             f"t = 0), got {c.start_time}")


# ---------------------------------------------------------------------------------------
# A robot's defaults: the scenario values that scale with the robot (robots.spec.RobotSpec).


def _reference_classes() -> dict[str, type]:
    """Trajectory name -> parameter class, for every member of ReferenceParams."""
    return {cls.name: cls for cls in typing.get_args(ReferenceParams)}


def check_robot_defaults(spec: RobotSpec) -> None:
    """Checks a robot's ``defaults``: a partial scenario, with ``references`` (per
    trajectory; ``all`` for the fields every trajectory has) in place of ``reference``.

    Raises:
        ConfigError: naming the robot file and ``defaults.<field>``.
    """
    path, defaults = spec.source or "the robot", spec.defaults or {}
    if "reference" in defaults:
        raise ConfigError(f"{path}: defaults.reference: a robot sets reference parameters "
                          "per trajectory, under defaults.references (e.g. "
                          "references: {all: {base_height: 0.3}})")
    for key in ("robot", "name", "description"):
        if key in defaults:
            raise ConfigError(f"{path}: defaults.{key}: not a robot default")
    rest = {k: v for k, v in defaults.items() if k != "references"}
    problem = check_yaml(rest, Scenario, "defaults")
    if problem:
        raise ConfigError(f"{path}: {problem}")
    refs = defaults.get("references", {}) or {}
    problem = check_yaml(refs, dict[str, dict], "defaults.references")
    if problem:
        raise ConfigError(f"{path}: {problem}")
    classes = _reference_classes()
    for traj, values in refs.items():
        where = f"defaults.references.{traj}"
        if traj == "all":
            shared = set.intersection(*({f.name for f in dataclasses.fields(c)}
                                        for c in classes.values()))
            problem = next((f"{where}.{key}: unknown key (known: {', '.join(sorted(shared))})"
                            for key in values if key not in shared), None)
            problem = problem or check_yaml(values, dict[str, float], where)
        elif traj in classes:
            problem = check_yaml(values, classes[traj], where)
        else:
            problem = f"{where}: unknown trajectory (known: all, {', '.join(classes)})"
        if problem:
            raise ConfigError(f"{path}: {problem}")


def robot_defaults(spec: RobotSpec) -> dict:
    """The robot's defaults as a run gets them: those derived from the robot's size
    (:func:`drake_qmpc.core.robot_scaling.derived_defaults`), with its YAML's ``defaults``
    (checked) merged over them.

    Raises:
        ConfigError: a bad ``defaults`` entry, or a robot whose model gives no size (naming
            the robot file).
    """
    check_robot_defaults(spec)
    try:
        derived = derived_defaults(LoadQuadrupedModel(spec))
    except ConfigError:
        raise  # (it names its file: the robot's, or its URDF)
    except ValueError as err:
        raise ConfigError(f"{spec.source or spec.name}: {err}") from None
    return merged(derived, spec.defaults or {})


def robot_defaults_of(defaults: Mapping, reference_class: type) -> dict:
    """A robot's ``defaults`` (:func:`robot_defaults`) as parsed YAML of a scenario whose
    reference is a ``reference_class``: the partial scenario, its ``reference`` the values
    of ``references.all`` and ``references.<trajectory>`` (tagged with the class)."""
    defaults = dict(defaults)
    refs = defaults.pop("references", {}) or {}
    values = {**(refs.get("all") or {}), **(refs.get(reference_class.name) or {})}
    if values:
        defaults["reference"] = {"_tag": f"!{reference_class.__name__}", **values}
    return defaults


def scenarios_dir() -> Path:
    """The folder of the shipped scenario files: the package data ``drake_qmpc.scenarios``
    (the repository's ``diagrams/`` in an editable install, a copy in a wheel)."""
    return Path(str(files("drake_qmpc.scenarios")))


def list_scenarios() -> dict[str, Path]:
    """Scenario name -> file, for every ``diagrams/*.yaml``."""
    folder = scenarios_dir()
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def load_scenario(name_or_path: str | Path, *, robot: str | None = None,
                  overlays: Sequence[str | Path | Mapping] = ()) -> "Scenario":
    """Load a scenario by name (a file in diagrams/) or from a YAML path.

    The values come from, in this order (a later one wins): the code's defaults, the
    robot's ``defaults`` (:mod:`drake_qmpc.robots.spec`), the scenario file, each of
    ``overlays`` in turn.

    Args:
        name_or_path: a scenario name or a YAML file.
        robot: the robot (a name in models/ or a robot YAML path) replacing the file's
            ``robot``; its defaults apply.
        overlays: partial scenario mappings (a YAML file, e.g. ``qmpc run --weights
            FILE`` or a tuning's ``best.yaml``, or an already parsed mapping), each
            deep-merged over the file's YAML before the typed loading (mappings merge key
            by key, anything else is replaced), e.g. ``{mpc: {variants: {convex:
            {w_theta: [25, 25, 1000]}}}}``.

    Raises:
        ConfigError: unknown scenario or robot, unreadable file, unknown or mistyped key,
            bad value; for an overlay, a missing or unreadable file or a bad key in it
            (named by the overlay's file and the key's path).
    """
    path, raw = read_yaml_mapping(name_or_path, list_scenarios(), "scenario")
    problem = check_yaml(raw, Scenario)
    if problem:
        raise ConfigError(f"{path}: {problem}")
    sources = [(str(path), raw)]  # who set what, for the messages
    for over in overlays:
        sources.append((_overlay_name(over), read_overlay(over)))
        raw = merged(raw, sources[-1][1])
    if robot is not None:
        raw["robot"] = str(robot)
    robot_name = raw.get("robot", DEFAULT_ROBOT)
    if Path(robot_name).suffix and not Path(robot_name).is_absolute():
        # A robot YAML path in a scenario file is relative to the file.
        candidate = path.parent / robot_name
        if candidate.is_file() and robot is None:
            robot_name = raw["robot"] = str(candidate.resolve())
    spec = load_robot_spec(robot_name)
    defaults = robot_defaults_of(robot_defaults(spec), _reference_class(raw.get("reference")))
    values = merged(defaults, raw)
    try:
        scenario = yaml_load_typed(schema=Scenario, data=yaml_dump(values),
                                   defaults=Scenario())
    except Exception as err:  # anything check_yaml lets through
        raise ConfigError(f"{path}: {type(err).__name__}: {err}") from err
    try:
        scenario.validate()
    except ConfigError as err:
        robot_file = (str(spec.source or robot_name), defaults)
        raise ConfigError(f"{_who_set(str(err), [robot_file, *sources], str(path))}: "
                          f"{err}") from err
    # The gait as run (the table's values in the fields the file left out), so that the
    # run's scenario.yaml records them.
    scenario.gait = scenario.gait.resolved()
    return scenario


def read_overlay(overlay: str | Path | Mapping) -> dict:
    """A partial scenario mapping (``--weights FILE``), read and checked against the schema.

    Args:
        overlay: a YAML file path, or a mapping (parsed YAML: tags as ``_tag`` keys).

    Raises:
        ConfigError: a missing or unreadable file, invalid YAML, a document that is not a
            mapping, or a key or value that does not fit the scenario's schema (the file
            and the key's path named, e.g. ``best.yaml: mpc.variants.mit.w_q: unknown key``).
    """
    if isinstance(overlay, Mapping):
        raw = dict(overlay)
    else:
        raw = read_mapping_file(Path(overlay), "weights file", "scenario")
    where = _overlay_name(overlay)
    problem = check_yaml(raw, Scenario)
    if problem:
        raise ConfigError(f"{where}: {problem}")
    return raw


def _overlay_name(overlay: str | Path | Mapping) -> str:
    """How messages name an overlay: its file (a path, never a name, whatever its suffix),
    or "overlay" for a mapping."""
    return "overlay" if isinstance(overlay, Mapping) else str(Path(overlay))


def _who_set(message: str, sources: Sequence[tuple[str, dict]], default: str) -> str:
    """The name of the last of ``sources`` (name, parsed YAML; later ones win) that sets the
    field a validation ``message`` starts with (``mpc.variants.mitt: ...``, ``pushes[1].start
    must be ...``), or ``default`` if none sets it (a code default's)."""
    match = re.match(r"[A-Za-z_][\w.\[\]]*", message)
    keys = re.sub(r"\[\d+\]", "", match.group(0)).split(".") if match else []
    for name, raw in reversed(sources):
        node = raw
        for key in keys:
            if isinstance(node, list):
                break  # a list is replaced whole: this source set it
            if not isinstance(node, dict) or key not in node:
                node = None
                break
            node = node[key]
        if keys and node is not None:
            return name
    return default


def overlay_scenario(scenario: "Scenario", overlays: Sequence[str | Path | Mapping]
                     ) -> "Scenario":
    """A :class:`Scenario` object with partial scenario mappings deep-merged over it (as
    :func:`load_scenario` merges them over a file), validated.

    Raises:
        ConfigError: as :func:`read_overlay`, or a bad value after the merge.
    """
    if not overlays:
        return scenario
    raw = yaml_load(data=yaml_dump_typed(scenario))
    sources = [(_overlay_name(over), read_overlay(over)) for over in overlays]
    for _, over in sources:
        raw = merged(raw, over)
    try:
        out = yaml_load_typed(schema=Scenario, data=yaml_dump(raw), defaults=Scenario())
    except Exception as err:  # anything check_yaml lets through
        raise ConfigError(f"overlay: {type(err).__name__}: {err}") from err
    try:
        out.validate()
    except ConfigError as err:
        raise ConfigError(f"{_who_set(str(err), sources, 'the scenario')}: {err}") from err
    return out


def _reference_class(raw_reference) -> type:
    """The parameter class a scenario file's ``reference`` names (its tag; no tag or no
    reference: the first of the union, StandParams)."""
    options = typing.get_args(ReferenceParams)
    if isinstance(raw_reference, dict) and "_tag" in raw_reference:
        tag = raw_reference["_tag"].lstrip("!")
        for cls in options:
            if cls.__name__ == tag:
                return cls
    return options[0]
