"""Condensed prediction matrices of the linearized centroidal dynamics (Section III-A).

``X = A f + b`` predicts the states ``x_k = [p_k, pdot_k, dtheta_k, omega_k]`` for
k = 1..K from the stacked contact forces ``f`` of steps k = 0..K-1, for two
linearizations:

- ``"proposed"``: the paper's model. Linear motion by Eqs. (9)-(11); angular motion by
  Eqs. (12)-(29): ``I_0 = R_0 I_B R_0^T``, forward Euler (18), (21), and the recursion
  (26) for ``wdot_k`` that keeps ``m g^ dp_k``, ``Q dw_k``, ``-P dtheta_k`` and
  ``w0^ I_0 w0`` of (24)-(25).
- ``"convex"``: the MIT convex MPC baseline (the paper's ref. [36]) as the paper
  describes it: ``I_0`` from the yaw of ``R_0`` only and ``I_0 wdot_k = sum_i (r_i -
  p_0)^ f_{i,k}``, with the same (9)-(11), (18), (21) for the rest.
- ``"mit"``: MIT Cheetah-Software's convex MPC as its code builds it
  (:mod:`drake_qmpc.core.mit_model`): state [rpy, p, omega, v, g], ``rpy_dot = R_yaw^T
  omega``, zero-order hold by the matrix exponential. Its ``x_k`` carries the predicted
  roll, pitch, yaw ``Theta_k`` in place of ``dtheta_k``.

The prediction is linear time-invariant in the per-step inputs ``u_j = [tau_j, F_j]``
(the moment ``sum_i (r_i - p0)^ f_ij`` and the force sum ``sum_i f_ij``): ``x_{j+1+d}``
responds to ``u_j`` through one (12, 6) block ``R_d`` for every ``j``, so ``A[k, j] =
R_{k-j} B_j`` with ``B_j`` the per-step map from ``f_j`` to ``u_j``
(:func:`prediction_factors` gives the ``R_d`` and the free response; the MPC assembles its
QP from them without forming A). The recursion (26) is solved once, by forward
substitution over the K steps, for the six unit inputs and the free response together.
The 100 Hz path is a compiled kernel (:mod:`drake_qmpc.core.jit`); :func:`condensed_matrix`
gathers A itself, in numpy, for the callers that want it.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.jit import jitable, njit, writable
from drake_qmpc.core.mit_model import response_blocks, rpy_of_one

VARIANTS = ("proposed", "convex", "mit")
STATE_DIM = 12  # [p, pdot, dtheta, omega] (mit: [p, pdot, rpy, omega])


@lru_cache(maxsize=64)
def _lags(horizon: int) -> np.ndarray:
    """(K, K) lag indices of the block-Toeplitz A of a horizon K: ``lag[k, j] = k - j``
    for k >= j and K (a zero block) otherwise; row k is x_{k+1}, column j the force of
    step j."""
    k = np.arange(horizon)[:, None]
    j = np.arange(horizon)[None, :]
    lag = np.where(k >= j, k - j, horizon)
    lag.setflags(write=False)
    return lag


def _as_finite(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return arr


@jitable
def yaw_only_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation about world z with the yaw of ``R`` (zero roll and pitch), as [36] assumes."""
    yaw = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.zeros((3, 3))
    out[0, 0], out[0, 1], out[1, 0], out[1, 1], out[2, 2] = c, -s, s, c, 1.0
    return out


@jitable
def _hat3(v) -> np.ndarray:
    """hat(v) (3, 3), inside a kernel (:func:`drake_qmpc.core.so3.hat` in numpy)."""
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2], out[1, 2] = -v[2], v[1], -v[0]
    out[1, 0], out[2, 0], out[2, 1] = v[2], -v[1], v[0]
    return out


@jitable
def _mm3(A, B) -> np.ndarray:
    """``A @ B`` of (3, 3) matrices (B may have more columns), in loops."""
    out = np.zeros((3, B.shape[1]))
    for r in range(3):
        for c in range(B.shape[1]):
            out[r, c] = A[r, 0] * B[0, c] + A[r, 1] * B[1, c] + A[r, 2] * B[2, c]
    return out


@jitable
def _mv3(A, v) -> np.ndarray:
    """``A @ v`` of a (3, 3) matrix and a 3-vector, in loops."""
    out = np.zeros(3)
    for r in range(3):
        out[r] = A[r, 0] * v[0] + A[r, 1] * v[1] + A[r, 2] * v[2]
    return out


@jitable
def _rotated(Rr, I) -> np.ndarray:
    """``Rr I Rr^T``, symmetrized (Eq. (2): a body inertia in world)."""
    X = _mm3(_mm3(Rr, I), Rr.T.copy())
    return 0.5 * (X + X.T)


def coupling_matrices(I0: np.ndarray, w0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Q and P of Eq. (23): the linear part of the gyroscopic term ``w^ I w``.

    ``Q = w0^ I_0 - (I_0 w0)^`` and ``P = w0^ Q^T``, so that to first order
    ``w_k^ I_k w_k ~= w0^ I_0 w0 + Q dw_k - P dtheta_k``. Both vanish when w0 = 0.

    Args:
        I0: (3, 3) world-frame inertia at k = 0 [kg m^2].
        w0: (3,) w_WB_W at k = 0 [rad/s].
    """
    return _coupling(np.asarray(I0, dtype=float), np.asarray(w0, dtype=float))


@jitable
def _coupling(I0: np.ndarray, w0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`coupling_matrices`, the formula the prediction kernel compiles."""
    w_hat = _hat3(w0)
    Q = _mm3(w_hat, I0) - _hat3(_mv3(I0, w0))
    return Q, _mm3(w_hat, Q.T.copy())


def prediction_matrices(
    mass: float,
    inertia_body,
    p0,
    v0,
    R0,
    w0,
    feet,
    dt: float,
    horizon: int,
    variant: str = "proposed",
    gravity=GRAVITY_W,
) -> tuple[np.ndarray, np.ndarray]:
    """Condensed linear prediction ``X = A f + b`` over the MPC horizon.

    Args:
        mass: robot mass m [kg], > 0.
        inertia_body: (3, 3) inertia I_B about the CoM in the base frame [kg m^2],
            symmetric positive definite.
        p0: (3,) CoM position in world [m].
        v0: (3,) CoM velocity in world [m/s].
        R0: (3, 3) base orientation R_WB.
        w0: (3,) base angular velocity expressed in world w_WB_W [rad/s].
        feet: (n_feet, 3) world contact points r_i [m], held over the horizon as the
            paper does, or (K, n_feet, 3), one set per step k = 0..K-1 (footholds planned
            inside the horizon).
        dt: time step Delta T [s], > 0.
        horizon: number of predicted steps K >= 1.
        variant: ``"proposed"`` (the paper's Eqs. (9)-(29)), ``"convex"`` ([36] as the
            paper describes it) or ``"mit"`` (MIT's code, :mod:`drake_qmpc.core.mit_model`).
        gravity: (3,) gravitational acceleration g in world [m/s^2].

    Returns:
        A: (12 K, 3 n_feet K) mapping f (stacked f[k, i, :], k outer, i inner) to X.
        b: (12 K,) the prediction with zero contact forces.
        X stacks x_k = [p_k, pdot_k, dtheta_k, omega_k] for k = 1..K, with dtheta_k the
        exponential coordinates of R_k R_0^T, Eq. (16)-(17); for ``"mit"``, x_k = [p_k,
        pdot_k, Theta_k, omega_k] with Theta_k the predicted roll, pitch, yaw (R = Rz(yaw)
        Ry(pitch) Rx(roll)), starting from those of R_0.

    Raises:
        ValueError: unknown variant, wrong shapes, non-finite inputs, non-positive mass,
            dt or horizon, or an inertia that is not symmetric positive definite.
    """
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    if not isinstance(horizon, (int, np.integer)) or isinstance(horizon, bool) or horizon < 1:
        raise ValueError(f"horizon must be a positive integer, got {horizon!r}")
    K = int(horizon)
    mass = float(mass)
    if not np.isfinite(mass) or mass <= 0.0:
        raise ValueError(f"mass must be positive and finite, got {mass}")
    dt = float(dt)
    if not np.isfinite(dt) or dt <= 0.0:
        raise ValueError(f"dt must be positive and finite, got {dt}")
    I_B = check_inertia(inertia_body)
    p0 = _as_finite("p0", p0, (3,))
    v0 = _as_finite("v0", v0, (3,))
    R0 = _as_finite("R0", R0, (3, 3))
    if not is_rotation(R0):
        raise ValueError("R0 must be a rotation matrix")
    w0 = _as_finite("w0", w0, (3,))
    g = _as_finite("gravity", gravity, (3,))
    feet_k = _feet_per_step(feet, K)
    R, b = prediction_factors(mass, I_B, p0, v0, R0, w0, dt, K, variant, g)
    return condensed_matrix(R, feet_k - p0), b


def check_inertia(inertia_body) -> np.ndarray:
    """``inertia_body`` as a (3, 3) array; ValueError unless symmetric positive definite."""
    I_B = _as_finite("inertia_body", inertia_body, (3, 3))
    # The tolerances of np.allclose(I_B, I_B.T, atol=...), without its overhead.
    atol = 1e-9 * max(1.0, float(np.abs(I_B).max()))
    if not np.all(np.abs(I_B - I_B.T) <= atol + 1e-5 * np.abs(I_B.T)):
        raise ValueError("inertia_body must be symmetric")
    try:
        np.linalg.cholesky(I_B)
    except np.linalg.LinAlgError:
        raise ValueError("inertia_body must be positive definite") from None
    return I_B


@jitable
def is_rotation(R: np.ndarray) -> bool:
    """True if the (3, 3) ``R`` is orthonormal (to 1e-6, as ``np.allclose(R^T R, I,
    atol=1e-6)``) with determinant > 0; False for NaN."""
    for i in range(3):
        for j in range(3):
            s = R[0, i] * R[0, j] + R[1, i] * R[1, j] + R[2, i] * R[2, j]
            if i == j:
                if not abs(s - 1.0) <= 1e-6 + 1e-5:
                    return False
            elif not abs(s) <= 1e-6:
                return False
    return (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
            - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
            + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0])) > 0.0


def _feet_per_step(feet, K: int) -> np.ndarray:
    feet = np.asarray(feet, dtype=float)
    if feet.ndim == 2 and feet.shape[1] == 3:
        feet_k = np.broadcast_to(feet, (K, feet.shape[0], 3))
    elif feet.ndim == 3 and feet.shape[0] == K and feet.shape[2] == 3:
        feet_k = feet
    else:
        raise ValueError(
            f"feet must have shape (n_feet, 3) or ({K}, n_feet, 3), got {feet.shape}"
        )
    if feet_k.shape[1] < 1:
        raise ValueError("feet must hold at least one contact point")
    if not np.all(np.isfinite(feet)):
        raise ValueError("feet contains non-finite values")
    return feet_k


def prediction_factors(mass: float, I_B: np.ndarray, p0: np.ndarray, v0: np.ndarray,
                       R0: np.ndarray, w0: np.ndarray, dt: float, K: int, variant: str,
                       g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The factors of :func:`prediction_matrices`, for inputs it has already checked.

    Args:
        As in :func:`prediction_matrices`, as float arrays of the right shapes (the feet
        do not enter: they are in the input maps ``B_j``).

    Returns:
        R: (K, 12, 6), ``R[d]`` the response of x_{j+1+d} to the step input u_j = [tau_j,
            F_j] (the same for every j). :func:`condensed_matrix` builds A from it.
        b: (12 K,) the prediction with zero contact forces.
    """
    if variant == "mit":
        # MIT's c2qp: the per-input responses Adt^d Bdt and the free motion Adt^k x_0.
        rpy0 = rpy_of_one(R0)
        R, free = response_blocks(mass, _inverse(I_B), float(rpy0[2]), dt, K, rpy0, p0,
                                  w0=w0, v0=v0, g=g)
        return R, free.reshape(-1)
    return _responses_kernel(float(mass), writable(I_B), _inverse(I_B), writable(p0),
                             writable(v0), writable(R0), writable(w0), writable(g),
                             float(dt), int(K), variant == "proposed")


def _responses_kernel(mass, I_B, I_B_inv, p0, v0, R0, w0, g, dt, K, proposed):
    """:func:`prediction_factors` of the ``proposed`` (True) or ``convex`` variant.

    Linear motion by Eqs. (9)-(11): ``p`` responds to F_j by ``(d + 1/2) dt^2 / m``,
    ``pdot`` by ``dt / m``; the free motion is ``p0 + t v0 + t^2 / 2 g``, ``v0 + t g``
    (t = k dt), with ``dtheta = t w0`` and ``omega = w0`` before the angular response.
    """
    R = np.zeros((K, STATE_DIM, 6))
    b = np.empty((K, STATE_DIM))
    for d in range(K):
        t = (d + 1.0) * dt
        for i in range(3):
            R[d, i, 3 + i] = dt * dt / mass * (d + 0.5)
            R[d, 3 + i, 3 + i] = dt / mass
            b[d, i] = p0[i] + t * v0[i] + 0.5 * t * t * g[i]
            b[d, 3 + i] = v0[i] + t * g[i]
            b[d, 6 + i] = t * w0[i]
            b[d, 9 + i] = w0[i]
    # Eq. (2) at k = 0 (yaw only for [36]); I_0^-1 = R I_B^-1 R^T.
    Rr = R0.copy() if proposed else yaw_only_rotation(R0)
    I0_inv = _rotated(Rr, I_B_inv)
    if proposed:
        _proposed_angular(R, b, _rotated(Rr, I_B), I0_inv, w0, v0, g, mass, dt, K)
    else:
        # [36]: I_0 wdot_j = sum_i (r_i - p0)^ f_ij, no coupling, no gyroscopic term.
        for d in range(K):
            for r in range(3):
                for c in range(3):
                    R[d, 6 + r, c] = (d + 0.5) * dt * dt * I0_inv[r, c]
                    R[d, 9 + r, c] = dt * I0_inv[r, c]
    return R, b.reshape(-1)


@jitable
def _proposed_angular(R, b, I0, I0_inv, w0, v0, g, mass, dt, K):
    """The paper's angular motion, Eqs. (18)-(29): fills the dtheta and omega rows of the
    responses ``R`` (K, 12, 6) and adds their free parts to ``b`` (K, 12), in place.

    Eq. (25) solved for I_0 wdot_k, i.e. Eq. (26):
    ``I_0 wdot_k = M_k f_k - m g^ dp_k - Q dw_k + P dtheta_k - w0^ I_0 w0``, with
    ``dw_k = dt sum_{j<k} wdot_j`` and ``dtheta_k = dt^2 sum_{j<k}(k-j-1/2) wdot_j +
    k dt w0``, Eqs. (19), (21). Stacking k = 0..K-1 gives ``W = L W + E`` with L strictly
    block-lower-triangular Toeplitz, ``L_l = dt^2 (l - 1/2) I0^-1 P - dt I0^-1 Q``: forward
    substitution, ``W_k = E_k + sum_{l=1..k} L_l W_{k-l}``, for the seven columns of W_k:
    the unit moment tau_0, the unit force sum F_0 and the free motion (f = 0).
    """
    Q, P = _coupling(I0, w0)  # Eq. (23)
    I0_w0 = _mv3(I0, w0)
    gyro = _mv3(_hat3(w0), I0_w0)  # w0^ I_0 w0
    IP, IQ = _mm3(I0_inv, P), _mm3(I0_inv, Q)
    g_hat = _hat3(g)
    IG = _mm3(I0_inv, g_hat)
    # Free motion (f = 0): dp_k = k dt v0 + dt^2 k^2 / 2 g, Eqs. (9)-(11), so
    # -m g^ dp_k = -k dt m g^ v0 (g^ g = 0), and (26) reads, times I_0,
    # I_0 wdot_k = k dt (P w0 - m g^ v0) - w0^ I_0 w0 + (the L W terms).
    drive = _mv3(P, w0) - mass * _mv3(g_hat, v0)
    ramp = _mv3(I0_inv, dt * drive)
    I_gyro = _mv3(I0_inv, gyro)
    L = np.zeros((K, 3, 3))
    for l in range(1, K):
        for r in range(3):
            for c in range(3):
                L[l, r, c] = dt * dt * (l - 0.5) * IP[r, c] - dt * IQ[r, c]
    W = np.zeros((K, 3, 7))
    for k in range(K):
        for r in range(3):
            for c in range(3):
                if k == 0:
                    W[0, r, c] = I0_inv[r, c]  # unit moment tau_0
                else:
                    # Unit force sum F_0: dp_l = dt^2/m (l - 1/2) F_0 for l >= 1 enters
                    # (26) through -m g^ dp_l.
                    W[k, r, 3 + c] = -(dt * dt * (k - 0.5)) * IG[r, c]
            W[k, r, 6] = k * ramp[r] - I_gyro[r]
        for l in range(1, k + 1):
            for r in range(3):
                l0, l1, l2 = L[l, r, 0], L[l, r, 1], L[l, r, 2]
                for c in range(7):
                    W[k, r, c] += l0 * W[k - l, 0, c] + l1 * W[k - l, 1, c] + l2 * W[k - l, 2, c]
    # Eqs. (18)/(28) and (21)/(29) at lags d = 0..K-1: omega = dt S_d and dtheta = dt^2
    # T_d, with S_d = sum_{j<=d} W_j and T_d = sum_{j<=d} (d - j + 1/2) W_j.
    S = np.zeros((3, 7))
    T = np.zeros((3, 7))
    for d in range(K):
        for r in range(3):
            for c in range(7):
                T[r, c] += S[r, c] + 0.5 * W[d, r, c]
                S[r, c] += W[d, r, c]
            for c in range(6):
                R[d, 6 + r, c] = dt * dt * T[r, c]
                R[d, 9 + r, c] = dt * S[r, c]
            b[d, 6 + r] += dt * dt * T[r, 6]
            b[d, 9 + r] += dt * S[r, 6]


def valid_state_kernel(p0, v0, R0, w0, feet_k) -> bool:
    """True if the state and the contact points (K, n_feet, 3) are finite and R0 is a
    rotation (:func:`prediction_matrices`' checks of their values, for the 100 Hz path)."""
    for i in range(3):
        if not (math.isfinite(p0[i]) and math.isfinite(v0[i]) and math.isfinite(w0[i])):
            return False
        for j in range(3):
            if not math.isfinite(R0[i, j]):
                return False
    for x in feet_k.flat:
        if not math.isfinite(x):
            return False
    return is_rotation(R0)


def input_maps(arms: np.ndarray) -> np.ndarray:
    """The per-step maps ``B_j`` from the forces f_j to u_j = [tau_j, F_j]: ``[(r_1 -
    p0)^ .. (r_n - p0)^; I .. I]``.

    Args:
        arms: (K, n_feet, 3) the lever arms ``r_i - p0`` [m].

    Returns:
        (K, 6, 3 n_feet).
    """
    K, n_feet = arms.shape[:2]
    B = np.zeros((K, 6, n_feet, 3))
    B[:, 3:6] = np.eye(3)[:, None, :]  # force sums
    B[:, 0:3] = _hats(arms)
    return B.reshape(K, 6, 3 * n_feet)


def _hats(arms: np.ndarray) -> np.ndarray:
    """hat(arms[j, i]) as (K, 3, n_feet, 3): row r of foot i's block."""
    out = np.zeros(arms.shape[:2] + (3, 3))
    x, y, z = arms[..., 0], arms[..., 1], arms[..., 2]
    out[..., 0, 1], out[..., 0, 2], out[..., 1, 2] = -z, y, -x
    out[..., 1, 0], out[..., 2, 0], out[..., 2, 1] = z, -y, x
    return out.transpose(0, 2, 1, 3)


def condensed_matrix(R: np.ndarray, arms: np.ndarray, columns: np.ndarray | None = None
                     ) -> np.ndarray:
    """A, or its ``columns``, from the responses of :func:`prediction_factors`:
    ``A[k, j] = R_{k-j} B_j`` for k >= j, zero above (x_{k+1} does not see f_j, j > k).

    Args:
        R: (K, 12, 6) from :func:`prediction_factors`.
        arms: (K, n_feet, 3) lever arms ``r_i - p0`` [m] (:func:`input_maps`).
        columns: (n,) column indices into A (e.g. the stance forces), or None for all.

    Returns:
        (12 K, 3 n_feet K) A, or (12 K, n) A[:, columns].
    """
    K = R.shape[0]
    B = input_maps(arms)
    nu = B.shape[2]
    padded = np.zeros((K + 1, STATE_DIM, 6))
    padded[:K] = R
    RB = np.matmul(padded.reshape((K + 1) * STATE_DIM, 6), B)  # (K, (K+1) 12, nu)
    index = _gather_index(K, nu)
    if columns is not None:
        index = index[:, columns]
    return np.take(RB, index)


def predicted_states_kernel(R, b, feet_k, p0, forces):
    """``X = A f + b`` as (K, 12) from the factors, without A: ``x_{k+1} = b_k + sum_{j<=k}
    R_{k-j} u_j`` with ``u_j = [sum_i (r_i - p0)^ f_ij, sum_i f_ij]``.

    Args:
        R, b: of :func:`prediction_factors`; feet_k: (K, n_feet, 3) contact points [m];
        p0: (3,) [m]; forces: (K, n_feet, 3) [N].
    """
    K, n_feet = feet_k.shape[0], feet_k.shape[1]
    u = np.zeros((K, 6))
    for j in range(K):
        for i in range(n_feet):
            ax, ay, az = feet_k[j, i, 0] - p0[0], feet_k[j, i, 1] - p0[1], feet_k[j, i, 2] - p0[2]
            fx, fy, fz = forces[j, i, 0], forces[j, i, 1], forces[j, i, 2]
            u[j, 0] += ay * fz - az * fy
            u[j, 1] += az * fx - ax * fz
            u[j, 2] += ax * fy - ay * fx
            u[j, 3] += fx
            u[j, 4] += fy
            u[j, 5] += fz
    X = b.reshape(K, STATE_DIM).copy()
    for k in range(K):
        for j in range(k + 1):
            for r in range(STATE_DIM):
                s = 0.0
                for c in range(6):
                    s += R[k - j, r, c] * u[j, c]
                X[k, r] += s
    return X


@lru_cache(maxsize=64)
def _gather_index(K: int, nu: int) -> np.ndarray:
    """(12 K, nu K) flat indices into RB with A[12 k + r, nu j + c] = RB[j, 12 lag + r, c]."""
    lag = _lags(K)
    k, r, j, c = np.meshgrid(np.arange(K), np.arange(STATE_DIM), np.arange(K), np.arange(nu),
                             indexing="ij")
    index = (j * (K + 1) * STATE_DIM + lag[k, j] * STATE_DIM + r) * nu + c
    index = index.reshape(STATE_DIM * K, nu * K)
    index.setflags(write=False)
    return index


_INVERSES: dict[bytes, np.ndarray] = {}


def _inverse(I_B: np.ndarray) -> np.ndarray:
    """inv(I_B), remembered: the body inertia of a robot does not change."""
    key = I_B.tobytes()
    inv = _INVERSES.get(key)
    if inv is None:
        if len(_INVERSES) > 64:
            _INVERSES.clear()
        inv = _INVERSES[key] = np.linalg.inv(I_B)
    return inv


def unpack_states(X: np.ndarray, horizon: int) -> dict[str, np.ndarray]:
    """Split a stacked prediction X (12 K,) into (K, 3) arrays p, v, dtheta, omega (for
    the ``mit`` variant, ``dtheta`` holds roll, pitch, yaw)."""
    Xk = np.asarray(X, dtype=float).reshape(horizon, 4, 3)
    return {"p": Xk[:, 0], "v": Xk[:, 1], "dtheta": Xk[:, 2], "omega": Xk[:, 3]}


_responses_kernel = njit(_responses_kernel)
valid_state_kernel = njit(valid_state_kernel)
predicted_states_kernel = njit(predicted_states_kernel)
