"""The Drake systems that apply the scenario's disturbances and faults
(:mod:`drake_qmpc.core.disturbances` holds their configuration)."""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.disturbances import motor_torques, push_wrench
from drake_qmpc.core.layout import WRENCH


class PushApplier(LeafSystem):
    """Applies the scenario's pushes to the base.

    .. pydrake_system::

        name: PushApplier
        output_ports:
        - spatial_forces
        - wrench
    """

    def __init__(self, pushes, base_body_index):
        super().__init__()
        self._pushes = list(pushes)
        self._base = base_body_index
        self.DeclareAbstractOutputPort(
            "spatial_forces", lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._CalcForces, prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort("wrench", WRENCH.size, self._CalcWrench,
                                     prerequisites_of_calc={self.time_ticket()})

    def wrench_at(self, t: float) -> np.ndarray:
        """[torque (3), force (3)] applied at time t, world frame."""
        return push_wrench(self._pushes, t)

    def _CalcForces(self, context, output: AbstractValue):
        w = self.wrench_at(context.get_time())
        f = ExternallyAppliedSpatialForce()
        f.body_index = self._base
        f.p_BoBq_B = np.zeros(3)  # the base origin is its CoM
        f.F_Bq_W = SpatialForce(w[:3], w[3:])
        output.set_value([f])

    def _CalcWrench(self, context, output: BasicVector):
        output.SetFromVector(self.wrench_at(context.get_time()))


class StateFaultInjector(LeafSystem):
    """Passes the estimated state through, or NaN inside the fault windows: every entry
    inside ``windows``, the ``base`` entries inside ``base_windows``.

    .. pydrake_system::

        name: StateFaultInjector
        input_ports:
        - estimated_state_in
        output_ports:
        - estimated_state

    Parameter: the fault windows ``(((start, end), ...), ((start, end), ...))`` [s]
    (abstract, per Context).
    """

    def __init__(self, size: int, windows, base_windows=(), base=()):
        super().__init__()
        value = (tuple((float(w.start), float(w.end)) for w in windows),
                 tuple((float(w.start), float(w.end)) for w in base_windows))
        self._windows = self.DeclareAbstractParameter(AbstractValue.Make(value))
        self._base = np.asarray(base, dtype=int)
        self._in = self.DeclareVectorInputPort("estimated_state_in", size)
        self.DeclareVectorOutputPort("estimated_state", size, self._Calc)

    def _Calc(self, context, output: BasicVector):
        t = context.get_time()
        x = self._in.Eval(context)
        every, base = context.get_abstract_parameter(self._windows).get_value()
        if any(a <= t < b for a, b in every):
            output.SetFromVector(np.full(len(x), np.nan))
        elif any(a <= t < b for a, b in base):
            x = np.array(x)
            x[self._base] = np.nan
            output.SetFromVector(x)
        else:
            output.SetFromVector(x)


class MotorFaults(LeafSystem):
    """The motors between the torque controller and the plant: weak (a share of their
    effort limits) and/or cut (zero torque) over windows (``faults.motor_strength``,
    ``faults.motor_cuts``; :func:`~drake_qmpc.core.disturbances.motor_torques`).

    .. pydrake_system::

        name: MotorFaults
        input_ports:
        - commanded_torques
        output_ports:
        - motor_torques

    Stateless (a direct feedthrough of the held torques).
    """

    def __init__(self, effort_limits, strength: float, cuts):
        super().__init__()
        self._limits = np.asarray(effort_limits, dtype=float)
        self._strength = float(strength)
        self._cuts = tuple(cuts)
        self._in = self.DeclareVectorInputPort("commanded_torques", self._limits.size)
        self.DeclareVectorOutputPort("motor_torques", self._limits.size, self._Calc)

    def _Calc(self, context, output: BasicVector):
        output.SetFromVector(motor_torques(self._in.Eval(context), context.get_time(),
                                           self._limits, self._strength, self._cuts))
