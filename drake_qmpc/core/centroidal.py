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

Pure numpy, no Python loop over the horizon. The prediction is linear time-invariant in
the per-step inputs ``u_j = [tau_j, F_j]`` (the moment ``sum_i (r_i - p0)^ f_ij`` and the
force sum ``sum_i f_ij``): ``x_{j+1+d}`` responds to ``u_j`` through one (12, 6) block
``R_d`` for every ``j``, so ``A[k, j] = R_{k-j} B_j`` with ``B_j`` the per-step map from
``f_j`` to ``u_j``. The recursion (26) is solved once, by one triangular solve of size
3K, for the six unit inputs and the free response together, and ``A`` is gathered from
the products ``R_d B_j`` by one cached index.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.linalg.lapack import dtrtrs

from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.mit_model import response_blocks, rpy_of_one
from drake_qmpc.core.so3 import hat, rot_z

VARIANTS = ("proposed", "convex", "mit")
STATE_DIM = 12  # [p, pdot, dtheta, omega] (mit: [p, pdot, rpy, omega])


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


@lru_cache(maxsize=64)
def _lags(horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Lag indices of the block-Toeplitz matrices of a horizon K.

    Returns:
        lag: (K, K) with lag[k, j] = k - j for k >= j and K (a zero block) otherwise;
            row k is x_{k+1}, column j is the force of step j.
        strict: (K, K) with strict[k, j] = k - j for k > j and 0 (a zero block) otherwise.
    """
    k = np.arange(horizon)[:, None]
    j = np.arange(horizon)[None, :]
    lag = np.where(k >= j, k - j, horizon)
    strict = np.where(k > j, k - j, 0)
    lag.setflags(write=False)
    strict.setflags(write=False)
    return lag, strict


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
    return _coupling(I0, hat(w0), I0 @ w0)


def _coupling(I0: np.ndarray, w_hat: np.ndarray, I0_w0: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`coupling_matrices` from ``hat(w0)`` and ``I0 w0`` (which the 100 Hz path
    also needs for the gyroscopic term)."""
    Q = w_hat @ I0 - hat(I0_w0)
    return Q, w_hat @ Q.T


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
    RB, b = prediction_factors(mass, I_B, p0, v0, R0, w0, feet_k, dt, K, variant, g)
    return condensed_matrix(RB, K), b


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


def is_rotation(R: np.ndarray) -> bool:
    """True if the (3, 3) ``R`` is orthonormal (to 1e-6) with determinant > 0."""
    if not np.all(np.abs(R.T @ R - _I3) <= _ORTHO_TOL):
        return False
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) > 0.0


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
                       R0: np.ndarray, w0: np.ndarray, feet_k: np.ndarray, dt: float,
                       K: int, variant: str, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The factors of :func:`prediction_matrices`, for inputs it has already checked.

    Args:
        feet_k: (K, n_feet, 3) contact points per step; the others as in
            :func:`prediction_matrices`, as float arrays of the right shapes.

    Returns:
        RB: (K, (K+1) 12, 3 n_feet), ``RB[j, 12 d + r] = (R_d B_j)[r]``: the response of
            x_{j+1+d} to f_j, with d = K a zero block. :func:`condensed_matrix` gathers
            A (or some of its columns) from it.
        b: (12 K,) the prediction with zero contact forces.
    """
    n_feet = feet_k.shape[1]
    c = _constants(K, n_feet, dt, mass)
    if variant == "mit":
        # MIT's c2qp: the per-input responses Adt^d Bdt and the free motion Adt^k x_0.
        rpy0 = rpy_of_one(R0)
        R = np.zeros((K + 1, STATE_DIM, 6))
        R[:K], free = response_blocks(mass, _inverse(I_B), float(rpy0[2]), dt, K, rpy0,
                                      p0, w0=w0, v0=v0, g=g)
        B = c.B_template.copy()
        B[:, 0:3] = ((feet_k - p0).reshape(K, 3 * n_feet) @ c.hat_map).reshape(
            K, 3, 3 * n_feet)
        return np.matmul(R.reshape((K + 1) * STATE_DIM, 6), B), free.reshape(-1)
    # Eq. (2) at k = 0 (yaw only for [36]); I_0^-1 = R I_B^-1 R^T.
    Rr = R0 if variant == "proposed" else yaw_only_rotation(R0)
    I0 = Rr @ I_B @ Rr.T
    I0 = 0.5 * (I0 + I0.T)
    I0_inv = Rr @ _inverse(I_B) @ Rr.T
    I0_inv = 0.5 * (I0_inv + I0_inv.T)

    R = c.R_template.copy()  # (K+1, 12, 6): p, pdot rows filled, R[K] zero
    if variant == "proposed":
        th_free, w_free = _proposed_angular_responses(c, R, I0, I0_inv, w0, v0, g, mass,
                                                      dt, K)
    else:
        # [36]: I_0 wdot_j = sum_i (r_i - p0)^ f_ij, no coupling, no gyroscopic term.
        R[:K, 6:9, 0:3] = c.half_lags1_dt2[:, :, None] * I0_inv
        R[:K, 9:12, 0:3] = dt * I0_inv
        th_free = w_free = 0.0

    # Per-step input maps B_j = [(r_1 - p0)^ .. (r_n - p0)^; I .. I], (K, 6, 3 n).
    B = c.B_template.copy()
    B[:, 0:3] = ((feet_k - p0).reshape(K, 3 * n_feet) @ c.hat_map).reshape(K, 3, 3 * n_feet)
    RB = np.matmul(R.reshape((K + 1) * STATE_DIM, 6), B)

    # Free response: [p0 + k dt v0 + dt^2 k^2 / 2 g, v0 + k dt g, k dt w0, w0] for
    # k = 1..K by one product with constant weights, plus the angular recursion's part.
    b = (c.free_map @ np.concatenate([p0, v0, w0, g])).reshape(K, STATE_DIM)
    b[:, 6:9] += th_free
    b[:, 9:12] += w_free
    return RB, b.reshape(-1)


def _proposed_angular_responses(c, R: np.ndarray, I0: np.ndarray, I0_inv: np.ndarray,
                                w0: np.ndarray, v0: np.ndarray, g: np.ndarray, mass: float,
                                dt: float, K: int) -> tuple[np.ndarray, np.ndarray]:
    """The paper's angular motion, Eqs. (18)-(29), for :func:`prediction_factors`: fills
    the dtheta and omega rows of the responses ``R`` (K+1, 12, 6) in place.

    Returns:
        The dtheta and omega parts of the free response (f = 0), (K, 3) each.
    """
    w_hat, I0_w0 = hat(w0), I0 @ w0
    Q, P = _coupling(I0, w_hat, I0_w0)  # Eq. (23), coupling_matrices
    gyro = w_hat @ I0_w0  # w0^ I_0 w0
    # Eq. (25) solved for I_0 wdot_k, i.e. Eq. (26):
    #   I_0 wdot_k = M_k f_k - m g^ dp_k - Q dw_k + P dtheta_k - w0^ I_0 w0,
    # with dw_k = dt sum_{j<k} wdot_j and dtheta_k = dt^2 sum_{j<k}(k-j-1/2) wdot_j
    # + k dt w0, Eqs. (19), (21). Stacking k = 0..K-1 gives W = L W + E with L
    # strictly block-lower-triangular Toeplitz, L_l = dt^2 (l - 1/2) I0^-1 P
    # - dt I0^-1 Q; (I - L) is unit lower triangular.
    L_blocks = c.half_lags_dt2 * (I0_inv @ P) - dt * (I0_inv @ Q)
    L_blocks[0] = 0.0
    lhs = L_blocks[c.strict].transpose(0, 2, 1, 3).reshape(3 * K, 3 * K)
    lhs *= -1.0
    lhs[c.diag3K] = 1.0
    rhs = np.zeros((K, 3, 7))
    rhs[0, :, 0:3] = I0_inv  # unit moment tau_0
    # Unit force sum F_0: dp_l = dt^2/m (l - 1/2) F_0 for l >= 1 enters (26)
    # through -m g^ dp_l.
    g_hat = hat(g)
    rhs[1:, :, 3:6] = c.half_lags_dt2[1:] * (-(I0_inv @ g_hat))
    # Free motion (f = 0): dp_k = k dt v0 + dt^2 k^2 / 2 g, Eqs. (9)-(11), so
    # -m g^ dp_k = -k dt m g^ v0 (g^ g = 0), and (26) reads, times I_0,
    # I_0 wdot_k = k dt (P w0 - m g^ v0) - w0^ I_0 w0 + (the L W terms).
    ramp = I0_inv @ (dt * (P @ w0 - mass * (g_hat @ v0)))
    rhs[:, :, 6] = c.steps[:, None] * ramp - I0_inv @ gyro
    W, info = dtrtrs(lhs, rhs.reshape(3 * K, 7), lower=1, unitdiag=1)
    if info != 0:  # pragma: no cover (unit diagonal: never singular)
        raise np.linalg.LinAlgError(f"dtrtrs failed with info {info}")
    W = W.reshape(K, 3, 7)
    # Eqs. (18)/(28) and (21)/(29): omega and dtheta responses at lags d = 0..K-1.
    W2 = W.reshape(K, 21)
    R[:K, 6:9] = (c.Cw1_dt2 @ W2).reshape(K, 3, 7)[..., :6]
    R[:K, 9:12] = (c.S1_dt @ W2).reshape(K, 3, 7)[..., :6]
    Wb = W[:, :, 6]
    return c.Cw1_dt2 @ Wb, c.S1_dt @ Wb


def condensed_matrix(RB: np.ndarray, horizon: int, columns: np.ndarray | None = None
                     ) -> np.ndarray:
    """Gather A, or its ``columns``, from the factors of :func:`prediction_factors`.

    Args:
        RB: (K, (K+1) 12, 3 n_feet) from :func:`prediction_factors`.
        horizon: K.
        columns: (n,) column indices into A (e.g. the stance forces), or None for all.

    Returns:
        (12 K, 3 n_feet K) A, or (12 K, n) A[:, columns].
    """
    K, _, nu = RB.shape
    index = _gather_index(K, nu)
    if columns is not None:
        index = index[:, columns]
    return np.take(RB, index)


class _Constants:
    """What depends only on (K, n_feet, dt, m): weights, lag indices, templates."""

    def __init__(self, K: int, n_feet: int, dt: float, mass: float):
        nu = 3 * n_feet
        S, Cw = _horizon_weights(K)
        _, strict = _lags(K)
        self.strict = strict
        self.steps = np.arange(K, dtype=float)
        self.k1 = self.steps + 1.0
        # (12 K, 12) free response of [p0, v0, w0, g] at k = 1..K (rows x_k).
        free = np.zeros((K, STATE_DIM, 4, 3))
        k1 = self.k1[:, None]
        free[:, 0:3, 0] = np.eye(3)  # p0
        free[:, 0:3, 1] = k1[:, :, None] * dt * np.eye(3)  # k dt v0
        free[:, 0:3, 3] = (0.5 * dt**2 * k1**2)[:, :, None] * np.eye(3)  # dt^2 k^2 / 2 g
        free[:, 3:6, 1] = np.eye(3)  # v0
        free[:, 3:6, 3] = k1[:, :, None] * dt * np.eye(3)  # k dt g
        free[:, 6:9, 2] = k1[:, :, None] * dt * np.eye(3)  # k dt w0
        free[:, 9:12, 2] = np.eye(3)  # w0
        self.free_map = free.reshape(STATE_DIM * K, 12)
        self.half_lags_dt2 = (dt**2 * (self.steps - 0.5))[:, None, None]  # (l - 1/2) dt^2
        self.half_lags1_dt2 = (dt**2 * (self.steps + 0.5))[:, None]  # (d + 1/2) dt^2
        self.diag3K = np.diag_indices(3 * K)
        self.Cw1_dt2 = dt**2 * Cw[1:]  # (K, K) rows k = 1..K of Eq. (21)
        self.S1_dt = dt * S[1:]  # (K, K) rows k = 1..K of Eq. (19)
        R = np.zeros((K + 1, STATE_DIM, 6))
        i3 = np.arange(3)
        R[:K, i3, 3 + i3] = (dt**2 / mass) * (self.steps + 0.5)[:, None]  # Eq. (11)
        R[:K, 3 + i3, 3 + i3] = dt / mass  # Eq. (10)
        self.R_template = R
        B = np.zeros((K, 6, n_feet, 3))
        B[:, 3 + i3, :, i3] = 1.0  # force sums
        self.B_template = B.reshape(K, 6, nu)
        # hat(a)[r, c] = sum_s E[s, r, c] a_s; hat_map takes the (3 n,) arms of a step to
        # the (3, 3 n) rows [hat(a_1) .. hat(a_n)].
        E = np.array([hat(e) for e in np.eye(3)])  # (s, r, c)
        self.hat_map = np.einsum("ij,src->isrjc", np.eye(n_feet), E).reshape(nu, 3 * nu)


@lru_cache(maxsize=64)
def _constants(K: int, n_feet: int, dt: float, mass: float) -> _Constants:
    return _Constants(K, n_feet, dt, mass)


@lru_cache(maxsize=64)
def _gather_index(K: int, nu: int) -> np.ndarray:
    """(12 K, nu K) flat indices into RB with A[12 k + r, nu j + c] = RB[j, 12 lag + r, c]."""
    lag, _ = _lags(K)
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


_I3 = np.eye(3)
_I3.setflags(write=False)
# np.allclose(R^T R, I, atol=1e-6)'s tolerance: atol + rtol |I|.
_ORTHO_TOL = 1e-6 + 1e-5 * _I3


def unpack_states(X: np.ndarray, horizon: int) -> dict[str, np.ndarray]:
    """Split a stacked prediction X (12 K,) into (K, 3) arrays p, v, dtheta, omega (for
    the ``mit`` variant, ``dtheta`` holds roll, pitch, yaw)."""
    Xk = np.asarray(X, dtype=float).reshape(horizon, 4, 3)
    return {"p": Xk[:, 0], "v": Xk[:, 1], "dtheta": Xk[:, 2], "omega": Xk[:, 3]}
