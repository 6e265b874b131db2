"""TorqueController: joint torques tau = tau_fb + tau_ff, Eqs. (6)-(8) of the paper."""


from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.layout import LEG_REFERENCE, STATE, TORQUE_INFO, VectorLayout
from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LegGeometry
from drake_qmpc.core.torques import guarded_torques


@dataclass
class TorqueGains:
    """Gains of the joint PD (7), the swing-leg impedance and the output limits.

    Per-joint values are [abad, hip pitch, knee], the same for every leg.
    """

    # Update period of the zero-order-held torque [s] (500 Hz; 0.001 for 1 kHz).
    period: float = 0.002
    # Stance-leg joint PD of Eq. (7): K_p^q [N m/rad] and K_d^q [N m s/rad].
    kp_stance: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    kd_stance: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    # Swing-leg joint PD [N m/rad], [N m s/rad].
    kp_swing: list[float] = field(default_factory=lambda: [10.0, 10.0, 10.0])
    kd_swing: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    # Swing-leg Cartesian impedance on the foot, in the base frame: stiffness [N/m],
    # damping [N s/m] per axis (x, y, z).
    kp_cartesian: list[float] = field(default_factory=lambda: [500.0, 500.0, 500.0])
    kd_cartesian: list[float] = field(default_factory=lambda: [10.0, 10.0, 10.0])
    # Actuator effort limit |tau| <= effort_limit [N m] (the URDF's 33.5).
    effort_limit: float = 33.5
    # Joint damping used when an input is not finite [N m s/rad].
    safe_damping: float = 1.0

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"period must be > 0, got {self.period}")
        for name in ("kp_stance", "kd_stance", "kp_swing", "kd_swing", "kp_cartesian",
                     "kd_cartesian"):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.shape != (3,) or np.any(val < 0) or not np.all(np.isfinite(val)):
                raise ValueError(f"{name} must be 3 nonnegative numbers, got {getattr(self, name)}")
        if not self.effort_limit > 0:
            raise ValueError(f"effort_limit must be > 0, got {self.effort_limit}")


class TorqueController(LeafSystem):
    """Joint torques from the MPC's forces and the joint references, zero-order held.

    .. pydrake_system::

        name: TorqueController
        input_ports:
        - estimated_state
        - leg_reference
        - contact_forces
        output_ports:
        - joint_torques
        - torque_info

    ``joint_torques`` (12,) in leg order [N m], clipped to the effort limits, never
    non-finite: if an input is not finite, the controller holds its last good command
    or, before it has one, damps the joints; each such update counts in ``torque_info``.
    """

    def __init__(self, gains: TorqueGains | None = None,
                 geometry: LegGeometry = DEFAULT_GEOMETRY, layout: VectorLayout = STATE):
        super().__init__()
        self._gains = gains or TorqueGains()
        self._gains.validate()
        self._geom = geometry
        self._layout = layout
        n = layout.q.stop - layout.q.start
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._leg_port = self.DeclareVectorInputPort("leg_reference", LEG_REFERENCE.size)
        self._force_port = self.DeclareVectorInputPort("contact_forces", n)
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

    def _Update(self, context, discrete_state):
        count, _, has_good = context.get_discrete_state(self._faults).get_value().tolist()
        tau, fault = guarded_torques(
            np.asarray(self._state_port.Eval(context)), np.asarray(self._leg_port.Eval(context)),
            np.asarray(self._force_port.Eval(context)), self._gains,
            context.get_discrete_state(self._tau).get_value(), has_good > 0.5, self._geom,
            self._layout)
        discrete_state.get_mutable_vector(self._tau).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._faults).SetFromVector(
            [count + fault, float(fault), 1.0 if (has_good > 0.5 or not fault) else 0.0])

    def _CalcInfo(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._faults).get_value()[:2])
