"""ReferenceGenerator: the motion generator of Fig. 2 as a Drake LeafSystem.

A thin system over :class:`drake_qmpc.core.motion.MotionGenerator`: the MPC's command
over the horizon, the legs' references, and the lift-off bookkeeping in its Context.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.layout import BODY_STATE, FOOT_POSITIONS, LEG_REFERENCE
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.motion import MotionGenerator
from drake_qmpc.core.trajectories import BodyReference


class ReferenceGenerator(LeafSystem):
    """Body references over the horizon, contact schedule, swing feet and joint references.

    .. pydrake_system::

        name: ReferenceGenerator
        input_ports:
        - estimated_state
        - foot_positions
        output_ports:
        - mpc_command
        - leg_reference
        - body_reference

    ``mpc_command`` is a :class:`~drake_qmpc.core.mpc_qp.MpcCommand`; ``leg_reference``
    (52,) has the layout :data:`~drake_qmpc.core.layout.LEG_REFERENCE`; ``body_reference``
    (12,) is [p_ref, rpy_ref, v_ref, w_ref] at the current time
    (:data:`~drake_qmpc.core.layout.BODY_STATE`).

    State: the swing legs' bookkeeping [was_stance (4), lift-off points (12)] (discrete).
    """

    def __init__(self, model: QuadrupedModel, body_reference: BodyReference, gait: Gait, *,
                 horizon: int, dt: float, period: float = 0.002,
                 foothold: FootholdConfig | None = None):
        super().__init__()
        layout = model.state_layout
        self._motion = MotionGenerator(body_reference, gait, horizon=horizon, dt=dt,
                                       period=period, geometry=model.geometry,
                                       foothold=foothold, layout=layout)
        self._v = layout.v
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._feet_port = self.DeclareVectorInputPort("foot_positions", FOOT_POSITIONS.size)
        self._book = self.DeclareDiscreteState(16)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        empty = self._motion.mpc_command(0.0, np.zeros(3), np.zeros((4, 3)))
        self._command_port = self.DeclareAbstractOutputPort(
            "mpc_command", lambda: AbstractValue.Make(empty), self._CalcCommand)
        self._leg_port = self.DeclareVectorOutputPort(
            "leg_reference", LEG_REFERENCE.size, self._CalcLegReference)
        self._body_port = self.DeclareVectorOutputPort(
            "body_reference", BODY_STATE.size, self._CalcBodyReference,
            prerequisites_of_calc={self.time_ticket()})

    @property
    def motion(self) -> MotionGenerator:
        """The numpy motion generator this system evaluates."""
        return self._motion

    def _Initialize(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            self._motion.initial_liftoff(context.get_time(), self._feet_port.Eval(context)))

    def _Update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            self._motion.update_liftoff(context.get_discrete_state(self._book).get_value(),
                                        context.get_time(), self._feet_port.Eval(context)))

    def _CalcBodyReference(self, context, output: BasicVector):
        output.SetFromVector(self._motion.body_reference_at(context.get_time()))

    def _CalcCommand(self, context, output: AbstractValue):
        v_WB = np.asarray(self._state_port.Eval(context))[self._v]
        output.set_value(self._motion.mpc_command(
            context.get_time(), v_WB,
            np.asarray(self._feet_port.Eval(context)).reshape(4, 3)))

    def _CalcLegReference(self, context, output: BasicVector):
        output.SetFromVector(self._motion.leg_reference(
            context.get_time(), np.asarray(self._state_port.Eval(context)),
            np.asarray(self._feet_port.Eval(context)).reshape(4, 3),
            context.get_discrete_state(self._book).get_value()))
