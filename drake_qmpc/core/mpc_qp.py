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

The 100 Hz path is compiled (:mod:`drake_qmpc.core.jit`): the prediction comes factored
from :func:`~drake_qmpc.core.centroidal.prediction_factors` (the responses ``R_d`` to a
step's wrench) and :func:`assemble_qp` builds H and g from those factors and the stance
feet's lever arms without forming A (:func:`qp_kernel`); the constraint rows of every
contact count are built once.
"""


import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.jit import njit, writable
from drake_qmpc.core.mit_model import rpy_of
from drake_qmpc.core.qp_backends import QpData
from drake_qmpc.core.so3 import log_so3_floats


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
    prediction_time_s: float = 0.0  # of build_time_s: checks, reference, prediction [s]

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


def assemble_qp(R, b, feet_k, p0, schedule, x_ref, state_weights, force_weights, C, d,
                columns, rows=None) -> QpData:
    """The QP (30) in the stance forces only: ``H = 2 (As^T W As + W_f)``, ``g = 2 As^T W
    (b - x_ref)``, with ``As`` the stance columns of A (:func:`qp_kernel`).

    Args:
        R, b: (K, 12, 6), (12 K,) of :func:`~drake_qmpc.core.centroidal.prediction_factors`.
        feet_k: (K, n_feet, 3) contact points [m]; p0: (3,) the CoM [m].
        schedule: (n_feet, K) bool, True = stance.
        x_ref: (12 K,) the reference (:meth:`CentroidalMpcSolver.reference_vector`).
        state_weights: (12,) diagonal of W_k (the same for every k); force_weights: (3,)
            diagonal of one force's W_f.
        C, d: (m, n), (m,) constraint rows of the stance feet (:func:`constraint_rows`);
            rows: their nonzeros (:func:`~drake_qmpc.core.kkt.sparse_rows`), or None.
        columns: (n,) the stance columns' indices into f (:func:`stance_columns`).
    """
    H, g = qp_kernel(writable(R), writable(b), writable(feet_k), writable(p0),
                     writable(schedule, bool), writable(x_ref),
                     writable(state_weights), writable(force_weights))
    return QpData(H=H, g=g, C=C, d=d, columns=columns, rows=rows)


def qp_kernel(R, b, feet_k, p0, schedule, x_ref, w, w_f):
    """H (n, n) and g (n,) of :func:`assemble_qp`, from the factors, in the stance forces
    (k outer, foot, axis: :func:`stance_columns`).

    With ``A[k, j] = R_{k-j} B_j`` (``B_j`` the stance feet's ``[(r_i - p0)^; I]``), block
    (j1, j2) of ``As^T W As`` is ``B_j1^T M(j1, j2) B_j2`` with the (6, 6) ``M(j1, j2) =
    sum_{a=0}^{K-1-j1} R_a^T W R_{a+j1-j2}`` for j1 >= j2: a running sum over a for each
    lag j1 - j2, O(K^2) blocks in all. ``g_j = 2 B_j^T sum_{k>=j} R_{k-j}^T W (b_k -
    x_ref_k)``. H is exactly symmetric (each diagonal step block is ``X + X^T``).

    R's p and pdot rows (0:6) must be those of Eqs. (10)-(11), as every variant's are: zero
    but for ``R_d[i, 3 + i]`` and ``R_d[3 + i, 3 + i]``.
    """
    K, n_feet = R.shape[0], feet_k.shape[1]
    start = np.zeros(K + 1, dtype=np.int64)  # step j's stance forces: start[j]:start[j+1]
    for j in range(K):
        start[j + 1] = start[j]
        for i in range(n_feet):
            if schedule[i, j]:
                start[j + 1] += 1
    n_c = start[K]
    Bs = np.zeros((n_c, 6, 3))  # [(r_i - p0)^; I] of every stance force, in order
    for j in range(K):
        q = start[j]
        for i in range(n_feet):
            if schedule[i, j]:
                ax, ay, az = feet_k[j, i, 0] - p0[0], feet_k[j, i, 1] - p0[1], feet_k[j, i, 2] - p0[2]
                Bs[q, 0, 1], Bs[q, 0, 2], Bs[q, 1, 2] = -az, ay, -ax
                Bs[q, 1, 0], Bs[q, 2, 0], Bs[q, 2, 1] = az, -ay, ax
                Bs[q, 3, 0], Bs[q, 4, 1], Bs[q, 5, 2] = 1.0, 1.0, 1.0
                q += 1
    WR = np.empty((K, 12, 6))
    e = np.empty((K, 12))
    for k in range(K):
        for r in range(12):
            e[k, r] = w[r] * (b[12 * k + r] - x_ref[12 * k + r])
            for c in range(6):
                WR[k, r, c] = w[r] * R[k, r, c]
    H = np.zeros((3 * n_c, 3 * n_c))
    S = np.empty((6, 6))
    T = np.empty((6, 3))
    for lag in range(K):
        S[:] = 0.0
        for a in range(K - lag):
            # S += R_a^T W R_{a+lag}: the angular rows dense; the p and pdot rows respond
            # to F alone, by (d + 1/2) dt^2 / m and dt / m on the diagonal (Eqs. (10)-(11),
            # every variant).
            Ra, WRb = R[a], WR[a + lag]
            for r in range(6, 12):
                for p in range(6):
                    rp = Ra[r, p]
                    for q in range(6):
                        S[p, q] += rp * WRb[r, q]
            for i in range(3):
                S[3 + i, 3 + i] += (Ra[i, 3 + i] * WRb[i, 3 + i]
                                    + Ra[3 + i, 3 + i] * WRb[3 + i, 3 + i])
            j1 = K - 1 - a  # S is now M(j1, j1 - lag)
            j2 = j1 - lag
            for b2 in range(start[j2], start[j2 + 1]):
                # T = M [(r - p0)^; I]: row p is S[p, :3] x a + S[p, 3:], a = r - p0.
                a0, a1, a2 = Bs[b2, 2, 1], Bs[b2, 0, 2], Bs[b2, 1, 0]
                for p in range(6):
                    s0, s1, s2 = S[p, 0], S[p, 1], S[p, 2]
                    T[p, 0] = s1 * a2 - s2 * a1 + S[p, 3]
                    T[p, 1] = s2 * a0 - s0 * a2 + S[p, 4]
                    T[p, 2] = s0 * a1 - s1 * a0 + S[p, 5]
                for b1 in range(start[j1], start[j1 + 1]):
                    # X = [(r - p0)^; I]^T T: column q is T[:3, q] x a + T[3:, q].
                    c0, c1, c2 = Bs[b1, 2, 1], Bs[b1, 0, 2], Bs[b1, 1, 0]
                    for q in range(3):
                        t0, t1, t2 = T[0, q], T[1, q], T[2, q]
                        x0 = t1 * c2 - t2 * c1 + T[3, q]
                        x1 = t2 * c0 - t0 * c2 + T[4, q]
                        x2 = t0 * c1 - t1 * c0 + T[5, q]
                        i, k = 3 * b1, 3 * b2 + q
                        if lag > 0:
                            H[i, k], H[i + 1, k], H[i + 2, k] = 2.0 * x0, 2.0 * x1, 2.0 * x2
                            H[k, i], H[k, i + 1], H[k, i + 2] = 2.0 * x0, 2.0 * x1, 2.0 * x2
                        else:
                            H[i, k] += x0
                            H[i + 1, k] += x1
                            H[i + 2, k] += x2
                            H[k, i] += x0
                            H[k, i + 1] += x1
                            H[k, i + 2] += x2
    for q in range(n_c):
        for c in range(3):
            H[3 * q + c, 3 * q + c] += 2.0 * w_f[c]
    g = np.empty(3 * n_c)
    h = np.empty(6)
    for j in range(K):
        h[:] = 0.0
        for k in range(j, K):
            for c in range(6):
                s = 0.0
                for r in range(12):
                    s += R[k - j, r, c] * e[k, r]
                h[c] += s
        for q in range(start[j], start[j + 1]):
            for c in range(3):
                s = 0.0
                for r in range(6):
                    s += Bs[q, r, c] * h[r]
                g[3 * q + c] = 2.0 * s
    return H, g


def reference_kernel(p, v, R, w, R0):
    """x_k^ref = [p, pdot, log(R_ref_k R0^T), omega] for k = 1..K (Eq. (31)), (12 K,), and
    whether every input is finite.

    Args:
        p, v, w: (K, 3) reference positions [m], velocities [m/s], angular velocities
            [rad/s]; R: (K, 3, 3) reference orientations; R0: (3, 3) the current one.
    """
    K = p.shape[0]
    x = np.empty(12 * K)
    ok = True
    M = np.empty(9)
    for k in range(K):
        for i in range(3):
            x[12 * k + i] = p[k, i]
            x[12 * k + 3 + i] = v[k, i]
            x[12 * k + 9 + i] = w[k, i]
            ok = ok and math.isfinite(p[k, i]) and math.isfinite(v[k, i]) \
                and math.isfinite(w[k, i])
            for j in range(3):
                ok = ok and math.isfinite(R[k, i, j])
                M[3 * i + j] = (R[k, i, 0] * R0[j, 0] + R[k, i, 1] * R0[j, 1]
                                + R[k, i, 2] * R0[j, 2])
        th = log_so3_floats(M)
        x[12 * k + 6], x[12 * k + 7], x[12 * k + 8] = th[0], th[1], th[2]
    return x, ok


def com_state(p_WB, v_WB, R_WB, w_WB, com_B) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of a point fixed in the base (the CoM of the MPC's model) from
    the base's pose and twist: ``p_WC = p_WB + R_WB c_B``, ``v_WC = v_WB + w x (R_WB c_B)``.

    Args:
        p_WB, v_WB: (3,) base origin position [m] and velocity [m/s] in world.
        R_WB: (3, 3) base orientation; w_WB: (3,) angular velocity in world [rad/s].
        com_B: (3,) the point in the base frame [m].
    """
    p, v = com_shift_kernel(_stack(p_WB, (1, 3)), _stack(v_WB, (1, 3)),
                            _stack(R_WB, (1, 3, 3)), _stack(w_WB, (1, 3)), _stack(com_B, (3,)))
    return p[0], v[0]


def com_reference(reference: MpcReference, com_B) -> MpcReference:
    """The reference of a point fixed in the base (the CoM) from a reference of the base
    origin: :func:`com_state` at every step of the horizon."""
    K = len(reference.p)
    p, v = com_shift_kernel(_stack(reference.p, (K, 3)), _stack(reference.v, (K, 3)),
                            _stack(reference.R, (K, 3, 3)), _stack(reference.w, (K, 3)),
                            _stack(com_B, (3,)))
    return MpcReference(p=p, v=v, R=reference.R, w=reference.w)


def _stack(a, shape) -> np.ndarray:
    """``a`` as a float array of ``shape`` (a view where it can be: the kernel reads it,
    read-only or not)."""
    return np.asarray(a, dtype=float).reshape(shape)


def com_shift_kernel(p, v, R, w, c):
    """:func:`com_state` of n states at once: (n, 3) p, v, w and (n, 3, 3) R; (3,) c."""
    n = p.shape[0]
    p_out, v_out = np.empty((n, 3)), np.empty((n, 3))
    for k in range(n):
        r0 = R[k, 0, 0] * c[0] + R[k, 0, 1] * c[1] + R[k, 0, 2] * c[2]
        r1 = R[k, 1, 0] * c[0] + R[k, 1, 1] * c[1] + R[k, 1, 2] * c[2]
        r2 = R[k, 2, 0] * c[0] + R[k, 2, 1] * c[1] + R[k, 2, 2] * c[2]
        p_out[k, 0], p_out[k, 1], p_out[k, 2] = p[k, 0] + r0, p[k, 1] + r1, p[k, 2] + r2
        v_out[k, 0] = v[k, 0] + (w[k, 1] * r2 - w[k, 2] * r1)
        v_out[k, 1] = v[k, 1] + (w[k, 2] * r0 - w[k, 0] * r2)
        v_out[k, 2] = v[k, 2] + (w[k, 0] * r1 - w[k, 1] * r0)
    return p_out, v_out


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


# Reassociation and fused multiply-adds: the block products vectorize.
qp_kernel = njit(qp_kernel, fastmath={"reassoc", "contract"})
reference_kernel = njit(reference_kernel)
com_shift_kernel = njit(com_shift_kernel)
