"""ReferenceGenerator: the motion generator of Fig. 2.

From the offline body reference of the scenario and the gait, it gives the MPC its
reference states over the horizon, the contact schedule and the feet's positions over the
horizon; and gives the legs their swing-foot trajectories (Raibert-style footholds, from
the actual position, attitude and velocity of the robot, as the paper's [4]) and the joint
references q_ref, qdot_ref by leg inverse kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.foothold import FootholdConfig, horizon_footholds, swing_trajectory, \
    touchdown_footholds
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.leg_kinematics import (
    DEFAULT_GEOMETRY,
    LegGeometry,
    foot_positions_base,
    leg_ik_all,
    leg_jacobians_base,
)
from drake_qmpc.core.mpc_qp import MpcReference
from drake_qmpc.core.trajectories import BodyReference
from drake_qmpc.systems.estimator import NX, quat_wxyz_to_rotation, unpack_state

#: Layout of the ``leg_reference`` output: q_ref (12), qdot_ref (12), foot-center
#: positions p_BF_ref (12) and velocities v_BF_ref (12) in the base frame, stance (4).
LEG_REFERENCE_SIZE = 52
Q_REF, QD_REF = slice(0, 12), slice(12, 24)
P_FOOT_REF, V_FOOT_REF, STANCE = slice(24, 36), slice(36, 48), slice(48, 52)


@dataclass
class MpcCommand:
    """What the MPC needs from the motion generator at one time (abstract port value)."""

    time: float  # [s]
    reference: MpcReference  # states x_1..x_K to track
    schedule: np.ndarray  # (4, K) bool, True = stance at step k
    feet: np.ndarray  # (K, 4, 3) world contact points over the horizon [m]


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
        self._gait = gait
        self._K = int(horizon)
        self._dt = float(dt)
        self._foothold = foothold or FootholdConfig()
        self._geom = geometry
        # Hip-pitch joints in the base frame: where the Raibert heuristic centres a foot.
        p_BH = geometry.p_BH.copy()
        p_BH[:, 1] += np.asarray(geometry.abad_to_hip)
        self._p_BH = p_BH
        self._swing_height = float(gait.config.swing_height)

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
        book = context.get_discrete_state(self._book).get_value().copy()
        stance = self._gait.in_stance(context.get_time())
        feet = np.asarray(self._feet_port.Eval(context)).reshape(4, 3)
        liftoff = book[4:].reshape(4, 3)
        # A foot in stance keeps updating its lift-off point; it freezes when it lifts.
        liftoff[stance] = feet[stance]
        if np.all(np.isfinite(liftoff)):
            book[4:] = liftoff.reshape(-1)
        book[:4] = stance
        discrete_state.get_mutable_vector(self._book).SetFromVector(book)

    # -- outputs -------------------------------------------------------------------
    def _EmptyCommand(self) -> MpcCommand:
        K = self._K
        ref = MpcReference(p=np.zeros((K, 3)), v=np.zeros((K, 3)),
                           R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))
        return MpcCommand(0.0, ref, np.ones((4, K), bool), np.zeros((K, 4, 3)))

    def _CalcBodyReference(self, context, output: BasicVector):
        s = self._ref.eval(context.get_time())
        output.SetFromVector(np.concatenate([s.p_WC, s.rpy, s.v_WC, s.w_WB_W]))

    def _CalcCommand(self, context, output: AbstractValue):
        t = context.get_time()
        K, dt = self._K, self._dt
        x = np.asarray(self._state_port.Eval(context))
        feet = np.asarray(self._feet_port.Eval(context)).reshape(4, 3)
        s = unpack_state(x)
        samples = self._ref.eval_many(t + dt * np.arange(K + 1))
        schedule = self._gait.contact_schedule(t, dt, K)
        feet_k = horizon_footholds(
            self._gait, t, dt, K, feet, samples.p_WC[:K], samples.R_WB[:K], s["v"],
            samples.v_WC[0], float(samples.w_WB_W[0, 2]), self._foothold, self._p_BH)
        reference = MpcReference(p=samples.p_WC[1:], v=samples.v_WC[1:], R=samples.R_WB[1:],
                                 w=samples.w_WB_W[1:])
        output.set_value(MpcCommand(t, reference, schedule, feet_k))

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
        the swing trajectory from the lift-off point to the foothold planned now.
        """
        s = unpack_state(x)
        R = quat_wxyz_to_rotation(s["quat"])
        p, v, w = s["p"], s["v"], s["w"]
        gs = self._gait.evaluate(t)
        stance = np.asarray(gs.in_stance, dtype=bool)
        r = self._geom.foot_radius
        target = feet.copy()  # contact points, world
        vel = np.zeros((4, 3))
        if not np.all(stance):
            ref_now = self._ref.eval(t)
            footholds = touchdown_footholds(self._gait, t, p, R, v, ref_now.v_WC,
                                            float(ref_now.w_WB_W[2]), self._foothold,
                                            self._p_BH)
            liftoff = book[4:].reshape(4, 3)
            swing = ~stance
            pos_s, vel_s, _ = swing_trajectory(liftoff[swing], footholds[swing],
                                               self._swing_height, gs.swing_phase[swing],
                                               self._gait.swing_duration)
            target[swing] = pos_s
            vel[swing] = vel_s
        centers = target + np.array([0.0, 0.0, r])
        rel = centers - p
        p_B = rel @ R  # R^T (p_F - p) row-wise
        v_B = (vel - v - np.cross(w, rel)) @ R
        q_ref = leg_ik_all(p_B, self._geom)
        J = leg_jacobians_base(q_ref, self._geom)  # (4, 3, 3)
        qd_ref = np.zeros(12)
        for i in range(4):
            # Damped least squares keeps qdot_ref bounded near the stretched-leg singularity.
            Ji = J[i]
            qd_ref[3 * i:3 * i + 3] = np.linalg.solve(Ji.T @ Ji + 1e-4 * np.eye(3), Ji.T @ v_B[i])
        out = np.empty(LEG_REFERENCE_SIZE)
        out[Q_REF] = q_ref
        out[QD_REF] = qd_ref
        out[P_FOOT_REF] = p_B.reshape(-1)
        out[V_FOOT_REF] = v_B.reshape(-1)
        out[STANCE] = stance
        if not np.all(np.isfinite(out)):
            # Never hand a NaN reference downstream: fall back to "hold the legs where they are".
            out[Q_REF] = s["q"]
            out[QD_REF] = 0.0
            out[P_FOOT_REF] = foot_positions_base(s["q"], self._geom).reshape(-1)
            out[V_FOOT_REF] = 0.0
            out = np.nan_to_num(out)
        return out
