"""The closed loop of the paper's Fig. 2 as one Drake Diagram.

    plant --state--> [Sensors] --> estimator --> reference --> CentroidalMpc
      ^                                  |              |                  |
      |                                  +--------------+------------------+
      +---- joint torques -- TorqueController <-- leg_reference, contact_forces

:func:`MakeQuadrupedDiagram` is a short list of steps, each a function of its own part of
the scenario, in the spirit of Drake's ``examples/hardware_sim``. In order (the order of
the systems in the diagram): :func:`AddPlant`; the estimator of ``estimator.kind``
(:func:`~drake_qmpc.diagram.estimation.AddEstimator`); the reference, MPC and torque
controller (:func:`~drake_qmpc.diagram.control.AddControl`); :func:`AddMonitors`;
:func:`AddJointOrder`; the torques to the motors through the ``latency.actuation`` delay
(:func:`~drake_qmpc.diagram.control.AddActuation`); the estimator's inputs, the sensors and
the ``latency.sensing`` delay (:func:`~drake_qmpc.diagram.estimation.AddSensing`);
:func:`AddDisturbances`; the reference's command source
(:func:`~drake_qmpc.diagram.control.AddCommandSource`); the controllers' wires
(:func:`~drake_qmpc.diagram.control.ConnectControl`); :func:`AddLogging`;
:func:`AddVisualization`.

The estimation steps are in :mod:`drake_qmpc.diagram.estimation` (with the estimators'
factories), the control steps in :mod:`drake_qmpc.diagram.control`; simulating the diagram
in :mod:`drake_qmpc.simulate`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NamedTuple

from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, MatrixGain, VectorLogSink

from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.diagram.control import (
    AddActuation,
    AddCommandSource,
    AddControl,
    ConnectControl,
    MakeCommandMode,
    WithSteppingGait,
    warn_dynamic_gait_weights,
)
from drake_qmpc.diagram.estimation import AddEstimator, AddSensing
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.loading import AddedQuadruped, AddQuadruped
from drake_qmpc.robots.spec import load_robot_spec
from drake_qmpc.scenario import Scenario
from drake_qmpc.systems.command_reference import CommandReference
from drake_qmpc.systems.disturbances import PushApplier, StateFaultInjector
from drake_qmpc.systems.modes import ModeManager
from drake_qmpc.systems.monitors import FallMonitor, FootForces
from drake_qmpc.systems.mpc import CentroidalMpc
from drake_qmpc.systems.offline_reference import OfflineReference
from drake_qmpc.systems.push_recovery import PushRecovery
from drake_qmpc.systems.sensors import Sensors
from drake_qmpc.systems.torque import TorqueController


@dataclass
class QuadrupedDiagram:
    """The built diagram and handles to its parts and logs."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: object
    estimator: object  # the estimator of estimator.kind (a LeafSystem)
    reference: OfflineReference | CommandReference
    mpc: CentroidalMpc
    torque: TorqueController
    modes: ModeManager
    monitor: FallMonitor
    loggers: dict[str, VectorLogSink]
    scenario: Scenario
    # The robot as the controllers see it (canonical leg order; see drake_qmpc.core.model).
    model: QuadrupedModel
    visualizer: object = None
    duration: float = 0.0
    # The sensors the estimator reads (None for the truth estimator), and the sensing
    # delay lines to fill at the initial state.
    sensors: Sensors | None = None
    sensing_delays: list = dataclasses.field(default_factory=list)


#: Logged signals: name -> (system, output port (None: the system is a port), period [s]).
#: A logger samples at the end of a step, before that time's updates: the MPC's entries
#: logged at t are from the solve at t - mpc_period, the plan in force over
#: [t - mpc_period, t).
_LOGS = {
    "plant_state": ("plant_state", None, 0.01),  # the true state, canonical layout
    "body_state": ("estimator", "body_state", 0.01),
    "contact_estimate": ("estimator", "contact_estimate", 0.01),
    "body_reference": ("reference", "body_reference", 0.01),
    "contact_forces": ("mpc", "contact_forces", None),  # every MPC update
    "solve_info": ("mpc", "solve_info", None),
    "joint_torques": ("torque", "joint_torques", 0.01),
    "torque_info": ("torque", "torque_info", 0.01),
    "leg_reference": ("reference", "leg_reference", 0.01),
    "body_contact": ("monitor", "body_contact", 0.01),
    "mode": ("modes", "mode", 0.01),
    "push_wrench": ("pushes", "wrench", 0.01),
    "foot_forces": ("foot_forces", "foot_forces", 0.01),  # measured (the plant's contacts)
}


class PlantPorts(NamedTuple):
    """The plant's state output and actuation input in the canonical joint order."""

    state: object  # OutputPort: the true state, model.state_layout
    actuation: object  # InputPort: the joint torques, canonical order


def AddPlant(builder: DiagramBuilder, scenario: Scenario) -> AddedQuadruped:
    """The plant (named ``plant``) and scene graph of the scenario's ``robot`` on its
    ground (``plant``, ``terrain``), with its ``payload``."""
    robot = AddQuadruped(builder, load_robot_spec(scenario.robot), scenario.plant,
                         payload=scenario.payload, terrain=scenario.terrain)
    robot.plant.set_name("plant")
    return robot


def AddMonitors(builder: DiagramBuilder, robot: AddedQuadruped
                ) -> tuple[FallMonitor, FootForces]:
    """The fall monitor (``monitor``) and the measured foot forces (``foot_forces``), on
    the plant's outputs."""
    plant, scene_graph, _, model = robot
    monitor = builder.AddNamedSystem("monitor", FallMonitor(plant, model))
    foot_forces = builder.AddNamedSystem("foot_forces", FootForces(plant, model))
    builder.Connect(plant.get_state_output_port(), monitor.GetInputPort("plant_state"))
    builder.Connect(scene_graph.get_query_output_port(),
                    monitor.GetInputPort("geometry_query"))
    builder.Connect(plant.get_contact_results_output_port(),
                    foot_forces.GetInputPort("contact_results"))
    return monitor, foot_forces


def AddJointOrder(builder: DiagramBuilder, robot: AddedQuadruped) -> PlantPorts:
    """The plant's state and actuation in the canonical joint order.

    The robot's own joint order meets the canonical one (legs FL, FR, RL, RR) in two
    places only: the true state read from the plant (``plant_state``), and the torques
    written to it (``to_actuation``); a robot in the canonical order needs neither.
    """
    plant, model = robot.plant, robot.model
    if model.plant_order_is_canonical:
        return PlantPorts(plant.get_state_output_port(), plant.get_actuation_input_port())
    to_state = builder.AddNamedSystem("plant_state", MatrixGain(model.plant_to_state()))
    builder.Connect(plant.get_state_output_port(), to_state.get_input_port())
    to_actuation = builder.AddNamedSystem(
        "to_actuation", MatrixGain(model.torques_to_actuation()))
    builder.Connect(to_actuation.get_output_port(), plant.get_actuation_input_port())
    return PlantPorts(to_state.get_output_port(), to_actuation.get_input_port())


def AddDisturbances(builder: DiagramBuilder, pushes, faults, robot: AddedQuadruped,
                    estimate) -> tuple[PushApplier | None, object]:
    """The ``pushes`` on the base (``pushes``) and the ``faults.nan_state`` and
    ``faults.nan_base`` windows on the estimate (``state_faults``), each only if the
    scenario has some.

    Returns:
        The push applier (or None) and the estimate the controllers read (an output port).
    """
    applier = None
    if pushes:  # the plant evaluates this input every step: only wire it if used
        plant = robot.plant
        applier = builder.AddNamedSystem("pushes", PushApplier(
            pushes, plant.GetBodyByName(robot.model.base_body).index()))
        builder.Connect(applier.GetOutputPort("spatial_forces"),
                        plant.get_applied_spatial_force_input_port())
    if faults.nan_state or faults.nan_base:
        L = robot.model.state_layout
        base = [i for part in (L.quat, L.p, L.w, L.v) for i in range(part.start, part.stop)]
        injector = builder.AddNamedSystem("state_faults", StateFaultInjector(
            estimate.size(), faults.nan_state, faults.nan_base, base))
        builder.Connect(estimate, injector.get_input_port())
        estimate = injector.get_output_port()
    return applier, estimate


def AddLogging(builder: DiagramBuilder, systems: dict, mpc_period: float
               ) -> dict[str, VectorLogSink]:
    """A logger (``log_<name>``) per signal of :data:`_LOGS` whose system is there:
    ``systems`` maps a name of ``_LOGS`` to a system or an output port (or None); an entry
    of no period logs every ``mpc_period`` [s]."""
    loggers = {}
    for name, (sys_name, port, period) in _LOGS.items():
        system = systems[sys_name]
        if system is None or (port is not None and not system.HasOutputPort(port)):
            continue
        out = system if port is None else system.GetOutputPort(port)
        logger = LogVectorOutput(out, builder, publish_period=period or mpc_period)
        logger.set_name(f"log_{name}")
        loggers[name] = logger
    return loggers


def AddVisualization(builder: DiagramBuilder, scene_graph, meshcat
                     ) -> MeshcatVisualizer | None:
    """A Meshcat visualizer at 30 Hz drawing into ``meshcat`` (None: none)."""
    if meshcat is None:
        return None
    params = MeshcatVisualizerParams()
    params.publish_period = 1.0 / 30.0
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)


def MakeQuadrupedDiagram(scenario: Scenario, *, meshcat=None,
                         command_input: bool = False,
                         log_measured_forces: bool = True) -> QuadrupedDiagram:
    """Wire plant + SceneGraph + estimator, reference, MPC and torque systems.

    The diagram has two input ports, ``command`` (:data:`~drake_qmpc.core.layout.COMMAND`)
    and ``gait`` (an index into :data:`~drake_qmpc.core.gait.GAIT_NAMES`). With an offline
    reference they are ignored; with a command timeline (``reference:
    !CommandTimelineParams``) a source inside the diagram drives them and they are not
    exported; with ``command_input=True`` the diagram follows them (the timeline, if any,
    gives only the limits, gaits and starting height), e.g. for ``qmpc drive``.

    Args:
        scenario: the experiment (validated here).
        meshcat: a ``pydrake.geometry.Meshcat`` to draw into (and record), or None.
        command_input: follow the exported ``command`` and ``gait`` ports.
        log_measured_forces: log the feet's measured contact forces (``foot_forces``,
            for the plots and the replay). False for a run that only scores its logs (a
            study's): reading the plant's contact results costs about 0.25 ms, a contact
            solve, at every log sample (some 8 % of a closed loop's time).

    Returns:
        The diagram with loggers for every signal the metrics need.
    """
    scenario.validate()
    builder = DiagramBuilder()
    robot = AddPlant(builder, scenario)
    warn_dynamic_gait_weights(scenario)
    follows_command = scenario.has_command or command_input
    command_mode = WithSteppingGait(MakeCommandMode(scenario), scenario, robot.model) \
        if follows_command else None
    body_reference = None if scenario.has_command else scenario.make_reference()
    estimator = AddEstimator(builder, scenario, robot)
    control = AddControl(builder, scenario, robot.model, body_reference=body_reference,
                         command_mode=command_mode)
    monitor, foot_forces = AddMonitors(builder, robot)
    plant_ports = AddJointOrder(builder, robot)
    applied = AddActuation(builder, scenario.latency, scenario.plant.multibody.time_step,
                           control.torque, plant_ports.actuation, scenario.faults)
    sensors, sensing_delays = AddSensing(builder, scenario, robot, estimator,
                                         plant_ports.state, applied, control.reference)
    pushes, estimate = AddDisturbances(builder, scenario.pushes, scenario.faults, robot,
                                       estimator.GetOutputPort("estimated_state"))
    recovery = None
    if scenario.push_recovery.enabled:
        if not follows_command:
            raise ConfigError("push_recovery.enabled needs a reference that follows a command: "
                              "a command timeline (reference: !CommandTimelineParams) or "
                              "qmpc drive")
        recovery = builder.AddNamedSystem("push_recovery", PushRecovery(
            scenario.push_recovery, robot.model.state_layout, period=scenario.mpc_period))
        builder.Connect(estimate, recovery.GetInputPort("estimated_state"))
        builder.Connect(estimator.GetOutputPort("foot_positions"),
                        recovery.GetInputPort("foot_positions"))
    AddCommandSource(builder, scenario.reference
                     if scenario.has_command and not command_input else None,
                     control.reference, recovery=recovery)
    ConnectControl(builder, estimate, estimator, control)
    # The monitor reads the mode: a robot lying down on purpose has not fallen.
    builder.Connect(control.modes.GetOutputPort("mode"), monitor.GetInputPort("mode"))
    loggers = AddLogging(builder, {
        "plant_state": plant_ports.state, "estimator": estimator,
        "reference": control.reference, "mpc": control.mpc, "torque": control.torque,
        "modes": control.modes, "monitor": monitor, "pushes": pushes,
        "foot_forces": foot_forces if log_measured_forces else None},
        scenario.mpc_period)
    visualizer = AddVisualization(builder, robot.scene_graph, meshcat)

    diagram = builder.Build()
    diagram.set_name(f"quadruped_{scenario.name}")
    return QuadrupedDiagram(diagram=diagram, plant=robot.plant, scene_graph=robot.scene_graph,
                            estimator=estimator, reference=control.reference,
                            mpc=control.mpc, torque=control.torque, modes=control.modes,
                            monitor=monitor,
                            loggers=loggers, scenario=scenario, model=robot.model,
                            visualizer=visualizer,
                            duration=scenario.sim_duration(body_reference),
                            sensors=sensors, sensing_delays=sensing_delays)
