"""TorqueController: joint torques tau = tau_fb + tau_ff, Eqs. (6)-(8) of the paper."""


import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.layout import LEG_REFERENCE, TORQUE_INFO
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.modes import DAMPING, LOCOMOTION, damping_torques
from drake_qmpc.core.torques import TorqueGains, TorqueLaw


class TorqueController(LeafSystem):
    """Joint torques from the MPC's forces and the joint references, zero-order held.

    .. pydrake_system::

        name: TorqueController
        input_ports:
        - estimated_state
        - leg_reference
        - contact_forces
        - mode
        output_ports:
        - joint_torques
        - torque_info

    ``joint_torques`` (12,) in leg order [N m], clipped to the effort limits
    (``gains.effort_limit``, else the robot's actuators' in ``model``), never
    non-finite: if an input is not finite, the controller holds its last good command
    or, before it has one, damps the joints; each such update counts in ``torque_info``.

    ``mode`` ([mode, ...] as :class:`~drake_qmpc.systems.modes.ModeManager` gives it; may be
    left unconnected: locomotion) picks the law: locomotion the paper's, damping
    ``-mode_damping qdot`` [N m s/rad] within the effort limits, passive no torque.
    """

    def __init__(self, model: QuadrupedModel, gains: TorqueGains | None = None, *,
                 mode_damping: float = 2.0):
        super().__init__()
        self._gains = gains or TorqueGains()
        self._gains.validate()
        self._limits = np.asarray(model.effort_limits, dtype=float)
        self._geom = model.geometry
        self._inertia = model.leg_inertia
        if self._gains.gravity_compensation and self._inertia is None:
            raise ValueError("torque.gravity_compensation needs the model's leg_inertia")
        self._layout = layout = model.state_layout
        self._law = TorqueLaw(self._gains, self._geom, layout, self._limits, self._inertia)
        n = layout.q.stop - layout.q.start
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._leg_port = self.DeclareVectorInputPort("leg_reference", LEG_REFERENCE.size)
        self._force_port = self.DeclareVectorInputPort("contact_forces", n)
        self._mode_port = self.DeclareVectorInputPort("mode", BasicVector([LOCOMOTION, 0, 0]))
        self._mode_damping = float(mode_damping)
        self._qd = layout.qd
        # The held torques, output straight from the state, and the bookkeeping
        # [fault count, fault flag, has_good (0/1)].
        self._tau = self.DeclareDiscreteState(n)
        self._faults = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._gains.period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareStateOutputPort("joint_torques", self._tau)
        self.DeclareVectorOutputPort(
            "torque_info", TORQUE_INFO.size, self._CalcInfo,
            prerequisites_of_calc={self.discrete_state_ticket(self._faults)})

    @property
    def effort_limits(self) -> np.ndarray:
        """The joints' effort limits the torques are clipped to [N m] (12,)."""
        return self._limits.copy()

    def _Update(self, context, discrete_state):
        # discrete_state holds the current values: the held torques are updated in place
        # (the kernel reads them only to hold them), the bookkeeping read from it.
        faults = discrete_state.get_mutable_vector(self._faults).get_mutable_value()
        count, has_good = faults[0], faults[2] > 0.5
        tau = discrete_state.get_mutable_vector(self._tau).get_mutable_value()
        if self._mode_port.HasValue(context):
            mode = self._mode_port.Eval(context)[0]
            if mode != LOCOMOTION:
                qdot = np.asarray(self._state_port.Eval(context))[self._qd]
                tau[:] = damping_torques(qdot, self._mode_damping, self._limits) \
                    if mode == DAMPING else 0.0
                faults[1] = 0.0
                return
        fault = self._law(self._state_port.Eval(context), self._leg_port.Eval(context),
                          self._force_port.Eval(context), tau, has_good, tau)
        faults[0], faults[1], faults[2] = count + fault, float(fault), \
            1.0 if (has_good or not fault) else 0.0

    def _CalcInfo(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._faults).get_value()[:2])
