"""How well each linearization predicts the rigid body: the core of ``qmpc accuracy``.

Each variant's prediction ``X = A f + b`` (:mod:`drake_qmpc.core.centroidal`: the paper's
Eqs. (9)-(29) for ``proposed``, the yaw-only inertia and no gyroscopic term of ref. [36] for
``convex``, MIT's code for ``mit``) is compared with the nonlinear single rigid body of
Eqs. (1)-(4) integrated by RK4 with exact rotation (:func:`drake_qmpc.core.rigid_body.
srb_rollout`) under the same forces. The paper's argument (Sec. III-A-2) is that omitting
the centrifugal term and taking ``I_0`` from the yaw alone "is excessive and may be unsuited
for violent robot motions": the gap should open with the body's roll and pitch (``I_0 = R_0
I_B R_0^T``, Eq. (2)) and with its angular velocity (``w0^ I_0 w0``, ``Q`` and ``P`` of
(24)-(25)).

The errors, per step k = 1..K: attitude ``|log(R_pred^T R_true)|`` [rad], angular velocity
``|w_pred - w_true|`` [rad/s], position ``|p_pred - p_true|`` [m] and velocity [m/s].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from drake_qmpc.core.centroidal import (
    VARIANTS,
    predicted_states_kernel,
    prediction_factors,
)
from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.rigid_body import srb_rollout
from drake_qmpc.core.so3 import exp_so3, log_so3, rpy_to_rotation

#: The error measures, in this order everywhere.
MEASURES = ("attitude", "omega", "position", "velocity")
#: Their units, for tables and axes.
UNITS = {"attitude": "rad", "omega": "rad/s", "position": "m", "velocity": "m/s"}


@dataclass(frozen=True)
class Body:
    """The rigid body the MPC models: mass [kg], principal moments (3,) [kg m^2], the
    friction coefficient and the normal force bounds of Eq. (5) [N], and where the feet are
    in the base frame when it stands (4, 3) [m] at ``height`` [m] above the ground (its
    CoM's height)."""

    mass: float
    inertia: tuple[float, float, float]
    mu: float
    f_min: float
    f_max: float
    feet_B: tuple[tuple[float, float, float], ...]
    height: float

    @property
    def inertia_body(self) -> np.ndarray:
        return np.diag(np.asarray(self.inertia, dtype=float))


@dataclass(frozen=True)
class Condition:
    """One case: the initial roll and pitch [deg] (feet on the ground under a tilted body),
    the angular velocity about the body's horizontal diagonal ``spin`` and about the vertical
    ``yaw_rate`` [rad/s], the horizon ``horizon`` (K) and its step ``dt`` [s], and the random
    plans' spread of the CoM's acceleration ``accel`` [m/s^2] and of the angular
    acceleration ``angular_accel`` [rad/s^2] (:func:`random_forces`)."""

    roll: float = 0.0
    pitch: float = 0.0
    spin: float = 0.0
    yaw_rate: float = 0.0
    horizon: int = 10
    dt: float = 0.05
    accel: float = 0.3
    angular_accel: float = 2.0

    def with_(self, name: str, value) -> Condition:
        if name == "tilt_roll":
            return replace(self, roll=float(value))
        if name == "tilt_pitch":
            return replace(self, pitch=float(value))
        if name == "horizon":
            return replace(self, horizon=int(value))
        return replace(self, **{name: float(value)})


def initial_state(body: Body, cond: Condition) -> tuple[np.ndarray, ...]:
    """(p0, v0, R0, w0, feet (4, 3)): the CoM at ``body.height`` rotated by roll and pitch
    about it, the feet where the level stance puts them, on the ground (z = 0)."""
    R0 = rpy_to_rotation(np.radians([cond.roll, cond.pitch, 0.0]))
    p0 = np.array([0.0, 0.0, body.height])
    feet = np.array(body.feet_B, dtype=float)[:, :2]
    feet = np.column_stack([feet, np.zeros(len(feet))])
    w0 = np.array([cond.spin / math.sqrt(2.0), cond.spin / math.sqrt(2.0), cond.yaw_rate])
    return p0, np.zeros(3), R0, w0, feet


def random_forces(rng: np.random.Generator, body: Body, stance: np.ndarray,
                  feet_k: np.ndarray, p0: np.ndarray, v0: np.ndarray, R0: np.ndarray,
                  dt: float, accel: float, angular_accel: float) -> np.ndarray:
    """Feasible forces of a plausible plan, one that balances the body as it moves: at each
    step a random wrench (the CoM's acceleration ~ N(0, ``accel``) [m/s^2] per axis over
    gravity compensation, the angular acceleration ~ N(0, ``angular_accel``) [rad/s^2] per
    axis through ``R0 I_B R0^T``) about where the CoM is at mid-step (its motion, Eqs.
    (9)-(11), is exact), spread over the stance feet by least squares, plus a random
    internal force (the null space's, a fifth of a foot's share of the weight), each foot
    then clipped into Eq. (5): ``f_min <= f_z <= f_max``, ``|f_x|, |f_y| <= mu f_z``. (Held
    open loop, forces that balance the body only about ``p0`` topple it within the horizon.)

    Args:
        stance: (K, n_feet) bool, the feet in contact at each step (swing: zero force).
        feet_k: (K, n_feet, 3) contact points [m]; p0, v0: (3,) the CoM's state [m, m/s].

    Returns:
        (K, n_feet, 3) [N].
    """
    stance = np.asarray(stance, dtype=bool)
    K, n = stance.shape
    I_W = R0 @ body.inertia_body @ R0.T
    forces = np.zeros((K, n, 3))
    weight = body.mass * abs(GRAVITY_W[2])
    g = np.asarray(GRAVITY_W, dtype=float)
    p, v = np.array(p0, dtype=float), np.array(v0, dtype=float)
    for k in range(K):
        feet = np.flatnonzero(stance[k])
        wrench = np.concatenate([I_W @ rng.normal(0.0, angular_accel, 3),
                                 body.mass * (rng.normal(0.0, accel, 3) - g)])
        if len(feet):
            mid = p + 0.5 * dt * v + 0.125 * dt * dt * (wrench[3:] / body.mass + g)
            G = np.vstack([np.hstack([_hat(feet_k[k, i] - mid) for i in feet]),
                           np.hstack([np.eye(3)] * len(feet))])  # [tau; F] = G f
            G_pinv = np.linalg.pinv(G)
            internal = (np.eye(G.shape[1]) - G_pinv @ G) @ rng.normal(
                0.0, 0.2 * weight / len(feet), G.shape[1])
            f = (G_pinv @ wrench + internal).reshape(-1, 3)
            f[:, 2] = np.clip(f[:, 2], body.f_min, body.f_max)
            f[:, :2] = np.clip(f[:, :2], -body.mu * f[:, 2:3], body.mu * f[:, 2:3])
            forces[k, feet] = f
        a = forces[k].sum(axis=0) / body.mass + g
        p, v = p + dt * v + 0.5 * dt * dt * a, v + dt * a
    return forces


def _hat(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def predict(variant: str, body_mass: float, inertia_body: np.ndarray, p0, v0, R0, w0,
            feet_k: np.ndarray, forces: np.ndarray, dt: float) -> dict[str, np.ndarray]:
    """A variant's predicted (p, v, R, w) at k = 1..K under ``forces`` (K, n, 3) at the
    contact points ``feet_k`` (K, n, 3)."""
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}, got {variant!r}")
    forces = np.ascontiguousarray(forces, dtype=float)
    K = forces.shape[0]
    p0, v0, R0, w0 = (np.asarray(a, dtype=float) for a in (p0, v0, R0, w0))
    factors, b = prediction_factors(float(body_mass), np.asarray(inertia_body, float), p0, v0,
                                    R0, w0, float(dt), K, variant, np.asarray(GRAVITY_W))
    X = predicted_states_kernel(factors, b, np.ascontiguousarray(feet_k, dtype=float), p0,
                                forces)
    return states_of(variant, X, R0)


def states_of(variant: str, X: np.ndarray, R0: np.ndarray) -> dict[str, np.ndarray]:
    """A prediction ``X`` (K, 12) = [p, pdot, dtheta (mit: rpy), omega] as (p, v, R, w)."""
    X = np.asarray(X, dtype=float).reshape(-1, 12)
    if variant == "mit":
        R = rpy_to_rotation(X[:, 6:9])
    else:  # dtheta_k: the exponential coordinates of R_k R_0^T, Eqs. (16)-(17)
        R = np.array([exp_so3(th) @ R0 for th in X[:, 6:9]])
    return {"p": X[:, 0:3], "v": X[:, 3:6], "R": R, "w": X[:, 9:12]}


def truth(body_mass: float, inertia_body: np.ndarray, p0, v0, R0, w0, feet_k, forces, dt,
          substeps: int = 50) -> dict[str, np.ndarray]:
    """The nonlinear rigid body under the same forces (RK4, ``substeps`` per step)."""
    return srb_rollout(body_mass, inertia_body, p0, v0, R0, w0, forces, feet_k, dt,
                       substeps=substeps)


def errors(pred: dict, true: dict) -> dict[str, np.ndarray]:
    """Per step k = 1..K, the errors of :data:`MEASURES` (each (K,))."""
    rel = np.einsum("kji,kjl->kil", pred["R"], true["R"])  # R_pred^T R_true
    return {"attitude": np.linalg.norm(log_so3(rel), axis=-1),
            "omega": np.linalg.norm(pred["w"] - true["w"], axis=-1),
            "position": np.linalg.norm(pred["p"] - true["p"], axis=-1),
            "velocity": np.linalg.norm(pred["v"] - true["v"], axis=-1)}


def random_case_errors(body: Body, cond: Condition, rng: np.random.Generator,
                       variants=VARIANTS, stance=None) -> dict[str, dict[str, np.ndarray]]:
    """One case: random feasible forces at ``cond``, every variant's errors against the
    rigid body (``{variant: {measure: (K,)}}``). ``stance`` (K, 4): all four by default."""
    p0, v0, R0, w0, feet = initial_state(body, cond)
    K = cond.horizon
    stance = np.ones((K, len(feet)), bool) if stance is None else stance
    feet_k = np.broadcast_to(feet, (K,) + feet.shape)
    forces = random_forces(rng, body, stance, feet_k, p0, v0, R0, cond.dt, cond.accel,
                           cond.angular_accel)
    true = truth(body.mass, body.inertia_body, p0, v0, R0, w0, feet_k, forces, cond.dt)
    return {v: errors(predict(v, body.mass, body.inertia_body, p0, v0, R0, w0, feet_k,
                              forces, cond.dt), true)
            for v in variants}
