"""Scenarios: every knob of a run in one typed dataclass, loaded from YAML.

Loaded with Drake's ``yaml_load_typed`` (as Drake's ``hardware_sim`` example does), so a
misspelled key is an error that names it.
"""


import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import GaitConfig
from drake_qmpc.core.mpc_qp import MpcConfig
from drake_qmpc.core.trajectories import REFERENCE_BUILDERS, BodyReference, make_reference
from drake_qmpc.disturbances import Faults, Payload, Push, Terrain
from drake_qmpc.errors import ConfigError
from drake_qmpc.robot import PlantConfig
from drake_qmpc.systems.estimator import EstimatorConfig, SensorNoise
from drake_qmpc.systems.torque import TorqueGains

CONTROLLERS = ("proposed", "convex")


@dataclass
class ReferenceConfig:
    """Which offline body reference to follow (Sec. IV-A: generated offline)."""

    # One of stand, trot_in_place, trot_straight, stand_attitude, trot_circle_attitude.
    name: str = "stand"
    # Overrides of the builder's parameters (see drake_qmpc.core.trajectories), e.g.
    # {cruise_speed: 0.4}.
    params: dict[str, float] = field(default_factory=dict)


@dataclass
class Scenario:
    """A complete simulated experiment."""

    # Short name (used for output folders).
    name: str = "stand"
    # One line shown by `qmpc list`.
    description: str = "Stand still on four feet."
    # Simulated time [s]; 0 means the length of the reference.
    duration: float = 0.0
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    gait: GaitConfig = field(default_factory=lambda: GaitConfig(name="stand"))
    foothold: FootholdConfig = field(default_factory=FootholdConfig)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    # MPC update period [s] (the paper: 100 Hz).
    mpc_period: float = 0.01
    # Reference generator update period [s] (the paper: 500 Hz).
    reference_period: float = 0.002
    estimator: EstimatorConfig = field(default_factory=EstimatorConfig)
    torque: TorqueGains = field(default_factory=TorqueGains)
    plant: PlantConfig = field(default_factory=PlantConfig)
    # Use the plant's total mass in the MPC instead of mpc.mass (legs are light, not zero);
    # an unknown payload is never counted.
    mpc_mass_from_plant: bool = True
    # Disturbances (see drake_qmpc.disturbances): external pushes on the base, a payload
    # the controller does not know about, the terrain, estimator noise, injected faults.
    pushes: list[Push] = field(default_factory=list)
    payload: Payload = field(default_factory=Payload)
    terrain: Terrain = field(default_factory=Terrain)
    sensor_noise: SensorNoise = field(default_factory=SensorNoise)
    faults: Faults = field(default_factory=Faults)

    def validate(self) -> None:
        """Raise ConfigError naming the first bad value."""
        if self.reference.name not in REFERENCE_BUILDERS:
            raise ConfigError(f"reference.name: unknown reference {self.reference.name!r}; "
                              f"choose one of {sorted(REFERENCE_BUILDERS)}")
        if self.duration < 0:
            raise ConfigError(f"duration must be >= 0, got {self.duration}")
        for name in ("mpc_period", "reference_period"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} must be > 0, got {getattr(self, name)}")
        for i, push in enumerate(self.pushes):
            push.validate(i)
        self.payload.validate()
        self.terrain.validate()
        self.faults.validate()
        try:
            self.sensor_noise.validate()
            self.mpc.validate()
            self.estimator.validate()
            self.torque.validate()
            # Re-run the dataclasses' own checks (YAML loading assigns fields one by one).
            GaitConfig(**dataclasses.asdict(self.gait))
            FootholdConfig(**dataclasses.asdict(self.foothold))
            PlantConfig(**dataclasses.asdict(self.plant))
        except (ValueError, TypeError) as err:
            raise ConfigError(str(err)) from err

    def make_reference(self) -> BodyReference:
        try:
            return make_reference(self.reference.name, **self.reference.params)
        except (ValueError, TypeError) as err:
            raise ConfigError(f"reference.params: {err}") from err

    def sim_duration(self, reference: BodyReference | None = None) -> float:
        if self.duration > 0:
            return self.duration
        return (reference or self.make_reference()).duration

    def with_controller(self, controller: str) -> "Scenario":
        if controller not in CONTROLLERS:
            raise ConfigError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
        mpc = dataclasses.replace(self.mpc, variant=controller)
        return dataclasses.replace(self, mpc=mpc)


def scenarios_dir() -> Path:
    """The repository's ``diagrams/`` folder holding the scenario files."""
    return Path(__file__).resolve().parent.parent / "diagrams"


def list_scenarios() -> dict[str, Path]:
    """Scenario name -> file, for every ``diagrams/*.yaml``."""
    folder = scenarios_dir()
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def load_scenario(name_or_path: str | Path) -> "Scenario":
    """Load a scenario by name (a file in diagrams/) or from a YAML path.

    Raises:
        ConfigError: unknown scenario, unreadable file, unknown or mistyped key, bad value.
    """
    from pydrake.common.yaml import yaml_load_typed

    path = Path(name_or_path)
    if not path.suffix:
        known = list_scenarios()
        if str(name_or_path) not in known:
            raise ConfigError(f"unknown scenario {str(name_or_path)!r}; known: "
                              f"{', '.join(known) or '(none)'}")
        path = known[str(name_or_path)]
    if not path.is_file():
        raise ConfigError(f"scenario file not found: {path}")
    try:
        scenario = yaml_load_typed(schema=Scenario, filename=str(path), defaults=Scenario())
    except RuntimeError as err:
        raise ConfigError(f"{path.name}: {err}") from err
    except Exception as err:  # yaml syntax errors and type mismatches
        raise ConfigError(f"{path.name}: {type(err).__name__}: {err}") from err
    scenario.validate()
    return scenario
