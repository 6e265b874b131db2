"""TorqueController: joint torques tau = tau_fb + tau_ff, Eqs. (6)-(8) of the paper."""


import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.layout import LEG_REFERENCE, TORQUE_INFO
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.modes import (
    DAMPING,
    LIE_DOWN,
    LOCOMOTION,
    STAND_UP,
    ModeConfig,
    damping_torques,
    lying_joints,
    posture_torques,
    stance_depths,
)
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

    ``mode`` ([mode, reason, entered at] as :class:`~drake_qmpc.systems.modes.ModeManager`
    gives it; may be left unconnected: locomotion) picks the law: locomotion the paper's,
    damping ``-modes.damping qdot`` [N m s/rad] within the effort limits, passive no torque,
    lie down and stand up :func:`~drake_qmpc.core.modes.posture_torques` from the joints at
    the mode's start (kept in the Context) to the lying pose or the nominal stance, with
    the share of the weight the feet carry going from all to none (lying down) or back.
    """

    def __init__(self, model: QuadrupedModel, gains: TorqueGains | None = None, *,
                 modes: ModeConfig | None = None):
        super().__init__()
        modes = modes or ModeConfig()
        modes.validate()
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
        self._modes = modes
        self._qd, self._q, self._quat = layout.qd, layout.q, layout.quat
        # The two poses and the joints' stiffness for the moves between them (the robot's
        # own: its stance, its legs, its effort limits).
        self._stance = np.asarray(model.q_nominal, dtype=float)
        self._depths = stance_depths(self._stance, self._geom)
        self._durations = {STAND_UP: modes.stand_up_s, LIE_DOWN: modes.lie_down_s}
        self._kp = self._limits / modes.posture_error_at_limit
        self._kd = self._kp * modes.posture_damping_time
        self._kd_damping = float(modes.damping)
        self._weight = model.mass * 9.81 / 4.0
        # A move: [its mode, its start time, the joints then (12), its target (12)] (mode
        # -1: none).
        self._move = self.DeclareDiscreteState(np.concatenate([[-1.0, 0.0], np.zeros(2 * n)]))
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
            mode, _, entered = self._mode_port.Eval(context)
            if mode != LOCOMOTION:
                x = np.asarray(self._state_port.Eval(context))
                if mode == LIE_DOWN or mode == STAND_UP:
                    move = discrete_state.get_mutable_vector(self._move).get_mutable_value()
                    tau[:] = self._Posture(int(mode), entered, context.get_time(), x, move)
                else:
                    tau[:] = damping_torques(x[self._qd], self._kd_damping, self._limits) \
                        if mode == DAMPING else 0.0
                faults[1] = 0.0
                return
        fault = self._law(self._state_port.Eval(context), self._leg_port.Eval(context),
                          self._force_port.Eval(context), tau, has_good, tau)
        faults[0], faults[1], faults[2] = count + fault, float(fault), \
            1.0 if (has_good or not fault) else 0.0

    def _Posture(self, mode: int, entered: float, t: float, x, move) -> np.ndarray:
        """The torques of lying down or standing up at ``t`` in the mode entered at
        ``entered``; ``move`` (the state) starts the move at the mode's first tick with
        finite joints (non-finite joints: damping, as far as the rates are finite)."""
        q, qdot = x[self._q], x[self._qd]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))):
            return damping_torques(qdot, self._kd_damping, self._limits)
        n = q.size
        if move[0] != mode or move[1] < entered:
            move[0], move[1], move[2:2 + n] = mode, t, q
            # Standing: the nominal stance; lying: the feet where they are, folded up
            # under the hips (moving a loaded foot over the ground drags it).
            move[2 + n:] = self._stance if mode == STAND_UP else \
                lying_joints(q, self._geom, self._modes.lying_depth, self._depths)
        duration = self._durations[mode]
        s = (t - move[1]) / duration
        carried = min(max(s, 0.0), 1.0) if mode == STAND_UP else max(0.0, 1.0 - s)
        return posture_torques(q, qdot, x[self._quat], move[2:2 + n], move[2 + n:], s,
                               1.0 / duration, self._kp, self._kd, carried * self._weight,
                               self._geom._fk, self._limits)

    def _CalcInfo(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._faults).get_value()[:2])
