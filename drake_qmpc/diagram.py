"""The closed loop of the paper's Fig. 2 as one Drake Diagram, and a runner for it.

    plant --state--> StateEstimator --> ReferenceGenerator --> CentroidalMpc
      ^                     |                  |                     |
      |                     +------------------+---------------------+
      +---- joint torques -- TorqueController <-- leg_reference, contact_forces
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import (
    Diagram,
    DiagramBuilder,
    EventStatus,
    LeafSystem,
)
from pydrake.systems.primitives import LogVectorOutput, MatrixGain, VectorLogSink

from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.mpc_qp import MpcConfig
from drake_qmpc.disturbances import PushApplier, StateFaultInjector
from drake_qmpc.robot import (
    BASE_BODY_NAME,
    NOMINAL_BASE_HEIGHT,
    AddQuadruped,
    SetStandingState,
    actuator_input_indices,
)
from drake_qmpc.scenario import Scenario
from drake_qmpc.systems.estimator import StateEstimator
from drake_qmpc.systems.mpc import CentroidalMpc
from drake_qmpc.systems.reference import ReferenceGenerator
from drake_qmpc.systems.torque import TorqueController


class BodyContactMonitor(LeafSystem):
    """Flags contact between the robot's body (not its feet) and the ground.

    A geometry query of the current poses (SceneGraph's point-pair penetrations): no
    contact solve, and it reads the poses, not the plant's contact results (those are not
    sampled at each step; see ``robot.AddQuadruped``).

    .. pydrake_system::

        name: BodyContactMonitor
        input_ports:
        - geometry_query
        output_ports:
        - body_contact
    """

    def __init__(self, plant: MultibodyPlant):
        super().__init__()
        from pydrake.common.value import AbstractValue
        from pydrake.geometry import QueryObject

        self._body_geometries = set(plant.GetCollisionGeometriesForBody(
            plant.GetBodyByName(BASE_BODY_NAME)))
        self._port = self.DeclareAbstractInputPort("geometry_query",
                                                   AbstractValue.Make(QueryObject()))
        self.DeclareVectorOutputPort("body_contact", 1, self._Calc)

    def _Calc(self, context, output):
        body = self._body_geometries
        touching = any(pair.id_A in body or pair.id_B in body
                       for pair in self._port.Eval(context).ComputePointPairPenetration())
        output.SetAtIndex(0, float(touching))


@dataclass
class QuadrupedDiagram:
    """The built diagram and handles to its parts and logs."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: object
    estimator: StateEstimator
    reference: ReferenceGenerator
    mpc: CentroidalMpc
    torque: TorqueController
    loggers: dict[str, VectorLogSink]
    scenario: Scenario
    visualizer: object = None
    duration: float = 0.0


#: Logged signals: name -> (system attribute, output port, period [s]). A logger samples
#: at the end of a step, before that time's updates: the MPC's entries logged at t are
#: from the solve at t - mpc_period, the plan in force over [t - mpc_period, t).
_LOGS = {
    "plant_state": ("plant", "state", 0.01),
    "body_state": ("estimator", "body_state", 0.01),
    "body_reference": ("reference", "body_reference", 0.01),
    "contact_forces": ("mpc", "contact_forces", None),  # every MPC update
    "solve_info": ("mpc", "solve_info", None),
    "joint_torques": ("torque", "joint_torques", 0.01),
    "torque_info": ("torque", "torque_info", 0.01),
    "leg_reference": ("reference", "leg_reference", 0.01),
    "body_contact": ("monitor", "body_contact", 0.01),
    "push_wrench": ("pushes", "wrench", 0.01),
}


def MakeQuadrupedDiagram(scenario: Scenario, *, meshcat=None) -> QuadrupedDiagram:
    """Wire plant + SceneGraph + estimator, reference, MPC and torque systems.

    Args:
        scenario: the experiment (validated here).
        meshcat: a ``pydrake.geometry.Meshcat`` to draw into (and record), or None.

    Returns:
        The diagram with loggers for every signal the metrics need.
    """
    scenario.validate()
    builder = DiagramBuilder()
    plant, scene_graph, _ = AddQuadruped(builder, scenario.plant, payload=scenario.payload,
                                         terrain=scenario.terrain)
    plant.set_name("plant")

    body_reference = scenario.make_reference()
    gait = Gait(GaitConfig(**dataclasses.asdict(scenario.gait)))
    mpc_cfg: MpcConfig = dataclasses.replace(scenario.mpc)
    if scenario.mpc_mass_from_plant:
        # The controller does not know about the payload.
        mpc_cfg.mass = float(plant.CalcTotalMass(plant.CreateDefaultContext())) - \
            scenario.payload.mass

    estimator = builder.AddNamedSystem(
        "estimator", StateEstimator(scenario.estimator, scenario.sensor_noise))
    reference = builder.AddNamedSystem("reference", ReferenceGenerator(
        body_reference, gait, horizon=mpc_cfg.horizon, dt=mpc_cfg.dt,
        period=scenario.reference_period,
        foothold=FootholdConfig(**dataclasses.asdict(scenario.foothold))))
    mpc = builder.AddNamedSystem("mpc", CentroidalMpc(
        mpc_cfg, period=scenario.mpc_period, failure_windows=scenario.faults.qp_failure))
    torque = builder.AddNamedSystem("torque", TorqueController(scenario.torque))
    monitor = builder.AddNamedSystem("monitor", BodyContactMonitor(plant))

    # Leg-order torques -> the plant's actuation vector.
    idx = actuator_input_indices(plant)
    P = np.zeros((plant.num_actuators(), 12))
    P[idx, np.arange(12)] = 1.0
    to_actuation = builder.AddNamedSystem("to_actuation", MatrixGain(P))

    c = builder.Connect
    c(plant.get_state_output_port(), estimator.GetInputPort("plant_state"))
    pushes = None
    if scenario.pushes:  # the plant evaluates this input every step: only wire it if used
        pushes = builder.AddNamedSystem("pushes", PushApplier(
            scenario.pushes, plant.GetBodyByName(BASE_BODY_NAME).index()))
        c(pushes.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    estimate = estimator.GetOutputPort("estimated_state")
    if scenario.faults.nan_state:
        injector = builder.AddNamedSystem("state_faults", StateFaultInjector(
            estimate.size(), scenario.faults.nan_state))
        c(estimate, injector.get_input_port())
        estimate = injector.get_output_port()
    c(estimate, reference.GetInputPort("estimated_state"))
    c(estimator.GetOutputPort("foot_positions"), reference.GetInputPort("foot_positions"))
    c(estimate, mpc.GetInputPort("estimated_state"))
    c(reference.GetOutputPort("mpc_command"), mpc.GetInputPort("mpc_command"))
    c(estimate, torque.GetInputPort("estimated_state"))
    c(reference.GetOutputPort("leg_reference"), torque.GetInputPort("leg_reference"))
    c(mpc.GetOutputPort("contact_forces"), torque.GetInputPort("contact_forces"))
    c(torque.GetOutputPort("joint_torques"), to_actuation.get_input_port())
    c(to_actuation.get_output_port(), plant.get_actuation_input_port())
    c(scene_graph.get_query_output_port(), monitor.GetInputPort("geometry_query"))

    systems = {"plant": plant, "estimator": estimator, "reference": reference, "mpc": mpc,
               "torque": torque, "monitor": monitor, "pushes": pushes}
    loggers = {}
    for name, (sys_name, port, period) in _LOGS.items():
        system = systems[sys_name]
        if system is None:
            continue
        out = system.get_state_output_port() if port == "state" and sys_name == "plant" \
            else system.GetOutputPort(port)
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
                            loggers=loggers, scenario=scenario, visualizer=visualizer,
                            duration=scenario.sim_duration(body_reference))


@dataclass
class FallCriteria:
    """When a run counts as a fall and stops early."""

    # Base height below this fraction of the nominal height [-].
    min_height_frac: float = 0.6
    # Tilt (angle between body z and world z) above this [rad].
    max_tilt: float = 1.0


@dataclass
class SimulationResult:
    """What a simulation produced."""

    logs: dict[str, dict[str, np.ndarray]]  # name -> {"t": (N,), "x": (N, n)}
    sim_time_s: float
    wall_time_s: float
    fell: bool
    fall_time_s: float | None
    mpc_solves: int
    mpc_fallbacks: int
    extra: dict = field(default_factory=dict)


def SimulateQuadruped(qd: QuadrupedDiagram, *, duration: float | None = None,
                      fall: FallCriteria | None = None, progress=None,
                      stop_on_fall: bool = True) -> SimulationResult:
    """Simulate from the standing state and collect the logs.

    Args:
        qd: the built diagram.
        duration: simulated time [s]; the scenario's by default.
        fall: fall criteria; a fall ends the run early (``fell=True``).
        progress: optional callable(t_sim) called about every 0.1 s of sim time.
    """
    fall = fall or FallCriteria()
    duration = qd.duration if duration is None else float(duration)
    if not duration > 0:
        raise ValueError(f"duration must be > 0, got {duration}")
    simulator = Simulator(qd.diagram)
    context = simulator.get_mutable_context()
    plant_context = qd.plant.GetMyMutableContextFromRoot(context)
    SetStandingState(qd.plant, plant_context)
    state = {"fell": False, "t_fall": None, "last_progress": -1.0, "last_check": -1.0}
    min_z = fall.min_height_frac * NOMINAL_BASE_HEIGHT
    monitor_sys = qd.diagram.GetSubsystemByName("monitor")

    check_period = 0.01  # [s] of sim time between fall checks (a fall takes far longer)
    monitor_context = monitor_sys.GetMyContextFromRoot(context)
    body_port = monitor_sys.GetOutputPort("body_contact")

    def monitor(root_context):
        t = root_context.get_time()
        if t - state["last_check"] < check_period and t < duration:
            return EventStatus.Succeeded()
        state["last_check"] = t
        if progress is not None and t - state["last_progress"] >= 0.1:
            state["last_progress"] = t
            progress(t)
        qw, qx, qy, qz, _, _, z = qd.plant.GetPositions(plant_context)[:7]
        # Angle between body z and world z: R[2, 2] = 1 - 2 (x^2 + y^2) of the unit quaternion.
        n2 = qw * qw + qx * qx + qy * qy + qz * qz
        tilt = np.arccos(np.clip(1.0 - 2.0 * (qx * qx + qy * qy) / n2, -1.0, 1.0))
        body = body_port.Eval(monitor_context)[0] > 0.5
        if z < min_z or tilt > fall.max_tilt or body or not np.isfinite(z):
            state["fell"] = True
            state["t_fall"] = t
            if stop_on_fall:
                return EventStatus.ReachedTermination(qd.diagram, "fell")
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    simulator.set_target_realtime_rate(0.0)
    if qd.visualizer is not None:
        qd.visualizer.StartRecording(False)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):  # see drake_qmpc/__init__.py
        simulator.Initialize()
        wall = time.perf_counter()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - wall
    if qd.visualizer is not None:
        qd.visualizer.StopRecording()
        qd.visualizer.PublishRecording()
    logs = {}
    for name, logger in qd.loggers.items():
        log = logger.FindLog(context)
        logs[name] = {"t": np.array(log.sample_times()), "x": np.array(log.data()).T}
    solver = qd.mpc.solver
    return SimulationResult(logs=logs, sim_time_s=context.get_time(), wall_time_s=wall,
                            fell=state["fell"], fall_time_s=state["t_fall"],
                            mpc_solves=solver.n_solves, mpc_fallbacks=solver.n_fallbacks)
