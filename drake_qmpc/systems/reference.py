"""ReferenceGenerator: the motion generator of Fig. 2 as a Drake LeafSystem.

A thin system over :class:`drake_qmpc.core.motion.MotionGenerator`: the MPC's command
over the horizon, the legs' references, and the lift-off bookkeeping in its Context.
With a :class:`~drake_qmpc.core.command.CommandMode` the body reference comes from the
``command`` input (:mod:`drake_qmpc.core.command`) and the gait from the ``gait`` input
(switched at phase-consistent instants, :func:`drake_qmpc.core.gait_switch.switch_gait`), both
integrated in its Context; without one, from the offline reference and the fixed gait (the
two inputs are then ignored).
"""

from __future__ import annotations

import logging
import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.body_reference import BodyReference, GridSampler
from drake_qmpc.core.command import (
    FILTER_SIZE,
    CommandMode,
    advance_anchor,
    clamp_command,
    horizon_reference,
    initial_filter,
    reference_row,
)
from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import GAIT_NAMES, Gait
from drake_qmpc.core.gait_switch import (
    SWITCH_STATE_SIZE,
    initial_switch_state,
    make_transition,
    switch_gait,
)
from drake_qmpc.core.layout import BODY_STATE, COMMAND, FOOT_POSITIONS, LEG_REFERENCE
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.motion import MotionGenerator
from drake_qmpc.core.so3 import quat_wxyz_to_rotation

_LOG = logging.getLogger("drake_qmpc")
_C = GridSampler.COLUMNS


class ReferenceGenerator(LeafSystem):
    """Body references over the horizon, contact schedule, swing feet and joint references.

    .. pydrake_system::

        name: ReferenceGenerator
        input_ports:
        - estimated_state
        - foot_positions
        - command
        - gait
        output_ports:
        - mpc_command
        - leg_reference
        - body_reference

    ``mpc_command`` is a :class:`~drake_qmpc.core.mpc_qp.MpcCommand`; ``leg_reference``
    (52,) has the layout :data:`~drake_qmpc.core.layout.LEG_REFERENCE`; ``body_reference``
    (12,) is [p_ref, rpy_ref, v_ref, w_ref] at the current time
    (:data:`~drake_qmpc.core.layout.BODY_STATE`). ``command`` (6,) is a velocity command
    (:data:`~drake_qmpc.core.layout.COMMAND`), ``gait`` (1,) an index into
    :data:`~drake_qmpc.core.gait.GAIT_NAMES`; both are read only in command mode.

    State: the swing legs' bookkeeping [was_stance (4), lift-off points (12)] (discrete,
    group 0); in command mode also the command filter and anchor (9, group 1), the gait
    switch (16, group 2) and whether a clamped command has been reported (1, group 3).
    """

    def __init__(self, model: QuadrupedModel, body_reference: BodyReference | None,
                 gait: Gait, *, horizon: int, dt: float, period: float = 0.002,
                 foothold: FootholdConfig | None = None, command: CommandMode | None = None):
        super().__init__()
        if body_reference is None and command is None:
            raise ValueError("give a body reference or a command mode")
        layout = model.state_layout
        self._motion = MotionGenerator(body_reference, gait, horizon=horizon, dt=dt,
                                       period=period, geometry=model.geometry,
                                       foothold=foothold, layout=layout)
        self._layout = layout
        self._mode = command
        self._period = float(period)
        self._v = layout.v
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._feet_port = self.DeclareVectorInputPort("foot_positions", FOOT_POSITIONS.size)
        default = np.zeros(COMMAND.size) if command is None else np.asarray(command.default)
        self._cmd_port = self.DeclareVectorInputPort("command", BasicVector(default))
        initial_gait = 0 if command is None else command.initial_gait
        self._gait_port = self.DeclareVectorInputPort("gait", BasicVector([initial_gait]))
        self._book = self.DeclareDiscreteState(16)
        if command is not None:
            self._filter = self.DeclareDiscreteState(FILTER_SIZE)
            self._switch = self.DeclareDiscreteState(SWITCH_STATE_SIZE)
            self._warned = self.DeclareDiscreteState(1)
            # Transitions by switch state: a cache of a pure function of the Context.
            self._transitions: dict[tuple, object] = {}
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        K = self._motion.horizon
        if command is None:
            empty = self._motion.mpc_command(0.0, np.zeros(3), np.zeros((4, 3)))
        else:
            rows = horizon_reference(initial_filter(default, 0, 0, 0), default, dt, K + 1,
                                     command.limits)
            empty = self._motion.mpc_command(0.0, np.zeros(3), np.zeros((4, 3)), rows=rows,
                                             gait=self._motion.gait)
        self._command_port = self.DeclareAbstractOutputPort(
            "mpc_command", lambda: AbstractValue.Make(empty), self._CalcCommand)
        self._leg_port = self.DeclareVectorOutputPort(
            "leg_reference", LEG_REFERENCE.size, self._CalcLegReference)
        body_prereq = {self.time_ticket()} if command is None else {self.all_sources_ticket()}
        self._body_port = self.DeclareVectorOutputPort(
            "body_reference", BODY_STATE.size, self._CalcBodyReference,
            prerequisites_of_calc=body_prereq)

    @property
    def motion(self) -> MotionGenerator:
        """The numpy motion generator this system evaluates."""
        return self._motion

    @property
    def command_mode(self) -> CommandMode | None:
        """The command mode, or None (an offline reference)."""
        return self._mode

    # -- command mode ---------------------------------------------------------------

    def GetGait(self, context):
        """The gait (or gait transition) in force in ``context`` (this system's)."""
        if self._mode is None:
            return self._motion.gait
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
        index = int(round(value))
        return index if 0 <= index < len(GAIT_NAMES) else current

    # -- events and outputs ----------------------------------------------------------

    def _Initialize(self, context, discrete_state):
        t = context.get_time()
        feet = self._feet_port.Eval(context)
        if self._mode is None:
            discrete_state.get_mutable_vector(self._book).SetFromVector(
                self._motion.initial_liftoff(t, feet))
            return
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
        if self._mode is None:
            discrete_state.get_mutable_vector(self._book).SetFromVector(
                self._motion.update_liftoff(book, t, feet))
            return
        mode = self._mode
        gait = self.GetGait(context)
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            self._motion.update_liftoff(book, t, feet, gait))
        switch = context.get_discrete_state(self._switch).get_value()
        current = int(round(switch[6]))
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
            x, y, yaw = float(state[6]), float(state[7]), float(state[8])
        discrete_state.get_mutable_vector(self._filter).SetFromVector(
            advance_anchor(state, target, self._period, mode.limits, x, y, yaw))

    def _CalcBodyReference(self, context, output: BasicVector):
        if self._mode is None:
            output.SetFromVector(self._motion.body_reference_at(context.get_time()))
            return
        row = self._RowNow(context)
        output.SetFromVector(np.concatenate([row[_C["p_WC"]], row[_C["rpy"]],
                                             row[_C["v_WC"]], row[_C["w_WB_W"]]]))

    def _CalcCommand(self, context, output: AbstractValue):
        v_WB = np.asarray(self._state_port.Eval(context))[self._v]
        feet = np.asarray(self._feet_port.Eval(context)).reshape(4, 3)
        t = context.get_time()
        if self._mode is None:
            output.set_value(self._motion.mpc_command(t, v_WB, feet))
            return
        output.set_value(self._motion.mpc_command(
            t, v_WB, feet, rows=self._Rows(context, self._motion.horizon + 1),
            gait=self.GetGait(context)))

    def _CalcLegReference(self, context, output: BasicVector):
        t = context.get_time()
        x = np.asarray(self._state_port.Eval(context))
        feet = np.asarray(self._feet_port.Eval(context)).reshape(4, 3)
        book = context.get_discrete_state(self._book).get_value()
        if self._mode is None:
            output.SetFromVector(self._motion.leg_reference(t, x, feet, book))
            return
        output.SetFromVector(self._motion.leg_reference(
            t, x, feet, book, row=self._RowNow(context), gait=self.GetGait(context)))
