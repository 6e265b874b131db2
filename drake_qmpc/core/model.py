"""The quadruped as data: every number about the robot that a controller or a metric needs.

A :class:`QuadrupedModel` is filled once from the finalized ``MultibodyPlant`` by
:func:`drake_qmpc.robots.QuadrupedModelFromPlant` and passed to every system and core
function that needs to know the robot (leg kinematics, limits, nominal stance, mass and
inertia). It is pure data: no Drake object is held.

Two orderings meet here:

* the **canonical** order, used everywhere downstream of the state estimator: legs
  FL, FR, RL, RR (:data:`~drake_qmpc.core.leg_kinematics.LEG_NAMES`), per leg the joints
  [ab/ad, hip, knee]; the canonical state is
  ``x = [quat_WB (wxyz), p_WB, q (12), w_WB_W, v_WB_W, qdot (12)]``
  (:attr:`QuadrupedModel.state_layout`);
* the **plant's** order, the robot's own (Go1's URDF, for instance, orders its legs
  FR, FL, RR, RL). The model holds, per leg, where its joints sit in the plant's q, v and
  actuation input; :meth:`QuadrupedModel.plant_to_state` and
  :meth:`QuadrupedModel.torques_to_actuation` are the two permutations that translate, used
  in exactly two places of the diagram (the estimator's input and the torque output).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.layout import VectorLayout, plant_state_layout
from drake_qmpc.core.leg_kinematics import LEG_NAMES, LegGeometry
from drake_qmpc.core.mpc_config import INERTIA_SOURCES

__all__ = ["LegInertia", "LegModel", "QuadrupedModel"]


@dataclass(frozen=True)
class LegModel:
    """One leg: its joints and where they sit in the plant's vectors."""

    # Leg name in the canonical order (FL, FR, RL, RR).
    name: str
    # The robot's names of the [ab/ad, hip, knee] joints.
    joints: tuple[str, str, str]
    # Indices of those joints in the plant's q, its v, and its actuation input u.
    q_index: tuple[int, int, int]
    v_index: tuple[int, int, int]
    u_index: tuple[int, int, int]
    # The frame whose origin is the foot sphere's center.
    foot_frame: str


_Rows3 = tuple[tuple[float, float, float], ...]


@dataclass(frozen=True)
class LegInertia:
    """The legs' own mass distribution, what the joint torques' gravity compensation reads
    (:func:`drake_qmpc.core.torques.leg_gravity_torques`).

    Each leg is three rigid stages, each moved first by one joint: stage 0 the bodies
    between the ab/ad joint and the hip joint (the ab/ad link, with the hip motor's rotor
    where a URDF welds it there), stage 1 the thigh (hip to knee), stage 2 the shank with
    the foot. Bodies welded to a leg link are merged into its stage. Positions are those of
    :class:`~drake_qmpc.core.leg_kinematics.LegGeometry`: in the base frame B at the
    zero configuration, relative to the stage's joint origin (stage 0: ``p_BH``; stage 1:
    ``p_BH + d_hip``; stage 2: ``p_BH + d_hip + d_knee``). Legs in
    :data:`~drake_qmpc.core.leg_kinematics.LEG_NAMES` order.
    """

    # Mass of each stage [ab/ad link, thigh, shank] per leg [kg], (4, 3).
    masses: _Rows3
    # Center of mass of each stage from its joint's origin, in B at the zero configuration
    # [m], (4, 3, 3): coms[leg][stage] = (x, y, z). A massless stage's is (0, 0, 0).
    coms: tuple[_Rows3, ...]
    # The gravity field in the world frame [m/s^2] (the plant's).
    gravity_W: tuple[float, float, float] = GRAVITY_W

    def __post_init__(self) -> None:
        m = np.asarray(self.masses, dtype=float)
        c = np.asarray(self.coms, dtype=float)
        g = np.asarray(self.gravity_W, dtype=float)
        if m.shape != (4, 3) or not np.all(np.isfinite(m)) or np.any(m < 0):
            raise ValueError(f"LegInertia.masses must be 4 rows of 3 masses >= 0 [kg], "
                             f"got {self.masses!r}")
        if c.shape != (4, 3, 3) or not np.all(np.isfinite(c)):
            raise ValueError(f"LegInertia.coms must be 4 legs of 3 points (x, y, z) [m], "
                             f"got {self.coms!r}")
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise ValueError(f"LegInertia.gravity_W must be 3 finite numbers [m/s^2], "
                             f"got {self.gravity_W!r}")
        object.__setattr__(self, "masses", tuple(tuple(r) for r in m.tolist()))
        object.__setattr__(self, "coms", tuple(tuple(tuple(p) for p in leg)
                                               for leg in c.tolist()))
        object.__setattr__(self, "gravity_W", tuple(g.tolist()))

    @property
    def leg_masses(self) -> tuple[float, float, float, float]:
        """Each leg's mass [kg]."""
        return tuple(float(sum(row)) for row in self.masses)


@dataclass(frozen=True)
class QuadrupedModel:
    """A quadruped robot as the controllers see it (all per-joint vectors canonical).

    Built by :func:`drake_qmpc.robots.QuadrupedModelFromPlant`; per-joint tuples have 12
    entries, legs FL, FR, RL, RR and per leg [ab/ad, hip, knee].
    """

    # Robot name (the robot YAML's, e.g. "table1", "go1").
    name: str
    # The floating base body.
    base_body: str
    # The four legs in canonical order.
    legs: tuple[LegModel, ...]
    # The legs' kinematics (the numbers drake_qmpc.core.leg_kinematics reads).
    geometry: LegGeometry
    # Foot-sphere radius [m]: the contact point is this far below the foot center.
    foot_radius: float
    # Joint position limits [rad], velocity limits [rad/s], effort limits [N m], (12,).
    q_lower: tuple[float, ...]
    q_upper: tuple[float, ...]
    velocity_limits: tuple[float, ...]
    effort_limits: tuple[float, ...]
    # Joint angles of the nominal stance [rad], (12,).
    q_nominal: tuple[float, ...]
    # Base-origin height above flat ground in the nominal stance, feet touching [m].
    nominal_base_height: float
    # Total mass of the robot (without any payload) [kg].
    mass: float
    # Whole-robot CoM in the base frame in the nominal stance [m], (3,).
    com_B: tuple[float, float, float]
    # Composite rigid-body inertia of the whole robot about its CoM, in the base frame, in
    # the nominal stance [kg m^2], (3, 3) as rows.
    composite_inertia: tuple[tuple[float, float, float], ...]
    # The base's inertia (the bodies welded to it) about its own CoM, base frame [kg m^2].
    base_inertia: tuple[tuple[float, float, float], ...]
    # Sizes of the plant's q, v and actuation input (the robot alone has 19, 18, 12).
    plant_nq: int
    plant_nv: int
    plant_nu: int
    # Start of the base's floating dofs in the plant's q (quaternion wxyz, then position)
    # and in its v (w_WB_W, then v_WB_W).
    base_q_start: int = 0
    base_v_start: int = 0
    # The legs' mass distribution (the joint torques' gravity compensation), or None when
    # unknown (a model built by hand).
    leg_inertia: LegInertia | None = None
    # The robot's IMU frame (the robot YAML's imu_frame) in the base frame: R_BI (9,
    # row-major) and p_BI [m]; the base frame by default.
    imu_rotation_B: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    imu_position_B: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if tuple(leg.name for leg in self.legs) != LEG_NAMES:
            raise ValueError(f"legs must be {LEG_NAMES} in this order, got "
                             f"{tuple(leg.name for leg in self.legs)}")
        for name in ("q_lower", "q_upper", "velocity_limits", "effort_limits", "q_nominal"):
            if len(getattr(self, name)) != self.n_joints:
                raise ValueError(f"{name} must have {self.n_joints} entries, got "
                                 f"{len(getattr(self, name))}")

    # -- names ---------------------------------------------------------------------
    @property
    def leg_names(self) -> tuple[str, ...]:
        return tuple(leg.name for leg in self.legs)

    @property
    def n_joints(self) -> int:
        return 3 * len(self.legs)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The robot's joint names in canonical order."""
        return tuple(j for leg in self.legs for j in leg.joints)

    @property
    def foot_frames(self) -> tuple[str, ...]:
        return tuple(leg.foot_frame for leg in self.legs)

    @cached_property
    def state_layout(self) -> VectorLayout:
        """The canonical state layout (joint columns named by the robot's joints)."""
        return plant_state_layout(self.joint_names)

    # -- the plant's order -----------------------------------------------------------
    @property
    def q_indices(self) -> np.ndarray:
        """(12,) indices into the plant's q of the joints in canonical order."""
        return np.array([i for leg in self.legs for i in leg.q_index], dtype=int)

    @property
    def v_indices(self) -> np.ndarray:
        """(12,) indices into the plant's v of the joint rates in canonical order."""
        return np.array([i for leg in self.legs for i in leg.v_index], dtype=int)

    @property
    def u_indices(self) -> np.ndarray:
        """(12,) indices into the plant's actuation input of the joints in canonical order."""
        return np.array([i for leg in self.legs for i in leg.u_index], dtype=int)

    def plant_to_state(self) -> np.ndarray:
        """The permutation P, (37, nq + nv), with ``x_canonical = P @ x_plant``."""
        L, nq = self.state_layout, self.plant_nq
        P = np.zeros((L.size, nq + self.plant_nv))
        rows = np.concatenate([np.arange(L.quat.start, L.p.stop), np.arange(L.q.start, L.q.stop),
                               np.arange(L.w.start, L.v.stop), np.arange(L.qd.start, L.qd.stop)])
        cols = np.concatenate([self.base_q_start + np.arange(7), self.q_indices,
                               nq + self.base_v_start + np.arange(6), nq + self.v_indices])
        P[rows, cols] = 1.0
        return P

    def torques_to_actuation(self) -> np.ndarray:
        """The matrix B, (nu, 12), with ``u_plant = B @ tau_canonical``."""
        B = np.zeros((self.plant_nu, self.n_joints))
        B[self.u_indices, np.arange(self.n_joints)] = 1.0
        return B

    @property
    def plant_order_is_canonical(self) -> bool:
        """Whether the plant's state and actuation already are in the canonical order
        (then the two permutations are identities and the diagram leaves them out)."""
        P, B = self.plant_to_state(), self.torques_to_actuation()
        return (P.shape[0] == P.shape[1] and np.array_equal(P, np.eye(P.shape[0]))
                and B.shape[0] == B.shape[1] and np.array_equal(B, np.eye(B.shape[0])))

    def state_to_plant_positions(self, x: np.ndarray) -> np.ndarray:
        """The plant's q (nq,) of a canonical state x (its velocities are not read)."""
        L = self.state_layout
        q = np.zeros(self.plant_nq)
        q[self.base_q_start:self.base_q_start + 4] = x[L.quat]
        q[self.base_q_start + 4:self.base_q_start + 7] = x[L.p]
        q[self.q_indices] = x[L.q]
        return q

    # -- the MPC's body ----------------------------------------------------------------
    def mpc_inertia(self, source: str, table: list[float] | tuple[float, ...]) -> list[float]:
        """The principal moments (I_x, I_y, I_z) [kg m^2] the MPC uses for ``source``
        (:data:`INERTIA_SOURCES`): ``table`` itself, or the diagonal of the composite or
        of the base inertia in the base frame (the products of inertia of these robots are
        small; the MPC's model is diagonal)."""
        if source == "table":
            return [float(a) for a in table]
        if source == "composite":
            return [float(a) for a in np.diag(np.array(self.composite_inertia))]
        if source == "base":
            return [float(a) for a in np.diag(np.array(self.base_inertia))]
        raise ValueError(f"inertia_source must be one of {INERTIA_SOURCES}, got {source!r}")
