"""Nonlinear single-rigid-body dynamics, the truth the linearizations are checked against.

Integrates Eqs. (1)-(4) of the paper without approximation: Newton's law (4a) for the
CoM and Euler's equation (4b) with the time-varying inertia ``R I_B R^T`` (2) and the
gyroscopic term of (3), with the orientation propagated on SO(3).
"""

from __future__ import annotations

import numpy as np

from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.so3 import exp_so3, log_so3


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
        feet: (n_feet, 3) world contact points, fixed [m].
        dt: MPC step [s]; each is split into ``substeps`` RK4 steps (rotation integrated
            with the exponential map, a Lie-group RK4 of the body increments).

    Returns:
        dict of arrays for k = 1..K: ``p`` (K,3), ``v`` (K,3), ``R`` (K,3,3),
        ``w`` (K,3), and ``dtheta`` (K,3) = log(R_k R_0^T).
    """
    forces = np.asarray(forces, dtype=float)
    K = forces.shape[0]
    h = dt / substeps
    p, v, R, w = (np.array(p0, float), np.array(v0, float), np.array(R0, float),
                  np.array(w0, float))
    out = {key: [] for key in ("p", "v", "R", "w", "dtheta")}

    def f(state, fk):
        return srb_derivatives(mass, inertia_body, state, fk, feet, gravity)

    for k in range(K):
        fk = forces[k]
        for _ in range(substeps):
            # RK4 in (p, v, w) with R advanced by exp of the averaged world rotation rates.
            k1 = f((p, v, R, w), fk)
            s2 = (p + 0.5 * h * k1[0], v + 0.5 * h * k1[1], exp_so3(0.5 * h * w) @ R,
                  w + 0.5 * h * k1[2])
            k2 = f(s2, fk)
            s3 = (p + 0.5 * h * k2[0], v + 0.5 * h * k2[1], exp_so3(0.5 * h * s2[3]) @ R,
                  w + 0.5 * h * k2[2])
            k3 = f(s3, fk)
            s4 = (p + h * k3[0], v + h * k3[1], exp_so3(h * s3[3]) @ R, w + h * k3[2])
            k4 = f(s4, fk)
            p = p + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
            w_avg = (w + 2 * s2[3] + 2 * s3[3] + s4[3]) / 6
            w = w + h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
            R = exp_so3(h * w_avg) @ R
        out["p"].append(p.copy())
        out["v"].append(v.copy())
        out["R"].append(R.copy())
        out["w"].append(w.copy())
        out["dtheta"].append(log_so3(R @ np.asarray(R0).T))
    return {key: np.array(val) for key, val in out.items()}
