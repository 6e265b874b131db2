"""PushRecovery: a standing robot steps when its capture point leaves the support polygon
(:mod:`drake_qmpc.core.push_recovery`), by asking the reference for a stepping gait."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.gait import GAIT_NAMES
from drake_qmpc.core.layout import FOOT_POSITIONS, VectorLayout
from drake_qmpc.core.push_recovery import PushRecoveryConfig, recovery_tick

_STAND = GAIT_NAMES.index("stand")


class PushRecovery(LeafSystem):
    """Passes the requested gait through, or, while a standing robot recovers from a push,
    the stepping gait.

    .. pydrake_system::

        name: PushRecovery
        input_ports:
        - estimated_state
        - foot_positions
        - gait_in
        output_ports:
        - gait

    ``gait_in`` and ``gait`` (1,) are indices into :data:`~drake_qmpc.core.gait.GAIT_NAMES`
    (the reference's ``gait`` input takes ``gait``). State (discrete, updated every
    ``period``): [stepping (0/1), stepping since [s], calm since [s]]
    (:func:`~drake_qmpc.core.push_recovery.recovery_tick`).
    """

    def __init__(self, config: PushRecoveryConfig, layout: VectorLayout, *,
                 period: float = 0.01):
        super().__init__()
        config.validate()
        self._cfg = config
        self._step = float(GAIT_NAMES.index(config.gait))
        self._p, self._v = layout.p, layout.v
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._feet_port = self.DeclareVectorInputPort("foot_positions", FOOT_POSITIONS.size)
        self._gait_port = self.DeclareVectorInputPort("gait_in", 1)
        self._state = self.DeclareDiscreteState(np.array([0.0, np.nan, np.nan]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareVectorOutputPort("gait", 1, self._CalcGait,
                                     prerequisites_of_calc={self.all_input_ports_ticket(),
                                                            self.all_state_ticket()})

    def _Standing(self, context) -> bool:
        return round(float(self._gait_port.Eval(context)[0])) == _STAND

    def _Update(self, context, discrete_state):
        x = np.asarray(self._state_port.Eval(context))
        feet = np.asarray(self._feet_port.Eval(context)).reshape(4, 3)
        p, v = x[self._p], x[self._v]
        state, _ = recovery_tick(context.get_discrete_state(self._state).get_value(),
                                 context.get_time(), self._Standing(context), p[:2], v[:2],
                                 float(p[2] - np.mean(feet[:, 2])), feet[:, :2], self._cfg)
        discrete_state.get_mutable_vector(self._state).SetFromVector(state)

    def _CalcGait(self, context, output: BasicVector):
        stepping = context.get_discrete_state(self._state).get_value()[0] > 0.5
        output.SetFromVector([self._step] if stepping and self._Standing(context)
                             else self._gait_port.Eval(context))
