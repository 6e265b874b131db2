"""OfflineReference: the motion generator of Fig. 2 following an offline body reference.

A thin system over :class:`drake_qmpc.core.motion.MotionGenerator`: the MPC's command
over the horizon, the legs' references, and the lift-off bookkeeping in its Context, from
the offline reference (Sec. IV-A) and a fixed gait. Its ports are the reference contract's
(:mod:`drake_qmpc.systems.references`); it ignores the ``command`` and ``gait`` inputs.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.body_reference import BodyReference
from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.layout import COMMAND
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.systems.references import ReferencePorts


class OfflineReference(ReferencePorts, LeafSystem):
    """Body references over the horizon, contact schedule, swing feet and joint references.

    .. pydrake_system::

        name: OfflineReference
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
    (:data:`~drake_qmpc.core.layout.BODY_STATE`). ``command`` (6,) and ``gait`` (1,) are
    not read (the contract's; :class:`~drake_qmpc.systems.command_reference.CommandReference`
    follows them).

    State: the swing legs' bookkeeping [was_stance (4), lift-off points (12)] (discrete,
    group 0).

    Args:
        model: the robot. body_reference: the offline body reference. gait: the gait.
        horizon: MPC steps K; dt: MPC step [s]; period: the update period [s].
        foothold: the Raibert heuristic's parameters.
    """

    def __init__(self, model: QuadrupedModel, body_reference: BodyReference, gait: Gait, *,
                 horizon: int, dt: float, period: float = 0.002,
                 foothold: FootholdConfig | None = None):
        super().__init__()
        if body_reference is None:
            raise ValueError("give a body reference")
        self.DeclareReferenceInputs(model, body_reference, gait, horizon=horizon, dt=dt,
                                    period=period, foothold=foothold,
                                    command=np.zeros(COMMAND.size), initial_gait=0)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        empty = self._motion.mpc_command(0.0, np.zeros(3), np.zeros((4, 3)))
        self.DeclareReferenceOutputs(empty, {self.time_ticket()})

    def GetGait(self, context):
        """The gait in force in ``context`` (this system's): the fixed one."""
        return self._motion.gait

    # -- events and outputs ----------------------------------------------------------

    def _Initialize(self, context, discrete_state):
        feet = self._feet_port.Eval(context)
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            self._motion.initial_liftoff(context.get_time(), feet))

    def _Update(self, context, discrete_state):
        # discrete_state holds the current bookkeeping: updated in place.
        book = discrete_state.get_mutable_vector(self._book).get_mutable_value()
        self._motion.update_liftoff(book, context.get_time(), self._feet_port.Eval(context),
                                    out=book)

    def _CalcBodyReference(self, context, output: BasicVector):
        output.SetFromVector(self._motion.body_reference_at(context.get_time()))

    def _CalcCommand(self, context, output: AbstractValue):
        x, feet = self._ReadInputs(context)
        output.set_value(self._motion.mpc_command(context.get_time(), x[self._v], feet))

    def _CalcLegReference(self, context, output: BasicVector):
        x, feet = self._ReadInputs(context)
        book = context.get_discrete_state(self._book).get_value()
        output.SetFromVector(self._motion.leg_reference(context.get_time(), x, feet, book))
