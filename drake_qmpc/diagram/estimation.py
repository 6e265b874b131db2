"""The estimation steps of the quadruped diagram: the estimator of ``estimator.kind`` and
what it reads.

:func:`MakeEstimator` builds the estimator of a kind (:data:`ESTIMATOR_FACTORIES`), a system
of the estimator contract (:mod:`drake_qmpc.systems.estimators`). The factories live here,
in the diagram layer, not beside the contract: the estimators import the contract, so a
factory table there would import them back. :func:`AddSensing` wires the estimator's inputs
by name: the simulated sensors it reads (:class:`drake_qmpc.systems.sensors.Sensors`), the
true state through the ``latency.sensing`` delay line, the reference's ``leg_reference``.
"""

from __future__ import annotations

from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import DiscreteTimeDelay

from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.sensors import delay_steps
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.loading import AddedQuadruped
from drake_qmpc.scenario import Scenario
from drake_qmpc.systems.kinematic_inertial import KinematicInertialEstimator
from drake_qmpc.systems.mocap_imu import MocapImuEstimator
from drake_qmpc.systems.sensors import SENSOR_PORTS, Sensors, sensor_inputs_of
from drake_qmpc.systems.truth import TruthEstimator


def _ground_height(terrain):
    """The ground's height [m] under world points (x, y) [m] (arrays), from the terrain's
    map; None on flat ground."""
    if terrain.is_flat:
        return None
    return terrain.map().height


def _MakeTruth(model: QuadrupedModel, scenario: Scenario, plant) -> TruthEstimator:
    return TruthEstimator(model, scenario.estimator, scenario.sensor_noise,
                          ground_height=_ground_height(scenario.terrain))


def _MakeMocapImu(model: QuadrupedModel, scenario: Scenario, plant) -> MocapImuEstimator:
    mocap = scenario.sensors.mocap
    R_BS, p_BS = scenario.sensors.imu.pose_in_base(model)
    return MocapImuEstimator(model, scenario.estimator,
                             gravity_z=float(plant.gravity_field().gravity_vector()[2]),
                             capture_period=mocap.period, latency=mocap.latency_s,
                             imu_rotation=R_BS, imu_position=p_BS)


def _MakeKinematicInertial(model: QuadrupedModel, scenario: Scenario, plant
                           ) -> KinematicInertialEstimator:
    """Its ``estimator.kinematic_inertial`` settings, at ``estimator.period``, the output
    velocities low-passed at ``estimator.velocity_cutoff_hz``, the IMU where
    ``sensors.imu`` puts it."""
    cfg = scenario.estimator
    R_BS, p_BS = scenario.sensors.imu.pose_in_base(model)
    return KinematicInertialEstimator(model, cfg.kinematic_inertial, period=cfg.period,
                                      velocity_cutoff_hz=cfg.velocity_cutoff_hz,
                                      imu_rotation=R_BS, imu_position=p_BS)


#: ``estimator.kind`` -> factory ``(model, scenario, plant) -> LeafSystem`` of the
#: estimator contract (:mod:`drake_qmpc.systems.estimators`).
ESTIMATOR_FACTORIES = {
    "truth": _MakeTruth,
    "mocap_imu": _MakeMocapImu,
    "kinematic_inertial": _MakeKinematicInertial,
}

#: The diagram's signals an estimator's input may name besides the sensors' outputs.
ESTIMATOR_SIGNALS = ("plant_state", "leg_reference")


def MakeEstimator(kind: str, model: QuadrupedModel, scenario: Scenario,
                  plant: MultibodyPlant) -> LeafSystem:
    """The estimator of ``kind`` (a value of ``estimator.kind``) for ``scenario``'s robot
    ``model`` (``plant`` gives the gravity).

    Raises:
        ConfigError: an unknown kind.
    """
    factory = ESTIMATOR_FACTORIES.get(kind)
    if factory is None:
        raise ConfigError(f"estimator.kind: unknown estimator {kind!r}; known: "
                          f"{', '.join(ESTIMATOR_FACTORIES)}")
    return factory(model, scenario, plant)


def AddEstimator(builder: DiagramBuilder, scenario: Scenario, robot: AddedQuadruped
                 ) -> LeafSystem:
    """The estimator of ``estimator.kind``, named ``estimator`` (its inputs are wired by
    :func:`AddSensing`)."""
    return builder.AddNamedSystem("estimator", MakeEstimator(
        scenario.estimator.kind, robot.model, scenario, robot.plant))


def AddSensing(builder: DiagramBuilder, scenario: Scenario, robot: AddedQuadruped,
               estimator: LeafSystem, true_state, applied, reference: LeafSystem
               ) -> tuple[Sensors | None, list]:
    """The estimator's inputs, wired by name: the sensors it reads (``sensors``, built
    with only those outputs, on ``sensors`` and ``latency``), the true state
    (``plant_state``, through ``sensing_delay`` if ``latency.sensing`` is not 0) and the
    reference's ``leg_reference``.

    Returns:
        The sensors (None if the estimator reads none) and the sensing delay lines.

    Raises:
        ConfigError: an estimator input of none of these names.
    """
    c, plant = builder.Connect, robot.plant
    step = scenario.plant.multibody.time_step
    sensing_delays = []
    sensed_state = true_state
    needs = sensor_inputs_of(estimator)
    inputs = [estimator.get_input_port(i).get_name()
              for i in range(estimator.num_input_ports())]
    n_sense = delay_steps(scenario.latency.sensing, step)
    if "plant_state" in inputs and n_sense:
        delay = builder.AddNamedSystem("sensing_delay", DiscreteTimeDelay(
            step, n_sense, true_state.size()))
        c(true_state, delay.get_input_port())
        sensed_state = delay.get_output_port()
        sensing_delays.append(delay)
    sensors = None
    if needs:
        sensors = builder.AddNamedSystem("sensors", Sensors(
            plant, robot.model, scenario.sensors, scenario.latency, step, outputs=needs))
        plant_ports = {"body_poses": plant.get_body_poses_output_port(),
                       "body_spatial_velocities": plant.get_body_spatial_velocities_output_port(),
                       "body_spatial_accelerations":
                           plant.get_body_spatial_accelerations_output_port(),
                       "plant_state": true_state, "applied_torques": applied}
        for i in range(sensors.num_input_ports()):
            port = sensors.get_input_port(i)
            c(plant_ports[port.get_name()], port)
    for name in inputs:
        if name in SENSOR_PORTS:
            c(sensors.GetOutputPort(name), estimator.GetInputPort(name))
        elif name == "plant_state":
            c(sensed_state, estimator.GetInputPort(name))
        elif name == "leg_reference":
            c(reference.GetOutputPort("leg_reference"), estimator.GetInputPort(name))
        else:
            raise ConfigError(f"estimator.kind: the {scenario.estimator.kind} estimator's "
                              f"input {name!r} is none of the diagram's signals "
                              f"({', '.join((*SENSOR_PORTS, *ESTIMATOR_SIGNALS))})")
    return sensors, sensing_delays
