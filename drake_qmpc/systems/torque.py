"""TorqueController: joint torques tau = tau_fb + tau_ff, Eqs. (6)-(8) of the paper."""


import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LegGeometry, fk_jac_floats
from drake_qmpc.core.leg_reference import (
    LEG_REFERENCE_SIZE,
    P_FOOT_REF,
    Q_REF,
    QD_REF,
    STANCE,
    V_FOOT_REF,
)
from drake_qmpc.core.so3 import quat_to_rotation_floats
from drake_qmpc.systems.estimator import NX

#: Layout of ``torque_info``: [fault count, fault flag of the latest update (0/1)].
TORQUE_INFO_SIZE = 2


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


def calc_joint_torques(x: np.ndarray, leg_ref: np.ndarray, forces: np.ndarray,
                       gains: TorqueGains, geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """Eqs. (6)-(8) for stance legs, PD plus foot impedance for swing legs, unclipped.

    Args:
        x: (37,) estimated state (plant layout).
        leg_ref: (52,) the ReferenceGenerator's ``leg_reference``.
        forces: (12,) f_opt per foot in world [N] (ground on foot).
        gains: the gains.

    Returns:
        (12,) joint torques in leg order [N m].
    """
    # On plain floats, leg by leg: at 3 joints a leg numpy's per-call overhead would be
    # most of the cost of this 500 Hz function.
    xs = np.asarray(x, dtype=float).tolist()
    ref = np.asarray(leg_ref, dtype=float).tolist()
    f = np.asarray(forces, dtype=float).tolist()
    r = quat_to_rotation_floats(xs[0:4])
    q, qd = xs[7:19], xs[25:37]
    kpc, kdc = gains.kp_cartesian, gains.kd_cartesian
    tau = []
    for i, (p, J) in enumerate(fk_jac_floats(q, geom)):
        j = 3 * i
        stance = ref[STANCE.start + i] > 0.5
        kp, kd = (gains.kp_stance, gains.kd_stance) if stance else \
            (gains.kp_swing, gains.kd_swing)
        if stance:
            # Eq. (8): tau_ff = -J^T f with J = R J_B, i.e. -J_B^T (R^T f).
            fx, fy, fz = f[j:j + 3]
            g = (-(r[0] * fx + r[3] * fy + r[6] * fz), -(r[1] * fx + r[4] * fy + r[7] * fz),
                 -(r[2] * fx + r[5] * fy + r[8] * fz))
        else:
            # Swing: the foot impedance force J_B^T f_imp, in the base frame.
            q0, q1, q2 = qd[j:j + 3]
            g = tuple(kpc[k] * (ref[P_FOOT_REF.start + j + k] - p[k])
                      + kdc[k] * (ref[V_FOOT_REF.start + j + k]
                                  - (J[3 * k] * q0 + J[3 * k + 1] * q1 + J[3 * k + 2] * q2))
                      for k in range(3))
        for k in range(3):
            fb = kp[k] * (ref[Q_REF.start + j + k] - q[j + k]) + \
                kd[k] * (ref[QD_REF.start + j + k] - qd[j + k])  # Eq. (7)
            tau.append(fb + (J[k] * g[0] + J[3 + k] * g[1] + J[6 + k] * g[2]))
    return np.array(tau)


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
                 geometry: LegGeometry = DEFAULT_GEOMETRY):
        super().__init__()
        self._gains = gains or TorqueGains()
        self._gains.validate()
        self._geom = geometry
        self._state_port = self.DeclareVectorInputPort("estimated_state", NX)
        self._leg_port = self.DeclareVectorInputPort("leg_reference", LEG_REFERENCE_SIZE)
        self._force_port = self.DeclareVectorInputPort("contact_forces", 12)
        # The held torques (12), output straight from the state, and the bookkeeping
        # [fault count, fault flag, has_good (0/1)].
        self._tau = self.DeclareDiscreteState(12)
        self._faults = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._gains.period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareStateOutputPort("joint_torques", self._tau)
        self.DeclareVectorOutputPort(
            "torque_info", TORQUE_INFO_SIZE, self._CalcInfo,
            prerequisites_of_calc={self.discrete_state_ticket(self._faults)})

    def _Update(self, context, discrete_state):
        prev = context.get_discrete_state(self._tau).get_value()
        count, _, has_good = context.get_discrete_state(self._faults).get_value().tolist()
        x = np.asarray(self._state_port.Eval(context))
        leg_ref = np.asarray(self._leg_port.Eval(context))
        forces = np.asarray(self._force_port.Eval(context))
        # A sum is finite only if every term is (a finite overflow counts as a fault).
        fault = not math.isfinite(x.sum() + leg_ref.sum() + forces.sum())
        tau = None
        if not fault:
            tau = calc_joint_torques(x, leg_ref, forces, self._gains, self._geom)
            fault = not math.isfinite(tau.sum())
        if fault:
            if has_good > 0.5:
                tau = prev.copy()  # hold the last good command
            else:
                qd = np.nan_to_num(x[25:37], nan=0.0, posinf=0.0, neginf=0.0)
                tau = -self._gains.safe_damping * qd
        lim = self._gains.effort_limit
        discrete_state.get_mutable_vector(self._tau).SetFromVector(np.clip(tau, -lim, lim))
        discrete_state.get_mutable_vector(self._faults).SetFromVector(
            [count + fault, float(fault), 1.0 if (has_good > 0.5 or not fault) else 0.0])

    def _CalcInfo(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._faults).get_value()[:2])
