"""ReferenceGenerator: the motion generator of Fig. 2.

From the offline body reference of the scenario and the gait, it gives the MPC its
reference states over the horizon, the contact schedule and the feet's positions over the
horizon; and gives the legs their swing-foot trajectories (Raibert-style footholds, from
the actual position, attitude and velocity of the robot, as the paper's [4]) and the joint
references q_ref, qdot_ref by leg inverse kinematics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.foothold import FootholdConfig, horizon_footholds
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LegGeometry, hip_pitch_positions_base
from drake_qmpc.core.leg_reference import (  # noqa: F401  (the leg_reference layout)
    LEG_REFERENCE_SIZE,
    P_FOOT_REF,
    Q_REF,
    QD_REF,
    STANCE,
    V_FOOT_REF,
    LegReferencePlanner,
)
from drake_qmpc.core.mpc_qp import MpcReference
from drake_qmpc.core.trajectories import BodyReference, GridSampler
from drake_qmpc.systems.estimator import NX, unpack_state


@dataclass
class MpcCommand:
    """What the MPC needs from the motion generator at one time (abstract port value)."""

    time: float  # [s]
    reference: MpcReference  # states x_1..x_K to track
    schedule: np.ndarray  # (4, K) bool, True = stance at step k
    feet: np.ndarray  # (K, 4, 3) world contact points over the horizon [m]

    def __deepcopy__(self, memo) -> MpcCommand:
        # Never modified once made: Drake's deep copies of port values may share it.
        return self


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

    ``body_reference`` (12,) is [p_ref, rpy_ref, v_ref, w_ref] at the current time.
    """

    def __init__(self, body_reference: BodyReference, gait: Gait, *, horizon: int, dt: float,
                 period: float = 0.002, foothold: FootholdConfig | None = None,
                 geometry: LegGeometry = DEFAULT_GEOMETRY):
        super().__init__()
        self._ref = body_reference
        # Its own copy of the gait, read on this system's update grid (Gait.sample_on_grid).
        self._gait = Gait(gait.config)
        self._gait.sample_on_grid(period)
        self._K = int(horizon)
        self._dt = float(dt)
        self._foothold = foothold or FootholdConfig()
        self._p_BH = hip_pitch_positions_base(geometry)
        self._legs = LegReferencePlanner(self._gait, gait.config.swing_height,
                                         self._foothold, geometry)
        # The body reference sampled ahead on this system's update grid: the leg
        # references need it at every tick, the MPC command on its horizon.
        self._grid = GridSampler(body_reference, period)

        self._state_port = self.DeclareVectorInputPort("estimated_state", NX)
        self._feet_port = self.DeclareVectorInputPort("foot_positions", 12)
        # Per-leg swing bookkeeping: [was_stance (4), liftoff points (12)].
        self._book = self.DeclareDiscreteState(16)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self._command_port = self.DeclareAbstractOutputPort(
            "mpc_command", lambda: AbstractValue.Make(self._EmptyCommand()),
            self._CalcCommand)
        self._leg_port = self.DeclareVectorOutputPort(
            "leg_reference", LEG_REFERENCE_SIZE, self._CalcLegReference)
        self._body_port = self.DeclareVectorOutputPort(
            "body_reference", 12, self._CalcBodyReference,
            prerequisites_of_calc={self.time_ticket()})

    @property
    def gait(self) -> Gait:
        return self._gait

    @property
    def body_reference(self) -> BodyReference:
        return self._ref

    # -- bookkeeping of lift-off points --------------------------------------------
    def _Initialize(self, context, discrete_state):
        feet = np.asarray(self._feet_port.Eval(context))
        stance = self._gait.in_stance(context.get_time()).astype(float)
        discrete_state.get_mutable_vector(self._book).SetFromVector(
            np.concatenate([stance, feet]))

    def _Update(self, context, discrete_state):
        book = context.get_discrete_state(self._book).get_value().tolist()
        stance = self._gait.in_stance(context.get_time()).tolist()
        feet = self._feet_port.Eval(context).tolist()
        # A foot in stance keeps updating its lift-off point; it freezes when it lifts.
        for i in range(4):
            book[i] = float(stance[i])
            if stance[i] and math.isfinite(feet[3 * i] + feet[3 * i + 1] + feet[3 * i + 2]):
                book[4 + 3 * i:7 + 3 * i] = feet[3 * i:3 * i + 3]
        discrete_state.get_mutable_vector(self._book).SetFromVector(book)

    # -- outputs -------------------------------------------------------------------
    def _EmptyCommand(self) -> MpcCommand:
        K = self._K
        ref = MpcReference(p=np.zeros((K, 3)), v=np.zeros((K, 3)),
                           R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))
        return MpcCommand(0.0, ref, np.ones((4, K), bool), np.zeros((K, 4, 3)))

    def _CalcBodyReference(self, context, output: BasicVector):
        row = self._ReferenceAt(context.get_time())
        output.SetFromVector(np.concatenate([row[0:3], row[6:9], row[3:6], row[12:15]]))

    def _CalcCommand(self, context, output: AbstractValue):
        output.set_value(self.CalcMpcCommand(
            context.get_time(), np.asarray(self._state_port.Eval(context)),
            np.asarray(self._feet_port.Eval(context)).reshape(4, 3)))

    def CalcMpcCommand(self, t: float, x: np.ndarray, feet: np.ndarray) -> MpcCommand:
        """The ``mpc_command`` at time t for the estimated state x (37,) and the feet's
        contact points (4, 3) [m]: references x_1..x_K, schedule and footholds."""
        K, dt = self._K, self._dt
        s = unpack_state(x)
        rows = self._grid.rows(t + dt * np.arange(K + 1))  # x_0 .. x_K
        p, v, w = rows[:, 0:3], rows[:, 3:6], rows[:, 12:15]
        R = rows[:, 15:24].reshape(K + 1, 3, 3)
        schedule = self._gait.contact_schedule(t, dt, K)
        feet_k = horizon_footholds(self._gait, t, dt, K, feet, p[:K], R[:K], s["v"], v[0],
                                   float(w[0, 2]), self._foothold, self._p_BH)
        reference = MpcReference(p=p[1:], v=v[1:], R=R[1:], w=w[1:])
        return MpcCommand(t, reference, schedule, feet_k)

    def _CalcLegReference(self, context, output: BasicVector):
        output.SetFromVector(self.CalcLegReference(
            context.get_time(), np.asarray(self._state_port.Eval(context)),
            np.asarray(self._feet_port.Eval(context)).reshape(4, 3),
            context.get_discrete_state(self._book).get_value()))

    def CalcLegReference(self, t: float, x: np.ndarray, feet: np.ndarray,
                         book: np.ndarray) -> np.ndarray:
        """Joint and foot references (the ``leg_reference`` layout) at time t.

        Stance legs: the foot stays at its contact point (q_ref by IK of it in the
        estimated base frame, qdot_ref so that it does not move in world). Swing legs:
        the swing trajectory from the lift-off point to the foothold planned now
        (:class:`~drake_qmpc.core.leg_reference.LegReferencePlanner`).
        """
        ref_now = self._ReferenceAt(t)
        return self._legs(t, x, feet, book[4:].reshape(4, 3), ref_now[3:6], ref_now[14])

    def _ReferenceAt(self, t: float) -> np.ndarray:
        """(24,) row of the body reference at t (:attr:`GridSampler.COLUMNS`)."""
        return self._grid.row(t)
