"""CommandReference: the motion generator of Fig. 2 following a velocity command.

A thin system over :class:`drake_qmpc.core.motion.MotionGenerator`: the body reference
comes from the ``command`` input (:mod:`drake_qmpc.core.command`) and the gait from the
``gait`` input (switched at phase-consistent instants,
:func:`drake_qmpc.core.gait_switch.switch_gait`), both integrated in its Context, with the
lift-off bookkeeping. Its ports are the reference contract's
(:mod:`drake_qmpc.systems.references`).
"""

from __future__ import annotations

import logging
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.body_reference import GridSampler
from drake_qmpc.core.command import (
    COMMAND_FILTER,
    CommandMode,
    advance_anchor,
    anchor_pose,
    clamp_command,
    horizon_reference,
    initial_filter,
    reference_row,
)
from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import GAIT_NAMES, Gait
from drake_qmpc.core.gait_switch import (
    SWITCH_STATE,
    initial_switch_state,
    make_transition,
    switch_gait,
    switch_index,
)
from drake_qmpc.core.layout import COMMAND
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.so3 import quat_wxyz_to_rotation
from drake_qmpc.systems.references import ReferencePorts

_LOG = logging.getLogger("drake_qmpc")
_C = GridSampler.COLUMNS


class CommandReference(ReferencePorts, LeafSystem):
    """Body references over the horizon from a velocity command, the requested gait's
    contact schedule, swing feet and joint references.

    .. pydrake_system::

        name: CommandReference
        input_ports:
        - estimated_state
        - foot_positions
        - command
        - gait
        output_ports:
        - mpc_command
        - leg_reference
        - body_reference

    ``command`` (6,) is a velocity command (:data:`~drake_qmpc.core.layout.COMMAND`, the
    mode's ``default`` when not connected), ``gait`` (1,) an index into
    :data:`~drake_qmpc.core.gait.GAIT_NAMES` (the mode's ``initial_gait`` when not
    connected). ``mpc_command`` is a :class:`~drake_qmpc.core.mpc_qp.MpcCommand`;
    ``leg_reference`` (52,) has the layout :data:`~drake_qmpc.core.layout.LEG_REFERENCE`;
    ``body_reference`` (12,) is [p_ref, rpy_ref, v_ref, w_ref] at the current time
    (:data:`~drake_qmpc.core.layout.BODY_STATE`).

    State: the swing legs' bookkeeping [was_stance (4), lift-off points (12)] (discrete,
    group 0), the command filter and anchor (9, group 1,
    :data:`~drake_qmpc.core.command.COMMAND_FILTER`), the gait switch (16, group 2,
    :data:`~drake_qmpc.core.gait_switch.SWITCH_STATE`) and whether a clamped command has been
    reported (1, group 3).

    Args:
        model: the robot. command: the command mode (limits, gaits, default command,
            first gait; the run starts in ``command.gaits[command.initial_gait]``).
        horizon: MPC steps K; dt: MPC step [s]; period: the update period [s].
        foothold: the Raibert heuristic's parameters.
    """

    def __init__(self, model: QuadrupedModel, command: CommandMode, *, horizon: int,
                 dt: float, period: float = 0.002, foothold: FootholdConfig | None = None):
        super().__init__()
        if command is None:
            raise ValueError("give a command mode")
        self._mode = command
        default = np.asarray(command.default)
        self.DeclareReferenceInputs(model, None, Gait(command.gaits[command.initial_gait]),
                                    horizon=horizon, dt=dt, period=period,
                                    foothold=foothold, command=default,
                                    initial_gait=command.initial_gait)
        self._filter = self.DeclareDiscreteState(COMMAND_FILTER.size)
        self._switch = self.DeclareDiscreteState(SWITCH_STATE.size)
        self._warned = self.DeclareDiscreteState(1)
        # Transitions by switch state: a cache of a pure function of the Context.
        self._transitions: dict[tuple, object] = {}
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        rows = horizon_reference(initial_filter(default, 0, 0, 0), default, dt,
                                 self._motion.horizon + 1, command.limits)
        empty = self._motion.mpc_command(0.0, np.zeros(3), np.zeros((4, 3)), rows=rows,
                                         gait=self._motion.gait)
        self.DeclareReferenceOutputs(empty, {self.all_sources_ticket()})

    @property
    def command_mode(self) -> CommandMode:
        """The command mode."""
        return self._mode

    def GetGait(self, context):
        """The gait (or gait transition) in force in ``context`` (this system's)."""
        key = tuple(context.get_discrete_state(self._switch).get_value().tolist())
        gait = self._transitions.get(key)
        if gait is None:
            if len(self._transitions) > 16:
                self._transitions.clear()
            gait = self._transitions[key] = make_transition(key, self._mode.gaits)
        return gait

    def _Target(self, context) -> tuple[np.ndarray, list[str]]:
        return clamp_command(self._cmd_port.Eval(context), self._mode.limits)

    def _Rows(self, context, steps: int) -> np.ndarray:
        target, _ = self._Target(context)
        return horizon_reference(context.get_discrete_state(self._filter).get_value(),
                                 target, self._motion.dt, steps, self._mode.limits)

    def _RowNow(self, context) -> np.ndarray:
        target, _ = self._Target(context)
        return reference_row(context.get_discrete_state(self._filter).get_value(), target,
                             self._motion.dt, self._mode.limits)

    def _Pose(self, context) -> tuple[float, float, float]:
        x = np.asarray(self._state_port.Eval(context))
        L = self._layout
        p = x[L.p]
        with np.errstate(all="ignore"):
            R = quat_wxyz_to_rotation(x[L.quat])
        yaw = math.atan2(R[1, 0], R[0, 0])
        if not (math.isfinite(p[0] + p[1]) and math.isfinite(yaw)):
            return math.nan, math.nan, math.nan
        return float(p[0]), float(p[1]), yaw

    def _RequestedGait(self, context, current: int) -> int:
        value = float(self._gait_port.Eval(context)[0])
        if not math.isfinite(value):
            return current
        index = round(value)
        return index if 0 <= index < len(GAIT_NAMES) else current

    # -- events and outputs ----------------------------------------------------------

    def _Initialize(self, context, discrete_state):
        t = context.get_time()
        feet = self._feet_port.Eval(context)
        mode = self._mode
        index = self._RequestedGait(context, mode.initial_gait)
        switch = initial_switch_state(index, t, mode.switch_lead)
        discrete_state.get_mutable_vector(self._switch).SetFromVector(switch)
        x, y, yaw = self._Pose(context)
        target, _ = self._Target(context)
        start = np.asarray(mode.default, dtype=float).copy()
        start[COMMAND.height] = target[COMMAND.height]
        discrete_state.get_mutable_vector(self._filter).SetFromVector(
            initial_filter(start, 0.0 if math.isnan(x) else x, 0.0 if math.isnan(y) else y,
                           0.0 if math.isnan(yaw) else yaw))
        gait = make_transition(switch, mode.gaits)
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            self._motion.initial_liftoff(t, feet, gait))

    def _Update(self, context, discrete_state):
        t = context.get_time()
        feet = self._feet_port.Eval(context)
        book = context.get_discrete_state(self._book).get_value()
        mode = self._mode
        gait = self.GetGait(context)
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            self._motion.update_liftoff(book, t, feet, gait))
        switch = context.get_discrete_state(self._switch).get_value()
        current = switch_index(switch)
        requested = self._RequestedGait(context, current)
        if requested != current:
            discrete_state.get_mutable_vector(self._switch).SetFromVector(
                switch_gait(switch, t, requested, mode.gaits, mode.switch_lead))
        target, clamped = self._Target(context)
        if clamped and context.get_discrete_state(self._warned).get_value()[0] == 0.0:
            _LOG.warning("command: %s beyond the robot's limits at t = %.2f s, clamped to "
                         "%s", ", ".join(clamped), t,
                         ", ".join(f"{COMMAND.columns[i]}={target[i]:.3g}"
                                   for i in range(COMMAND.size)
                                   if COMMAND.columns[i] in clamped))
            discrete_state.get_mutable_vector(self._warned).SetFromVector([1.0])
        x, y, yaw = self._Pose(context)
        state = context.get_discrete_state(self._filter).get_value()
        if math.isnan(x):
            x, y, yaw = anchor_pose(state)
        discrete_state.get_mutable_vector(self._filter).SetFromVector(
            advance_anchor(state, target, self._period, mode.limits, x, y, yaw))

    def _CalcBodyReference(self, context, output: BasicVector):
        row = self._RowNow(context)
        output.SetFromVector(np.concatenate([row[_C["p_WC"]], row[_C["rpy"]],
                                             row[_C["v_WC"]], row[_C["w_WB_W"]]]))

    def _CalcCommand(self, context, output: AbstractValue):
        x, feet = self._ReadInputs(context)
        output.set_value(self._motion.mpc_command(
            context.get_time(), x[self._v], feet,
            rows=self._Rows(context, self._motion.horizon + 1), gait=self.GetGait(context)))

    def _CalcLegReference(self, context, output: BasicVector):
        x, feet = self._ReadInputs(context)
        book = context.get_discrete_state(self._book).get_value()
        output.SetFromVector(self._motion.leg_reference(
            context.get_time(), x, feet, book, row=self._RowNow(context),
            gait=self.GetGait(context)))
