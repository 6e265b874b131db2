"""The closed loop of the paper's Fig. 2 as one Drake Diagram, and a runner for it.

    plant --state--> [Sensors] --> estimator --> ReferenceGenerator --> CentroidalMpc
      ^                                  |                  |                     |
      |                                  +------------------+---------------------+
      +---- joint torques -- TorqueController <-- leg_reference, contact_forces

The estimator is chosen by ``estimator.kind`` (:data:`ESTIMATOR_FACTORIES`): ``truth`` reads
the plant's state; ``mocap_imu`` and ``kinematic_inertial`` read the simulated sensors
(:class:`drake_qmpc.systems.sensors.Sensors`), wired to their input ports by name.
``latency.sensing`` and ``latency.actuation`` put delay lines (in the Context) between the
plant and the estimator's inputs and between the torque controller and the motors.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, EventStatus
from pydrake.systems.primitives import (
    DiscreteTimeDelay,
    LogVectorOutput,
    MatrixGain,
    VectorLogSink,
)

from drake_qmpc.core.command import CommandMode, CommandTimelineParams
from drake_qmpc.core.fall import FallCriteria
from drake_qmpc.core.gait import Gait, gait_index
from drake_qmpc.core.layout import log_layouts
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.sensors import delay_steps
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.loading import AddQuadruped, SetStandingState
from drake_qmpc.robots.spec import load_robot_spec
from drake_qmpc.scenario import Scenario
from drake_qmpc.systems.command import CommandTimelineSource
from drake_qmpc.systems.disturbances import PushApplier, StateFaultInjector
from drake_qmpc.systems.estimator import StateEstimator
from drake_qmpc.systems.monitors import FallMonitor, FootForces
from drake_qmpc.systems.mpc import CentroidalMpc
from drake_qmpc.systems.reference import ReferenceGenerator
from drake_qmpc.systems.sensors import SENSOR_PORTS, Sensors, sensor_inputs_of
from drake_qmpc.systems.torque import TorqueController


@dataclass
class QuadrupedDiagram:
    """The built diagram and handles to its parts and logs."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: object
    estimator: object  # the estimator of estimator.kind (a LeafSystem)
    reference: ReferenceGenerator
    mpc: CentroidalMpc
    torque: TorqueController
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


#: Logged signals: name -> (system, output port (None: the system is a port), period [s]). A logger samples
#: at the end of a step, before that time's updates: the MPC's entries logged at t are
#: from the solve at t - mpc_period, the plan in force over [t - mpc_period, t).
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
    "push_wrench": ("pushes", "wrench", 0.01),
    "foot_forces": ("foot_forces", "foot_forces", 0.01),  # measured (the plant's contacts)
}


def _ground_height(terrain):
    """The ground's height [m] under a world x [m] (the terrain's step, if any)."""
    if terrain.step_height <= 0:
        return None
    return lambda x: terrain.step_height if x >= terrain.step_x else 0.0


def _make_truth(model, scenario, plant):
    return StateEstimator(model, scenario.estimator, scenario.sensor_noise,
                          ground_height=_ground_height(scenario.terrain))


def _make_mocap_imu(model, scenario, plant):
    from drake_qmpc.systems.mocap_imu import MocapImuEstimator

    mocap = scenario.sensors.mocap
    R_BS, p_BS = scenario.sensors.imu.pose_in_base(model)
    return MocapImuEstimator(model, scenario.estimator,
                             gravity_z=float(plant.gravity_field().gravity_vector()[2]),
                             capture_period=mocap.period, latency=mocap.latency_s,
                             imu_rotation=R_BS, imu_position=p_BS)


def _make_kinematic_inertial(model, scenario, plant):
    try:
        from drake_qmpc.systems.kinematic_inertial import make_estimator
    except ImportError as err:
        raise ConfigError("estimator.kind: kinematic_inertial is not available in this tree "
                          f"({err})") from err
    return make_estimator(model, scenario, plant)


#: ``estimator.kind`` -> factory ``(model, scenario, plant) -> LeafSystem``. The system's
#: input ports are wired by name: a sensor port (``SENSOR_PORTS``), ``plant_state`` (the
#: true state, canonical layout) or ``leg_reference`` (the ReferenceGenerator's: the gait
#: schedule's stance flags); it outputs ``estimated_state``, ``foot_positions``,
#: ``body_state`` and ``contact_estimate`` (INTERFACES.md).
ESTIMATOR_FACTORIES = {
    "truth": _make_truth,
    "mocap_imu": _make_mocap_imu,
    "kinematic_inertial": _make_kinematic_inertial,
}


#: Gaits with two-foot support lines or flight phases (see _warn_dynamic_gait_weights).
DYNAMIC_GAITS = ("flying_trot", "pace", "bound", "pronk", "gallop")


def _warn_dynamic_gait_weights(scenario: Scenario) -> None:
    """One warning when a dynamic gait runs with attitude weighted over height.

    On a line of two feet (pace, bound) or in flight, every newton that holds the base up
    also rolls or pitches it; with the paper's weights (w_p z = 100 against w_theta = 200)
    the QP gives up height, the base sinks a few cm a cycle and falls within about 0.5 s.
    """
    gaits = {scenario.gait.name}
    if scenario.has_command:
        gaits = {s.gait for s in scenario.reference.steps}
    dynamic = sorted(g for g in gaits if g in DYNAMIC_GAITS)
    w_p, w_theta = scenario.mpc.w_p, scenario.mpc.w_theta
    if dynamic and w_p[2] < 2.0 * max(w_theta[0], w_theta[1]):
        logging.getLogger("drake_qmpc").warning(
            "gait %s with mpc.w_p z = %g below twice mpc.w_theta roll/pitch = %g: these "
            "gaits need height weighted over attitude (diagrams/gait_pace.yaml: w_p z 1000, "
            "w_pdot z 10, w_theta roll/pitch 20) or the base sinks and falls",
            ", ".join(dynamic), w_p[2], max(w_theta[0], w_theta[1]))


def MakeCommandMode(scenario: Scenario) -> CommandMode:
    """The command mode of a scenario: its timeline's limits and gaits, or (an offline
    reference, for a diagram driven from its ``command`` port) the defaults, standing at
    the reference's base height in the scenario's gait."""
    ref = scenario.reference
    if isinstance(ref, CommandTimelineParams):
        ref.validate()
        return CommandMode(limits=ref.limits, gaits=ref.gait_configs(),
                           switch_lead=ref.switch_lead,
                           default=np.array([0, 0, 0, ref.base_height, 0, 0.0]),
                           initial_gait=ref.initial_gait())
    timeline = CommandTimelineParams(base_height=getattr(ref, "base_height", 0.3))
    gaits = timeline.gait_configs()
    index = gait_index(scenario.gait.name)
    gaits[index] = dataclasses.replace(scenario.gait, start_time=0.0)
    return CommandMode(limits=timeline.limits, gaits=gaits, switch_lead=timeline.switch_lead,
                       default=np.array([0, 0, 0, timeline.base_height, 0, 0.0]),
                       initial_gait=index)


def MakeQuadrupedDiagram(scenario: Scenario, *, meshcat=None,
                         command_input: bool = False) -> QuadrupedDiagram:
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

    Returns:
        The diagram with loggers for every signal the metrics need.
    """
    scenario.validate()
    builder = DiagramBuilder()
    plant, scene_graph, _, model = AddQuadruped(
        builder, load_robot_spec(scenario.robot), scenario.plant, payload=scenario.payload,
        terrain=scenario.terrain)
    plant.set_name("plant")

    _warn_dynamic_gait_weights(scenario)
    command_mode = None
    if scenario.has_command or command_input:
        command_mode = MakeCommandMode(scenario)
    body_reference = None if scenario.has_command else scenario.make_reference()
    gait = Gait(scenario.gait if command_mode is None
                else command_mode.gaits[command_mode.initial_gait])
    mpc_cfg: MpcConfig = dataclasses.replace(scenario.mpc)
    if scenario.mpc_mass_from_plant:
        # The controller does not know about the payload.
        mpc_cfg.mass = model.mass
    mpc_cfg.inertia = model.mpc_inertia(mpc_cfg.inertia_source, mpc_cfg.inertia)
    mpc_cfg.com_B = list(model.com_B) if mpc_cfg.com == "model" else [0.0, 0.0, 0.0]

    estimator = builder.AddNamedSystem("estimator", ESTIMATOR_FACTORIES[
        scenario.estimator.kind](model, scenario, plant))
    reference = builder.AddNamedSystem("reference", ReferenceGenerator(
        model, body_reference, gait, horizon=mpc_cfg.horizon, dt=mpc_cfg.dt,
        period=scenario.reference_period, foothold=scenario.foothold, command=command_mode))
    mpc = builder.AddNamedSystem("mpc", CentroidalMpc(
        mpc_cfg, period=scenario.mpc_period, failure_windows=scenario.faults.qp_failure,
        layout=model.state_layout))
    torque = builder.AddNamedSystem("torque", TorqueController(model, scenario.torque))
    monitor = builder.AddNamedSystem("monitor", FallMonitor(plant, model))
    foot_forces = builder.AddNamedSystem("foot_forces", FootForces(plant, model))

    c = builder.Connect
    # The robot's own joint order meets the canonical one (legs FL, FR, RL, RR) in two
    # places only: the true state read from the plant, and the torques written to it.
    if model.plant_order_is_canonical:
        true_state = plant.get_state_output_port()
        actuation = plant.get_actuation_input_port()
    else:
        to_state = builder.AddNamedSystem("plant_state", MatrixGain(model.plant_to_state()))
        c(plant.get_state_output_port(), to_state.get_input_port())
        true_state = to_state.get_output_port()
        to_actuation = builder.AddNamedSystem(
            "to_actuation", MatrixGain(model.torques_to_actuation()))
        c(to_actuation.get_output_port(), plant.get_actuation_input_port())
        actuation = to_actuation.get_input_port()
    step = scenario.plant.multibody.time_step
    n_act = delay_steps(scenario.latency.actuation, step)
    applied = torque.GetOutputPort("joint_torques")
    if n_act:
        # The motors apply the torques commanded latency.actuation ago (zero before: as
        # the torque controller's own output before its first update).
        delay = builder.AddNamedSystem("actuation_delay", DiscreteTimeDelay(
            step, n_act, applied.size()))
        c(applied, delay.get_input_port())
        applied = delay.get_output_port()
    c(applied, actuation)
    sensing_delays = []
    n_sense = delay_steps(scenario.latency.sensing, step)
    sensed_state = true_state
    needs = sensor_inputs_of(estimator)
    inputs = [estimator.get_input_port(i).get_name()
              for i in range(estimator.num_input_ports())]
    if "plant_state" in inputs and n_sense:
        delay = builder.AddNamedSystem("sensing_delay", DiscreteTimeDelay(
            step, n_sense, true_state.size()))
        c(true_state, delay.get_input_port())
        sensed_state = delay.get_output_port()
        sensing_delays.append(delay)
    sensors = None
    if needs:
        sensors = builder.AddNamedSystem("sensors", Sensors(
            plant, model, scenario.sensors, scenario.latency, step, outputs=needs))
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
                              f"({', '.join((*SENSOR_PORTS, 'plant_state', 'leg_reference'))})")
    pushes = None
    if scenario.pushes:  # the plant evaluates this input every step: only wire it if used
        pushes = builder.AddNamedSystem("pushes", PushApplier(
            scenario.pushes, plant.GetBodyByName(model.base_body).index()))
        c(pushes.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    estimate = estimator.GetOutputPort("estimated_state")
    if scenario.faults.nan_state:
        injector = builder.AddNamedSystem("state_faults", StateFaultInjector(
            estimate.size(), scenario.faults.nan_state))
        c(estimate, injector.get_input_port())
        estimate = injector.get_output_port()
    if scenario.has_command and not command_input:
        source = builder.AddNamedSystem("command_timeline",
                                        CommandTimelineSource(scenario.reference))
        c(source.GetOutputPort("command"), reference.GetInputPort("command"))
        c(source.GetOutputPort("gait"), reference.GetInputPort("gait"))
    else:
        builder.ExportInput(reference.GetInputPort("command"), "command")
        builder.ExportInput(reference.GetInputPort("gait"), "gait")
    c(estimate, reference.GetInputPort("estimated_state"))
    c(estimator.GetOutputPort("foot_positions"), reference.GetInputPort("foot_positions"))
    c(estimate, mpc.GetInputPort("estimated_state"))
    c(reference.GetOutputPort("mpc_command"), mpc.GetInputPort("mpc_command"))
    c(estimate, torque.GetInputPort("estimated_state"))
    c(reference.GetOutputPort("leg_reference"), torque.GetInputPort("leg_reference"))
    c(mpc.GetOutputPort("contact_forces"), torque.GetInputPort("contact_forces"))
    c(plant.get_state_output_port(), monitor.GetInputPort("plant_state"))
    c(scene_graph.get_query_output_port(), monitor.GetInputPort("geometry_query"))
    c(plant.get_contact_results_output_port(), foot_forces.GetInputPort("contact_results"))

    systems = {"plant_state": true_state, "estimator": estimator, "reference": reference,
               "mpc": mpc, "torque": torque, "monitor": monitor, "pushes": pushes,
               "foot_forces": foot_forces}
    loggers = {}
    for name, (sys_name, port, period) in _LOGS.items():
        system = systems[sys_name]
        if system is None or (port is not None and not system.HasOutputPort(port)):
            continue
        out = system if port is None else system.GetOutputPort(port)
        logger = LogVectorOutput(out, builder, publish_period=period or scenario.mpc_period)
        logger.set_name(f"log_{name}")
        loggers[name] = logger

    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        params = MeshcatVisualizerParams()
        params.publish_period = 1.0 / 30.0
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)

    diagram = builder.Build()
    diagram.set_name(f"quadruped_{scenario.name}")
    return QuadrupedDiagram(diagram=diagram, plant=plant, scene_graph=scene_graph,
                            estimator=estimator, reference=reference, mpc=mpc, torque=torque,
                            monitor=monitor, loggers=loggers, scenario=scenario, model=model,
                            visualizer=visualizer,
                            duration=scenario.sim_duration(body_reference),
                            sensors=sensors, sensing_delays=sensing_delays)


@dataclass
class SimulationResult:
    """What a simulation produced (read from its Context at the end)."""

    logs: dict[str, dict[str, np.ndarray]]  # name -> {"t": (N,), "x": (N, n)}
    sim_time_s: float
    wall_time_s: float
    fell: bool
    fall_time_s: float | None
    mpc_solves: int
    mpc_fallbacks: int
    # The layout of each log, column names from the robot's joints (core.layout.log_layouts).
    log_layouts: dict = dataclasses.field(default_factory=dict)


def SetInitialState(qd: QuadrupedDiagram, context: Context) -> None:
    """Put the robot in ``context`` (the diagram's) standing level at rest."""
    SetStandingState(qd.plant, qd.plant.GetMyMutableContextFromRoot(context), qd.model)
    # The sensing delay lines hold the robot at rest, as if it had stood there before.
    for delay in qd.sensing_delays:
        ctx = delay.GetMyMutableContextFromRoot(context)
        value = np.asarray(delay.get_input_port().Eval(ctx), dtype=float)
        ctx.SetDiscreteState(np.tile(value, ctx.get_discrete_state_vector().size()
                                     // value.size))
    if qd.sensors is not None:
        qd.sensors.Prime(context, qd.diagram)


def ReadResult(qd: QuadrupedDiagram, context: Context, *, wall_time_s: float = 0.0
               ) -> SimulationResult:
    """The logs, counters and fall of a simulation, from its root ``context``."""
    logs = {}
    for name, logger in qd.loggers.items():
        log = logger.FindLog(context)
        logs[name] = {"t": np.array(log.sample_times()), "x": np.array(log.data()).T}
    n_solves, n_fallbacks = qd.mpc.GetCounters(context)
    fell, t_fall = qd.monitor.GetFall(qd.monitor.GetMyContextFromRoot(context))
    return SimulationResult(logs=logs, sim_time_s=context.get_time(), wall_time_s=wall_time_s,
                            fell=fell, fall_time_s=t_fall, mpc_solves=n_solves,
                            mpc_fallbacks=n_fallbacks,
                            log_layouts=log_layouts(qd.model.joint_names))


def PrepareSimulator(qd: QuadrupedDiagram, *, fall: FallCriteria | None = None,
                     progress=None, stop_on_fall: bool = True) -> Simulator:
    """A Simulator of ``qd`` in a fresh Context, at the standing state, its fall criteria
    and simulator options set, initialized (the visualizer recording): what
    :func:`SimulateQuadruped` advances (and ``qmpc bench``, several in turns)."""
    simulator = Simulator(qd.diagram)
    context = simulator.get_mutable_context()
    SetInitialState(qd, context)
    monitor_context = qd.monitor.GetMyMutableContextFromRoot(context)
    qd.monitor.SetCriteria(monitor_context, fall or FallCriteria(), stop_on_fall=stop_on_fall)
    if progress is not None:
        last = [-1.0]

        def report(root_context):
            t = root_context.get_time()
            if t - last[0] >= 0.1:
                last[0] = t
                progress(t)
            return EventStatus.Succeeded()

        simulator.set_monitor(report)
    ApplySimulatorConfig(qd.scenario.simulator, simulator)
    if qd.visualizer is not None:
        qd.visualizer.StartRecording(False)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        simulator.Initialize()
    return simulator


def SimulateQuadruped(qd: QuadrupedDiagram, *, duration: float | None = None,
                      fall: FallCriteria | None = None, progress=None,
                      stop_on_fall: bool = True) -> SimulationResult:
    """Simulate from the standing state, in a fresh Context, and collect the results.

    The diagram is a description: every simulation gets its own Context, so simulating
    one diagram twice gives the same results twice.

    Args:
        qd: the built diagram.
        duration: simulated time [s]; the scenario's by default.
        fall: fall criteria (the FallMonitor's defaults if None).
        progress: optional callable(t_sim) called about every 0.1 s of sim time.
        stop_on_fall: a fall ends the run early (``fell=True`` either way).
    """
    duration = qd.duration if duration is None else float(duration)
    if not duration > 0:
        raise ValueError(f"duration must be > 0, got {duration}")
    simulator = PrepareSimulator(qd, fall=fall, progress=progress, stop_on_fall=stop_on_fall)
    context = simulator.get_mutable_context()
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):  # small matrices: a multi-threaded BLAS only contends
        wall = time.perf_counter()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - wall
    if qd.visualizer is not None:
        qd.visualizer.StopRecording()
        qd.visualizer.PublishRecording()
    return ReadResult(qd, context, wall_time_s=wall)
