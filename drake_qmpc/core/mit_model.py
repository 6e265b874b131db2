"""MIT Cheetah-Software's convex MPC model, as its code builds it (the ``mit`` variant).

A reimplementation (nothing copied) of ``user/MIT_Controller/Controllers/convexMPC/`` in
github.com/mit-biomimetics/Cheetah-Software:

- ``SolverMPC.cpp`` ``solve_mpc``: the state is ``x = [rpy, p, omega, v, g]`` (13 numbers
  there: roll, pitch, yaw, CoM position, world angular velocity, CoM velocity, and the
  scalar ``g = -9.8`` that drives ``v_z``). ``I_world = R_yaw I_body R_yaw^T`` with
  ``R_yaw`` built from the yaw alone (``RobotState::set``).
- ``SolverMPC.cpp`` ``ct_ss_mats``: the continuous model ``xdot = A x + B f``:
  ``rpy_dot = R_yaw^T omega``, ``pdot = v``, ``vdot_z += g``, and per foot i
  ``omega_dot += I_world^-1 r_i^ f_i``, ``vdot += f_i / m``, with ``r_i`` the foot relative
  to the CoM at the time of the solve (``ConvexMPCLocomotion::solveDenseMPC``: ``r = pFoot
  - position``), held over the horizon.
- ``SolverMPC.cpp`` ``c2qp``: zero-order hold, ``exp(dt [[A, B], [0, 0]]) = [[Adt, Bdt],
  [0, I]]``, and the condensed prediction ``x_{r+1} = Adt^{r+1} x_0 + sum_{c<=r} Adt^{r-c}
  Bdt f_c``.

Where this differs from MIT's code (and why):

- Gravity is a 3-vector state ``g`` (15 states, not 13), so that any ``gravity=`` is
  honoured; with ``g = (0, 0, -9.81)`` the model is MIT's (its 13th state is ``g_z``).
- MIT's ``x_drag`` term (``A(11, 9)``, an adaptive z-velocity compensation fed by
  ``cmpc_x_drag``) is left out: it is a tuning aid of its locomotion controller, not part
  of the model (it is zero unless that parameter is set).
- The inputs may change contact points per step (footholds planned inside the horizon,
  ``feet`` of shape (K, n, 3)): the step j's input matrix is ``B(r_j)``. MIT holds the
  current feet over the whole horizon; with one set of feet this is the same.
- The matrix exponential is exact without ``expm``'s Pade approximation: ``A`` is
  nilpotent (``A^3 = 0``: omega -> rpy, g -> v -> p) and ``A^2 B = 0``, so the series of
  ``exp(dt M)``, ``M = [[A, B], [0, 0]]``, ends after three terms (:func:`discretize`).
  The 100 Hz path (:func:`response_blocks`) uses that series in closed form, and the
  powers ``Adt^d`` likewise (MIT's ``powerMats``); the tests compare both with
  ``scipy.linalg.expm`` of MIT's 13-state model.

How it differs from the paper's description of the convex MPC (the ``convex`` variant of
:mod:`drake_qmpc.core.centroidal`, Sec. III and ref. [36]): the attitude coordinates are
roll, pitch and yaw with ``rpy_dot = R_yaw^T omega`` (exact at zero roll and pitch), not
the rotation vector of ``R_k R_0^T`` with ``theta_dot = omega``; the cost is on the rpy
error (the reference is given in rpy, as MIT's ``trajAll`` is); and gravity is a state.
The zero-order-hold integration of forces is the same as the paper's (9)-(11), (18),
(21): for piecewise-constant inputs both are exact.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.linalg import expm

#: Indices of MIT's state x = [rpy, p, omega, v, g] (here g is a 3-vector).
RPY, POS, OMEGA, VEL, GRAV = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12),
                              slice(12, 15))
MIT_STATE_DIM = 15
#: Rows of MIT's state in this project's layout x_k = [p, pdot, Theta, omega].
TO_LAYOUT = np.array([3, 4, 5, 9, 10, 11, 0, 1, 2, 6, 7, 8])
TO_LAYOUT.setflags(write=False)


def rpy_of(R: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw of rotations ``R = Rz(yaw) Ry(pitch) Rx(roll)``, (..., 3) [rad].

    As MIT's ``quat_to_rpy`` (SolverMPC.cpp), from the matrix instead of the quaternion:
    ``pitch = asin(-R_20)`` (clipped to [-1, 1]; MIT clips at 0.99999 on one side),
    ``roll = atan2(R_21, R_22)``, ``yaw = atan2(R_10, R_00)`` in (-pi, pi].

    Args:
        R: (..., 3, 3) rotation matrices.
    """
    R = np.asarray(R, dtype=float)
    out = np.empty(R.shape[:-2] + (3,))
    out[..., 0] = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    out[..., 1] = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    out[..., 2] = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return out


def rpy_of_one(R: np.ndarray) -> np.ndarray:
    """:func:`rpy_of` of one (3, 3) rotation, on floats (it runs in the 100 Hz MPC)."""
    (r00, _, _), (r10, _, _), (r20, r21, r22) = R.tolist()
    return np.array([math.atan2(r21, r22), math.asin(min(1.0, max(-1.0, -r20))),
                     math.atan2(r10, r00)])


def yaw_rotation(yaw: float) -> np.ndarray:
    """MIT's ``R_yaw`` (RobotState::set): the rotation by ``yaw`` about world z."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def continuous_model(mass: float, inertia_body: np.ndarray, yaw: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """MIT's continuous model (``ct_ss_mats``) in the per-step inputs ``u = [tau, F]``.

    ``xdot = A x + B u`` with x = [rpy, p, omega, v, g] (15) and u = [tau, F] (6): tau the
    moment ``sum_i r_i^ f_i`` about the CoM, F the force sum. MIT's per-foot input matrix
    is ``B @ [[r_1^ .. r_n^], [I .. I]]``.

    Returns:
        A: (15, 15); B: (15, 6).
    """
    R_yaw = yaw_rotation(yaw)
    I_world = R_yaw @ inertia_body @ R_yaw.T  # solve_mpc: I_world = R_yaw I_body R_yaw^T
    A = np.zeros((MIT_STATE_DIM, MIT_STATE_DIM))
    A[RPY, OMEGA] = R_yaw.T  # rpy_dot = R_yaw^T omega
    A[POS, VEL] = np.eye(3)  # pdot = v
    A[VEL, GRAV] = np.eye(3)  # vdot = g + F / m (MIT: A(11, 12) = 1, g scalar)
    B = np.zeros((MIT_STATE_DIM, 6))
    B[OMEGA, 0:3] = np.linalg.inv(I_world)  # omega_dot = I_world^-1 tau (cross_mat)
    B[VEL, 3:6] = np.eye(3) / mass
    return A, B


def discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order hold by the matrix exponential (MIT's ``c2qp``):
    ``exp(dt [[A, B], [0, 0]]) = [[Adt, Bdt], [0, I]]``.

    Exact for a nilpotent augmented matrix (MIT's always is): the series is summed until
    its term vanishes; otherwise ``scipy.linalg.expm``.

    Returns:
        Adt: (n, n); Bdt: (n, m).
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A, B
    M *= dt
    E = np.eye(n + m)
    term = np.eye(n + m)
    for j in range(1, n + m + 1):
        term = term @ M / j
        if not term.any():
            break
        E += term
    else:  # pragma: no cover (not nilpotent: not MIT's model)
        E = expm(M)
    return E[:n, :n], E[:n, n:]


@lru_cache(maxsize=64)
def _templates(K: int, dt: float, mass: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """What depends only on (K, dt, m): the (K, 12, 6) responses with the p and v rows
    filled, ``(d + 1/2) dt^2`` as (K, 1, 1) for lags d = 0..K-1, and ``k dt`` as (K, 1)
    for k = 1..K."""
    d = np.arange(K, dtype=float)
    half, t = (d + 0.5) * dt * dt, (d + 1.0) * dt
    R = np.zeros((K, 12, 6))
    i3 = np.arange(3)
    R[:, i3, 3 + i3] = half[:, None] / mass
    R[:, 3 + i3, 3 + i3] = dt / mass
    for a in (R, half, t):
        a.setflags(write=False)
    return R, half[:, None, None], t[:, None]


def response_blocks(mass: float, inertia_body_inv: np.ndarray, yaw: float, dt: float,
                    K: int, rpy0: np.ndarray, p0: np.ndarray, w0: np.ndarray,
                    v0: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The condensed prediction of ``c2qp`` in this project's layout, in closed form.

    ``exp(dt M)``, ``M = [[A, B], [0, 0]]`` of :func:`continuous_model`, is its series up
    to ``M^2`` (``M^3 = 0``: ``A^3 = 0``, ``A^2 B = 0``), so ``Bdt = dt B + dt^2 / 2 A B``
    and ``Adt^d = I + d dt A + (d dt)^2 / 2 A^2``. Hence ``Adt^d Bdt = Bdt + d dt A Bdt``:
    the input u_j = [tau_j, F_j] moves x_{j+1+d} by ``omega: dt I_world^-1 tau``, ``rpy:
    (d + 1/2) dt^2 R_yaw^T I_world^-1 tau``, ``v: dt F / m``, ``p: (d + 1/2) dt^2 F / m``;
    and the free motion ``Adt^k x_0`` (t = k dt) is ``rpy_0 + t R_yaw^T omega_0``,
    ``p_0 + t v_0 + t^2 / 2 g``, ``omega_0``, ``v_0 + t g``. (The tests check this against
    :func:`discretize` and ``scipy.linalg.expm`` of MIT's 13-state model.)

    Args:
        inertia_body_inv: (3, 3) ``I_body^-1`` (``I_world^-1 = R_yaw I_body^-1 R_yaw^T``).
        rpy0, p0, w0, v0, g: (3,) each, MIT's x_0 (``solve_mpc``: ``x_0 << rpy, p, w, v,
            g``) with w0 in world and p0, v0 of the CoM.

    Returns:
        R: (K, 12, 6), ``R[d] = (Adt^d Bdt)[TO_LAYOUT]``: the response of x_{j+1+d} to
            u_j (``B_qp``'s blocks, per input instead of per foot).
        free: (K, 12), ``(Adt^k x_0)[TO_LAYOUT]`` for k = 1..K (``A_qp x_0``).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    R_yaw = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    rate = inertia_body_inv @ R_yaw.T  # R_yaw^T I_world^-1
    template, half, t = _templates(K, dt, mass)
    R = template.copy()
    R[:, 6:9, 0:3] = half * rate
    R[:, 9:12, 0:3] = dt * (R_yaw @ rate)  # I_world^-1 = R_yaw I_body^-1 R_yaw^T
    free = np.empty((K, 12))
    free[:, 0:3] = p0 + t * v0 + (0.5 * t * t) * g
    free[:, 3:6] = v0 + t * g
    free[:, 6:9] = rpy0 + t * (R_yaw.T @ w0)
    free[:, 9:12] = w0
    return R, free
