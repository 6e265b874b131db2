"""The control steps of the quadruped diagram: the reference, the MPC and the torque
controller, the torques to the motors, and the reference's command source.

The reference is an :class:`~drake_qmpc.systems.offline_reference.OfflineReference` or, in
a command mode (a command timeline, or a diagram driven from its ``command`` and ``gait``
inputs), a :class:`~drake_qmpc.systems.command_reference.CommandReference`
(:func:`MakeCommandMode`).
"""

from __future__ import annotations

import dataclasses
import logging
from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import DiscreteTimeDelay

from drake_qmpc.core.body_reference import BodyReference
from drake_qmpc.core.command import CommandMode, CommandTimelineParams
from drake_qmpc.core.gait import GAIT_TABLE, Gait, GaitConfig, gait_index
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.push_recovery import stepping_period
from drake_qmpc.core.sensors import delay_steps
from drake_qmpc.scenario import Scenario
from drake_qmpc.systems.command import CommandTimelineSource
from drake_qmpc.systems.command_reference import CommandReference
from drake_qmpc.systems.disturbances import MotorFaults
from drake_qmpc.systems.modes import ModeManager
from drake_qmpc.systems.mpc import CentroidalMpc
from drake_qmpc.systems.offline_reference import OfflineReference
from drake_qmpc.systems.torque import TorqueController

#: Gaits with two-foot support lines or flight phases (see warn_dynamic_gait_weights).
DYNAMIC_GAITS = ("flying_trot", "pace", "bound", "pronk", "gallop")


def warn_dynamic_gait_weights(scenario: Scenario) -> None:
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
    """The command mode of a scenario: its ``command_limits``, and its timeline's gaits and
    base height, or (an offline reference, for a diagram driven from its ``command`` port)
    standing at the reference's base height in the scenario's gait.

    The gait table's swing heights are the paper's robot's; a robot's own (the scenario's
    ``gait.swing_height``, its trot's) scales every gait's that a timeline's ``gaits``
    does not give.
    """
    ref = scenario.reference
    if isinstance(ref, CommandTimelineParams):
        ref.validate()
        given = {g.name for g in ref.gaits}
        gaits = [g if g.name in given else _scaled_swing(g, scenario.gait)
                 for g in ref.gait_configs()]
        return CommandMode(limits=scenario.command_limits, gaits=gaits,
                           switch_lead=ref.switch_lead,
                           default=np.array([0, 0, 0, ref.base_height, 0, 0.0]),
                           initial_gait=ref.initial_gait())
    timeline = CommandTimelineParams()
    gaits = [_scaled_swing(g, scenario.gait) for g in timeline.gait_configs()]
    index = gait_index(scenario.gait.name)
    gaits[index] = dataclasses.replace(scenario.gait, start_time=0.0)
    return CommandMode(limits=scenario.command_limits, gaits=gaits,
                       switch_lead=timeline.switch_lead,
                       default=np.array([0, 0, 0, ref.base_height, 0, 0.0]),
                       initial_gait=index)


def WithSteppingGait(mode: CommandMode, scenario: Scenario, model: QuadrupedModel
                     ) -> CommandMode:
    """``mode`` with the push recovery's stepping gait at the robot's stepping period
    (:func:`~drake_qmpc.core.push_recovery.stepping_period`), unless the timeline gives
    that gait or the recovery is off."""
    cfg = scenario.push_recovery
    ref = scenario.reference
    given = {g.name for g in ref.gaits} if isinstance(ref, CommandTimelineParams) else set()
    period = stepping_period(cfg, model.nominal_base_height)
    if not cfg.enabled or cfg.gait in given or period is None:
        return mode
    gaits = [dataclasses.replace(g, period=period) if g.name == cfg.gait else g
             for g in mode.gaits]
    return dataclasses.replace(mode, gaits=gaits)


def _scaled_swing(gait: GaitConfig, robot_gait: GaitConfig) -> GaitConfig:
    """``gait`` with its swing height scaled by the robot's trot swing height
    (``robot_gait.swing_height``) over the table's trot's (unchanged when it gives none)."""
    robot = robot_gait.swing_height
    table = GAIT_TABLE[gait.name].swing_height if gait.swing_height is None else gait.swing_height
    if not robot:
        return gait
    return dataclasses.replace(
        gait, swing_height=table * (robot / GAIT_TABLE["trot"].swing_height))


def MakeMpcConfig(scenario: Scenario, model: QuadrupedModel) -> MpcConfig:
    """The MPC's config: the scenario's ``mpc``, with the robot's mass (unless
    ``mpc_mass_from_plant`` is off: the controller does not know about the payload),
    inertia and centre of mass as its ``inertia_source`` and ``com`` ask."""
    mpc_cfg: MpcConfig = dataclasses.replace(scenario.mpc)
    if scenario.mpc_mass_from_plant:
        # The controller does not know about the payload.
        mpc_cfg.mass = model.mass
    mpc_cfg.inertia = model.mpc_inertia(mpc_cfg.inertia_source, mpc_cfg.inertia)
    mpc_cfg.com_B = list(model.com_B) if mpc_cfg.com == "model" else [0.0, 0.0, 0.0]
    return mpc_cfg


class Control(NamedTuple):
    """The controllers :func:`AddControl` added."""

    reference: OfflineReference | CommandReference
    mpc: CentroidalMpc
    torque: TorqueController
    modes: ModeManager


def AddControl(builder: DiagramBuilder, scenario: Scenario, model: QuadrupedModel, *,
               body_reference: BodyReference | None, command_mode: CommandMode | None
               ) -> Control:
    """The reference (``reference``: the offline one, or with a command mode the
    command-driven one), the MPC (``mpc``), the torque controller (``torque``) and the mode
    manager (``modes``), wired to each other by :func:`ConnectControl`."""
    mpc_cfg = MakeMpcConfig(scenario, model)
    if command_mode is None:
        generator = OfflineReference(
            model, body_reference, Gait(scenario.gait), horizon=mpc_cfg.horizon,
            dt=mpc_cfg.dt, period=scenario.reference_period, foothold=scenario.foothold)
    else:
        generator = CommandReference(
            model, command_mode, horizon=mpc_cfg.horizon, dt=mpc_cfg.dt,
            period=scenario.reference_period, foothold=scenario.foothold)
    reference = builder.AddNamedSystem("reference", generator)
    mpc = builder.AddNamedSystem("mpc", CentroidalMpc(
        mpc_cfg, period=scenario.mpc_period, failure_windows=scenario.faults.qp_failure,
        layout=model.state_layout))
    torque = builder.AddNamedSystem("torque", TorqueController(
        model, scenario.torque, modes=scenario.modes))
    modes = builder.AddNamedSystem("modes", ModeManager(
        scenario.modes, model.state_layout, torque.effort_limits,
        period=2 * scenario.torque.period,  # 250 Hz: an e-stop damps within 3 control ticks
        e_stop_windows=scenario.faults.e_stop))
    return Control(reference, mpc, torque, modes)


def AddActuation(builder: DiagramBuilder, latency, step: float, torque: TorqueController,
                 actuation, faults=None) -> object:
    """The torque controller's torques to the motors (``actuation``), through a delay
    line of ``latency.actuation`` (``actuation_delay``) if it is not 0, and the motors'
    faults (``motor_faults``: weak or cut motors, ``faults``) if any. Returns the torques
    the motors apply (an output port)."""
    applied = torque.GetOutputPort("joint_torques")
    if faults is not None and faults.motors_faulty:
        motors = builder.AddNamedSystem("motor_faults", MotorFaults(
            torque.effort_limits, faults.motor_strength, faults.motor_cuts))
        builder.Connect(applied, motors.get_input_port())
        applied = motors.get_output_port()
    n_act = delay_steps(latency.actuation, step)
    if n_act:
        # The motors apply the torques commanded latency.actuation ago (zero before: as
        # the torque controller's own output before its first update).
        delay = builder.AddNamedSystem("actuation_delay", DiscreteTimeDelay(
            step, n_act, applied.size()))
        builder.Connect(applied, delay.get_input_port())
        applied = delay.get_output_port()
    builder.Connect(applied, actuation)
    return applied


def AddCommandSource(builder: DiagramBuilder, timeline: CommandTimelineParams | None,
                     reference: LeafSystem, *, recovery: LeafSystem | None = None) -> None:
    """The reference's ``command`` and ``gait`` inputs: driven by the ``timeline``
    (``command_timeline``), or (None) exported as the diagram's ``command`` and ``gait``
    input ports; the gait through the push ``recovery`` (its ``gait_in`` and ``gait``)
    when given."""
    gait_in = reference.GetInputPort("gait")
    if recovery is not None:
        builder.Connect(recovery.GetOutputPort("gait"), gait_in)
        gait_in = recovery.GetInputPort("gait_in")
    if timeline is not None:
        source = builder.AddNamedSystem("command_timeline", CommandTimelineSource(timeline))
        builder.Connect(source.GetOutputPort("command"), reference.GetInputPort("command"))
        builder.Connect(source.GetOutputPort("gait"), gait_in)
    else:
        builder.ExportInput(reference.GetInputPort("command"), "command")
        builder.ExportInput(gait_in, "gait")


def ConnectControl(builder: DiagramBuilder, estimate, estimator: LeafSystem,
                   control: Control) -> None:
    """The estimate (``estimate``, an output port) and the feet's contact points into the
    reference, the MPC and the torque controller, and those into each other."""
    c = builder.Connect
    reference, mpc, torque, modes = control
    c(estimate, reference.GetInputPort("estimated_state"))
    c(estimator.GetOutputPort("foot_positions"), reference.GetInputPort("foot_positions"))
    c(estimate, mpc.GetInputPort("estimated_state"))
    c(reference.GetOutputPort("mpc_command"), mpc.GetInputPort("mpc_command"))
    c(estimate, torque.GetInputPort("estimated_state"))
    c(reference.GetOutputPort("leg_reference"), torque.GetInputPort("leg_reference"))
    c(mpc.GetOutputPort("contact_forces"), torque.GetInputPort("contact_forces"))
    c(estimate, modes.GetInputPort("estimated_state"))
    c(torque.GetOutputPort("joint_torques"), modes.GetInputPort("joint_torques"))
    c(modes.GetOutputPort("mode"), torque.GetInputPort("mode"))
    # Unconnected: no e-stop, no request (a caller may drive them).
    builder.ExportInput(modes.GetInputPort("e_stop"), "e_stop")
    builder.ExportInput(modes.GetInputPort("mode_request"), "mode_request")
