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

Pure numpy: no Python loop over the horizon except one triangular solve that realizes
the recursion (26) for all k at once.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg import solve_triangular

from drake_qmpc.core.so3 import hat, rot_z

VARIANTS = ("proposed", "convex")
STATE_DIM = 12  # [p, pdot, dtheta, omega]


@lru_cache(maxsize=64)
def _horizon_weights(horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Integration weights of Eqs. (10)/(11) and (19)/(21) for rows k = 0..K.

    Returns:
        S: (K+1, K) with S[k, j] = 1 for j < k (sum of accelerations, Eqs. (10), (19)).
        C: (K+1, K) with C[k, j] = k - j - 1/2 for j < k (Eqs. (11), (21)).
    """
    k = np.arange(horizon + 1)[:, None]
    j = np.arange(horizon)[None, :]
    lower = (j < k).astype(float)
    S = lower
    C = (k - j - 0.5) * lower
    S.setflags(write=False)
    C.setflags(write=False)
    return S, C


def _as_finite(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains non-finite values")
    return arr


def yaw_only_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation about world z with the yaw of ``R`` (zero roll and pitch), as [36] assumes."""
    yaw = np.arctan2(R[1, 0], R[0, 0])
    return rot_z(yaw)


def coupling_matrices(I0: np.ndarray, w0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Q and P of Eq. (23): the linear part of the gyroscopic term ``w^ I w``.

    ``Q = w0^ I_0 - (I_0 w0)^`` and ``P = w0^ Q^T``, so that to first order
    ``w_k^ I_k w_k ~= w0^ I_0 w0 + Q dw_k - P dtheta_k``. Both vanish when w0 = 0.

    Args:
        I0: (3, 3) world-frame inertia at k = 0 [kg m^2].
        w0: (3,) w_WB_W at k = 0 [rad/s].
    """
    w_hat = hat(w0)
    Q = w_hat @ I0 - hat(I0 @ w0)
    return Q, w_hat @ Q.T


def omitted_inertia_term(I0: np.ndarray, dtheta: np.ndarray, wdot: np.ndarray) -> np.ndarray:
    """The term ``(dtheta^ I_0 - I_0 dtheta^) wdot`` that (23) drops to reach (24).

    It is the only product of two unknowns in (23); it vanishes when I_x = I_y = I_z,
    or when dtheta and wdot are along the same principal axis.
    """
    D = hat(dtheta) @ I0 - I0 @ hat(dtheta)
    return D @ wdot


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
    gravity=(0.0, 0.0, -9.81),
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
        variant: ``"proposed"`` (the paper's Eqs. (9)-(29)) or ``"convex"`` ([36]).
        gravity: (3,) gravitational acceleration g in world [m/s^2].

    Returns:
        A: (12 K, 3 n_feet K) mapping f (stacked f[k, i, :], k outer, i inner) to X.
        b: (12 K,) the prediction with zero contact forces.
        X stacks x_k = [p_k, pdot_k, dtheta_k, omega_k] for k = 1..K, with dtheta_k the
        exponential coordinates of R_k R_0^T, Eq. (16)-(17).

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
    I_B = _as_finite("inertia_body", inertia_body, (3, 3))
    if not np.allclose(I_B, I_B.T, atol=1e-9 * max(1.0, np.abs(I_B).max())):
        raise ValueError("inertia_body must be symmetric")
    if np.linalg.eigvalsh(I_B).min() <= 0.0:
        raise ValueError("inertia_body must be positive definite")
    p0 = _as_finite("p0", p0, (3,))
    v0 = _as_finite("v0", v0, (3,))
    R0 = _as_finite("R0", R0, (3, 3))
    if not np.allclose(R0.T @ R0, np.eye(3), atol=1e-6) or np.linalg.det(R0) <= 0.0:
        raise ValueError("R0 must be a rotation matrix")
    w0 = _as_finite("w0", w0, (3,))
    g = _as_finite("gravity", gravity, (3,))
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
    if not np.all(np.isfinite(feet_k)):
        raise ValueError("feet contains non-finite values")

    n_feet = feet_k.shape[1]
    nu = 3 * n_feet  # forces per step
    C_dim = nu * K
    S, Cw = _horizon_weights(K)  # (K+1, K)
    I3 = np.eye(3)

    # --- Linear motion, Eqs. (9)-(11) -------------------------------------------------
    # pddot_j = (1/m) sum_i f_{i,j} + g: block-diagonal map from f to pddot (3K, C).
    sum_feet = np.tile(I3, (1, n_feet)) / mass  # (3, nu)
    A_pdd = np.kron(np.eye(K), sum_feet)  # (3K, C)
    b_pdd = np.tile(g, K)
    steps = np.arange(K + 1, dtype=float)
    # Rows k = 0..K of dp_k = p_k - p0 and dpdot_k.
    A_dp = dt**2 * np.kron(Cw, I3) @ A_pdd  # (3(K+1), C)
    b_dp = dt**2 * np.kron(Cw, I3) @ b_pdd + np.kron(steps, dt * v0)
    A_dv = dt * np.kron(S, I3) @ A_pdd
    b_dv = dt * np.kron(S, I3) @ b_pdd

    # --- Angular motion ---------------------------------------------------------------
    # Moment arms (r_i - p0)^ per step: block-diagonal (3K, C) map f -> sum_i (r_i-p0)^ f_ik.
    arms = feet_k - p0  # (K, n_feet, 3)
    ax, ay, az = arms[..., 0], arms[..., 1], arms[..., 2]
    zero = np.zeros_like(ax)
    # hat(a) for every (k, i): (K, n_feet, 3, 3)
    H = np.stack(
        [
            np.stack([zero, -az, ay], axis=-1),
            np.stack([az, zero, -ax], axis=-1),
            np.stack([-ay, ax, zero], axis=-1),
        ],
        axis=-2,
    )
    M = np.zeros((3 * K, C_dim))
    blocks = H.transpose(0, 2, 1, 3).reshape(K, 3, nu)  # step k: [hat(a_1) ... hat(a_N)]
    for k in range(K):  # K block copies, no arithmetic
        M[3 * k : 3 * k + 3, nu * k : nu * (k + 1)] = blocks[k]

    if variant == "proposed":
        I0 = R0 @ I_B @ R0.T  # Eq. (2) at k = 0
    else:
        Rz = yaw_only_rotation(R0)
        I0 = Rz @ I_B @ Rz.T
    I0 = 0.5 * (I0 + I0.T)
    I0_inv = np.linalg.inv(I0)

    if variant == "proposed":
        Q, P = coupling_matrices(I0, w0)  # Eq. (23)
        gyro = hat(w0) @ I0 @ w0  # w0^ I_0 w0
        # Eq. (25) solved for I_0 wdot_k, i.e. Eq. (26):
        #   I_0 wdot_k = M_k f_k - m g^ dp_k - Q dw_k + P dtheta_k - w0^ I_0 w0,
        # with dw_k = dt sum_{j<k} wdot_j and dtheta_k = dt^2 sum_{j<k}(k-j-1/2) wdot_j
        # + k dt w0, Eqs. (19), (21). Stacking k = 0..K-1 gives W = L W + E with L
        # strictly block-lower-triangular; (I - L) is unit lower triangular.
        Sk, Ck = S[:K], Cw[:K]  # rows k = 0..K-1
        L = np.kron(Ck, I0_inv @ P) * dt**2 - np.kron(Sk, I0_inv @ Q) * dt
        Ik = np.kron(np.eye(K), I0_inv)
        mg_hat = mass * hat(g)
        E_A = Ik @ (M - np.kron(np.eye(K), mg_hat) @ A_dp[: 3 * K])
        const_k = (P @ w0) * dt  # times k, from dtheta_k's k dt w0 term
        E_b = Ik @ (
            -np.kron(np.eye(K), mg_hat) @ b_dp[: 3 * K]
            + np.kron(steps[:K], const_k)
            - np.tile(gyro, K)
        )
        lhs = np.eye(3 * K) - L
        rhs = np.column_stack([E_A, E_b])
        sol = solve_triangular(lhs, rhs, lower=True, unit_diagonal=True, check_finite=False)
        A_wd, b_wd = sol[:, :-1], sol[:, -1]
    else:
        Ik = np.kron(np.eye(K), I0_inv)
        A_wd = Ik @ M
        b_wd = np.zeros(3 * K)

    # Eqs. (18)/(28) and (21)/(29), rows k = 1..K.
    S1, C1 = np.kron(S[1:], I3), np.kron(Cw[1:], I3)
    A_w = dt * S1 @ A_wd
    b_w = dt * S1 @ b_wd + np.tile(w0, K)
    A_th = dt**2 * C1 @ A_wd
    b_th = dt**2 * C1 @ b_wd + np.kron(steps[1:], dt * w0)

    A_p, b_p = A_dp[3:], b_dp[3:] + np.tile(p0, K)
    A_v, b_v = A_dv[3:], b_dv[3:] + np.tile(v0, K)

    # Interleave per step: x_k = [p_k, pdot_k, dtheta_k, omega_k].
    A = np.stack(
        [a.reshape(K, 3, C_dim) for a in (A_p, A_v, A_th, A_w)], axis=1
    ).reshape(STATE_DIM * K, C_dim)
    b = np.stack([v.reshape(K, 3) for v in (b_p, b_v, b_th, b_w)], axis=1).reshape(
        STATE_DIM * K
    )
    return A, b


def unpack_states(X: np.ndarray, horizon: int) -> dict[str, np.ndarray]:
    """Split a stacked prediction X (12 K,) into (K, 3) arrays p, v, dtheta, omega."""
    Xk = np.asarray(X, dtype=float).reshape(horizon, 4, 3)
    return {"p": Xk[:, 0], "v": Xk[:, 1], "dtheta": Xk[:, 2], "omega": Xk[:, 3]}
