"""Simulating the closed loop of :mod:`drake_qmpc.diagram`: the initial state, the
simulator, the run, and what it produced (read from its Context).

The diagram is a description: every simulation gets its own Context, so simulating one
diagram twice gives the same results twice.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Context, EventStatus
from threadpoolctl import threadpool_limits

from drake_qmpc.core.fall import FallCriteria
from drake_qmpc.core.layout import log_layouts
from drake_qmpc.core.modes import lying_start
from drake_qmpc.diagram import QuadrupedDiagram
from drake_qmpc.robots.loading import SetStandingState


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
    # Why it fell (FallMonitor.GetFallReason: reason, value, joint_at_limit, text), or None.
    fall_reason: dict | None = None


def SetInitialState(qd: QuadrupedDiagram, context: Context) -> None:
    """Put the robot in ``context`` (the diagram's) standing level at rest, or lying (its
    legs folded, :func:`~drake_qmpc.core.modes.lying_start`) if its modes start in
    ``lie_down`` or ``stand_up``."""
    modes = qd.scenario.modes
    q_legs = height = None
    if modes.initial in ("lie_down", "stand_up"):
        q_legs, height = lying_start(qd.model.q_nominal, qd.model.geometry, modes.lying_depth)
    SetStandingState(qd.plant, qd.plant.GetMyMutableContextFromRoot(context), qd.model,
                     base_height=height, q_legs=q_legs)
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
    monitor_context = qd.monitor.GetMyContextFromRoot(context)
    fell, t_fall = qd.monitor.GetFall(monitor_context)
    return SimulationResult(logs=logs, sim_time_s=context.get_time(), wall_time_s=wall_time_s,
                            fell=fell, fall_time_s=t_fall, mpc_solves=n_solves,
                            mpc_fallbacks=n_fallbacks,
                            log_layouts=log_layouts(qd.model.joint_names),
                            fall_reason=qd.monitor.GetFallReason(monitor_context))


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
    with threadpool_limits(limits=1):  # small matrices: a multi-threaded BLAS only contends
        wall = time.perf_counter()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - wall
    if qd.visualizer is not None:
        qd.visualizer.StopRecording()
        qd.visualizer.PublishRecording()
    return ReadResult(qd, context, wall_time_s=wall)
