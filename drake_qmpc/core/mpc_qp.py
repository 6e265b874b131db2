"""The MPC quadratic program (30)-(31): its values and its assembly in numpy.

``minimize  sum_k ||e_k||^2_{W_k} + ||f||^2_{W_f}  subject to (5) for all i, k``

with ``e_k = x_k^ref - x_k`` (31) and ``x = A f + b`` from
:func:`drake_qmpc.core.centroidal.prediction_matrices`. As in the paper's
``C = 3 sum_k N_k``, only stance feet carry decision variables; the swing feet's forces
are exactly zero.

The values the MPC exchanges are immutable: what it tracks (:class:`MpcReference`), what
the motion generator hands it each update (:class:`MpcCommand`) and its answer
(:class:`MpcSolution`). :class:`~drake_qmpc.core.mpc_solver.CentroidalMpcSolver` builds
the QP from the functions here and solves it.

The 100 Hz path does no Python loop over the horizon: the prediction comes factored from
:func:`~drake_qmpc.core.centroidal.prediction_factors` and only the stance columns of A
are gathered; the constraint rows of every contact count are built once.
"""


import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.mit_model import rpy_of
from drake_qmpc.core.qp_backends import QpData


def _read_only(*arrays) -> None:
    """Freeze the arrays of an immutable value (copies shared by Drake stay unchanged)."""
    for a in arrays:
        if isinstance(a, np.ndarray):
            a.setflags(write=False)


@dataclass(frozen=True)
class MpcReference:
    """Reference states over the horizon, k = 1..K, world frame (immutable)."""

    p: np.ndarray  # (K, 3) CoM positions [m]
    v: np.ndarray  # (K, 3) CoM velocities [m/s]
    R: np.ndarray  # (K, 3, 3) orientations R_WB
    w: np.ndarray  # (K, 3) angular velocities w_WB_W [rad/s]

    def __post_init__(self) -> None:
        _read_only(self.p, self.v, self.R, self.w)

    def __deepcopy__(self, memo) -> "MpcReference":
        return self  # immutable: a copy may share it


@dataclass(frozen=True)
class MpcCommand:
    """What the MPC needs from the motion generator at one time (immutable; the value of
    the ``mpc_command`` port)."""

    time: float  # [s]
    reference: MpcReference  # states x_1..x_K to track
    schedule: np.ndarray  # (n_feet, K) bool, True = stance at step k
    feet: np.ndarray  # (K, n_feet, 3) world contact points over the horizon [m]

    def __post_init__(self) -> None:
        _read_only(self.schedule, self.feet)

    def __deepcopy__(self, memo) -> "MpcCommand":
        return self  # immutable: a copy may share it


@dataclass(frozen=True)
class MpcSolution:
    """The MPC's answer: the whole force plan and what it predicts (immutable)."""

    forces: np.ndarray  # (K, n_feet, 3) world contact forces [N], zero for swing feet
    states: np.ndarray  # (K, 12) predicted x_1..x_K = [p, pdot, dtheta (mit: rpy), omega]
    status: str  # "solved", "solved_inaccurate", or why the fallback was used
    fallback: bool  # True when `forces` is a fallback plan, not an optimal one
    solve_time_s: float  # wall time of the whole update: prediction, assembly, solve [s]
    iterations: int = 0
    n_vars: int = 0
    schedule: np.ndarray | None = None  # (n_feet, K) bool contact schedule it was solved for
    build_time_s: float = 0.0  # of which: prediction, reference and QP assembly [s]
    qp_time_s: float = 0.0  # of which: the backend's solve [s]
    n_constraints: int = 0  # rows of C x <= d

    @property
    def first_forces(self) -> np.ndarray:
        """(n_feet, 3) forces to apply now, f_0."""
        return self.forces[0]

    def __post_init__(self) -> None:
        _read_only(self.forces, self.states, self.schedule)

    def __deepcopy__(self, memo) -> "MpcSolution":
        # Immutable (frozen, read-only arrays). Drake copies abstract state and port values
        # by deep copy (several times per MPC update); sharing this one is the same.
        return self


def stance_columns(schedule: np.ndarray) -> np.ndarray:
    """Indices into f (k outer, foot i, axis inner) of the stance feet's forces, (3 n_c,)."""
    stance = np.asarray(schedule, dtype=bool).T.reshape(-1)  # (K n_feet,)
    return (np.flatnonzero(stance)[:, None] * 3 + np.arange(3)).reshape(-1)


def constraint_rows(N_face: np.ndarray, b_face: np.ndarray, n_contacts: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (5) for ``n_contacts`` stance forces: ``C f_s <= d``, (6 n, 3 n) and (6 n,).

    Args:
        N_face, b_face: (3, 6), (6,) of one stance foot (:func:`friction_pyramid`).
    """
    return np.kron(np.eye(n_contacts), N_face.T), np.tile(b_face, n_contacts)


def assemble_qp(As, b, x_ref, state_weights, force_weights, C, d, columns) -> QpData:
    """The QP (30) in the stance forces only, from the stance columns ``As`` of A:
    ``H = 2 (As^T W As + W_f)``, ``g = 2 As^T W (b - x_ref)``.

    Args:
        As: (12K, n) stance columns of A; b, x_ref: (12K,).
        state_weights: (12K,) diagonal of W; force_weights: (n,) diagonal of W_f.
        C, d: (m, n), (m,) constraint rows of the stance feet.
        columns: (n,) the stance columns' indices into f (:func:`stance_columns`).
    """
    WA = As * state_weights[:, None]
    H = As.T @ WA
    H += H.T  # 2 As^T W As, exactly symmetric
    H.reshape(-1)[:: len(H) + 1] += 2.0 * force_weights  # the diagonal
    g = 2.0 * (WA.T @ (b - x_ref))
    return QpData(H=H, g=g, C=C, d=d, columns=columns)


def com_state(p_WB, v_WB, R_WB, w_WB, com_B) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of a point fixed in the base (the CoM of the MPC's model) from
    the base's pose and twist: ``p_WC = p_WB + R_WB c_B``, ``v_WC = v_WB + w x (R_WB c_B)``.

    Args:
        p_WB, v_WB: (3,) base origin position [m] and velocity [m/s] in world.
        R_WB: (3, 3) base orientation; w_WB: (3,) angular velocity in world [rad/s].
        com_B: (3,) the point in the base frame [m].
    """
    r = np.asarray(R_WB, dtype=float) @ np.asarray(com_B, dtype=float)
    return np.asarray(p_WB, dtype=float) + r, np.asarray(v_WB, dtype=float) + np.cross(w_WB, r)


def com_reference(reference: MpcReference, com_B) -> MpcReference:
    """The reference of a point fixed in the base (the CoM) from a reference of the base
    origin: :func:`com_state` at every step of the horizon."""
    r = np.asarray(reference.R) @ np.asarray(com_B, dtype=float)  # (K, 3)
    return MpcReference(p=np.asarray(reference.p) + r,
                        v=np.asarray(reference.v) + np.cross(reference.w, r),
                        R=reference.R, w=reference.w)


def mit_rpy_reference(R_ref: np.ndarray, R0: np.ndarray) -> np.ndarray:
    """The ``mit`` variant's attitude reference: roll, pitch, yaw of each ``R_ref_k``, (K, 3).

    MIT's reference (``ConvexMPCLocomotion::updateMPCIfNeeded``, ``trajAll``) is in rpy and
    its yaw continues from the current yaw (``trajAll[2] = rpy[2]``, then ``+= dt *
    yaw_rate``). Here the yaw of the reference is unwrapped to lie within pi of the
    current yaw of ``R0`` at k = 1 and continuous along the horizon, so a yaw near +-pi
    has no 2 pi jump in the error.
    """
    rpy = rpy_of(R_ref)
    yaw = rpy[:, 2]
    step = np.empty_like(yaw)  # yaw_ref_1 - yaw_0, then yaw_ref_k - yaw_ref_{k-1}
    step[0] = yaw[0] - math.atan2(R0[1, 0], R0[0, 0])
    step[1:] = yaw[1:] - yaw[:-1]
    # Each step wrapped to [-pi, pi) and summed: yaw unwrapped from the current one.
    rpy[:, 2] = (yaw[0] - step[0]) + np.cumsum((step + math.pi) % (2.0 * math.pi) - math.pi)
    return rpy
