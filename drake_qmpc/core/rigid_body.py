"""Nonlinear single-rigid-body dynamics, the truth the linearizations are checked against.

Integrates Eqs. (1)-(4) of the paper without approximation: Newton's law (4a) for the
CoM and Euler's equation (4b) with the time-varying inertia ``R I_B R^T`` (2) and the
gyroscopic term of (3), with the orientation propagated on SO(3).
"""

from __future__ import annotations

import numpy as np

from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.jit import jitable, njit
from drake_qmpc.core.so3 import log_so3, quat_exp, quat_to_rotation_floats


def srb_derivatives(mass, inertia_body, state, forces, feet, gravity=GRAVITY_W):
    """Time derivatives of (p, v, R, w) under contact forces at fixed points.

    Args:
        mass: m [kg].
        inertia_body: (3, 3) I_B [kg m^2].
        state: tuple (p (3,), v (3,), R (3, 3), w (3,)), world frame, w = w_WB_W.
        forces: (n_feet, 3) contact forces in world [N].
        feet: (n_feet, 3) contact points in world [m].
        gravity: (3,) [m/s^2].

    Returns:
        (pdot, vdot, wdot) and the rotation rate is ``hat(w) @ R``.
    """
    p, v, R, w = state
    f = np.asarray(forces, dtype=float)
    vdot = f.sum(axis=0) / mass + np.asarray(gravity)
    torque = np.cross(np.asarray(feet) - p, f).sum(axis=0)  # Eq. (4b) left side
    I_W = R @ inertia_body @ R.T  # Eq. (2)
    wdot = np.linalg.solve(I_W, torque - np.cross(w, I_W @ w))  # Eq. (3)
    return v, vdot, wdot


def srb_rollout(mass, inertia_body, p0, v0, R0, w0, forces, feet, dt, substeps=200,
                gravity=GRAVITY_W):
    """RK4 rollout of the single rigid body with forces held constant over each step.

    Args:
        forces: (K, n_feet, 3) world forces for steps 0..K-1 [N].
        feet: (n_feet, 3) world contact points, fixed, or (K, n_feet, 3), those of each
            step (footholds planned inside the horizon) [m].
        dt: MPC step [s]; each is split into ``substeps`` RK4 steps (rotation integrated
            with the exponential map, a Lie-group RK4 of the body increments).

    Returns:
        dict of arrays for k = 1..K: ``p`` (K,3), ``v`` (K,3), ``R`` (K,3,3),
        ``w`` (K,3), and ``dtheta`` (K,3) = log(R_k R_0^T).
    """
    forces = np.ascontiguousarray(forces, dtype=float)
    K = forces.shape[0]
    feet = np.asarray(feet, dtype=float)
    if feet.ndim == 2:
        feet = np.broadcast_to(feet, (K,) + feet.shape)
    R0 = np.array(R0, dtype=float)
    p, v, R, w = _rollout_kernel(float(mass), np.array(inertia_body, dtype=float),
                                 np.array(p0, dtype=float), np.array(v0, dtype=float), R0,
                                 np.array(w0, dtype=float), forces, np.ascontiguousarray(feet),
                                 np.array(gravity, dtype=float), float(dt), int(substeps))
    return {"p": p, "v": v, "R": R, "w": w, "dtheta": log_so3(R @ R0.T)}


@jitable
def _rodrigues(x, y, z):
    """exp(hat((x, y, z))) as a (3, 3) array, by :mod:`drake_qmpc.core.so3`'s quaternion
    formulas (``quat_exp``, ``quat_to_rotation_floats``)."""
    r = quat_to_rotation_floats(quat_exp(x, y, z))
    return np.array(((r[0], r[1], r[2]), (r[3], r[4], r[5]), (r[6], r[7], r[8])))


@jitable
def _accelerations(mass, I_B, p, R, w, forces, feet, g):
    """(vdot, wdot) of :func:`srb_derivatives` for one step's forces and feet."""
    vdot = g.copy()
    torque = np.zeros(3)
    for i in range(forces.shape[0]):
        f = forces[i]
        r = feet[i] - p
        vdot += f / mass
        torque += np.cross(r, f)  # Eq. (4b) left side
    I_W = R @ I_B @ R.T  # Eq. (2)
    wdot = np.linalg.solve(I_W, torque - np.cross(w, I_W @ w))  # Eq. (3)
    return vdot, wdot


def _rollout_kernel(mass, I_B, p0, v0, R0, w0, forces, feet, g, dt, substeps):
    """:func:`srb_rollout`'s integration: (p, v, R, w) after each of the K steps."""
    K = forces.shape[0]
    P, V, Rs, W = np.empty((K, 3)), np.empty((K, 3)), np.empty((K, 3, 3)), np.empty((K, 3))
    h = dt / substeps
    p, v, R, w = p0.copy(), v0.copy(), R0.copy(), w0.copy()
    for k in range(K):
        fk, rk = forces[k], feet[k]
        for _ in range(substeps):
            # RK4 in (p, v, w) with R advanced by exp of the averaged world rotation rates.
            a1, b1 = _accelerations(mass, I_B, p, R, w, fk, rk, g)
            v2, w2 = v + 0.5 * h * a1, w + 0.5 * h * b1
            R2 = _rodrigues(0.5 * h * w[0], 0.5 * h * w[1], 0.5 * h * w[2]) @ R
            a2, b2 = _accelerations(mass, I_B, p + 0.5 * h * v, R2, w2, fk, rk, g)
            v3, w3 = v + 0.5 * h * a2, w + 0.5 * h * b2
            R3 = _rodrigues(0.5 * h * w2[0], 0.5 * h * w2[1], 0.5 * h * w2[2]) @ R
            a3, b3 = _accelerations(mass, I_B, p + 0.5 * h * v2, R3, w3, fk, rk, g)
            v4, w4 = v + h * a3, w + h * b3
            R4 = _rodrigues(h * w3[0], h * w3[1], h * w3[2]) @ R
            a4, b4 = _accelerations(mass, I_B, p + h * v3, R4, w4, fk, rk, g)
            p = p + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
            v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
            w_avg = (w + 2 * w2 + 2 * w3 + w4) / 6
            w = w + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
            R = _rodrigues(h * w_avg[0], h * w_avg[1], h * w_avg[2]) @ R
        P[k], V[k], Rs[k], W[k] = p, v, R, w
    return P, V, Rs, W


_rollout_kernel = njit(_rollout_kernel)
