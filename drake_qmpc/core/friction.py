"""The friction-pyramid and normal-force constraint (5) of the paper, and how Drake's contact
friction combines (the ground friction that gives a foot-ground coefficient)."""

from __future__ import annotations

import numpy as np

from drake_qmpc.errors import ConfigError


def tangent_basis(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit normal n and two orthonormal tangents (o, t) with o x t = n.

    Args:
        normal: (3,) contact normal in world (need not be unit length, must be nonzero).
    """
    n = np.asarray(normal, dtype=float).reshape(3)
    norm = np.linalg.norm(n)
    if not np.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"normal must be a nonzero finite 3-vector, got {normal}")
    n = n / norm
    # Seed with the world axis least aligned with n; for n = z this gives o = x, t = y.
    seed = np.eye(3)[int(np.argmin(np.abs(n)))]
    if abs(n[2]) > 0.9:
        seed = np.array([1.0, 0.0, 0.0])
    o = seed - np.dot(seed, n) * n
    o /= np.linalg.norm(o)
    t = np.cross(n, o)
    return n, o, t


def friction_pyramid(mu: float, normal=(0.0, 0.0, 1.0), f_min: float = 0.0,
                     f_max: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """N_i and b_i of Eq. (5): ``N_i^T f_i <= b_i``.

    ``N_i = -[mu n - o, mu n + o, mu n - t, mu n + t, n, -n]`` and
    ``b_i = [0, 0, 0, 0, -f^L, f^U]``: four faces of the friction pyramid and the
    bounds ``f^L <= n.f <= f^U`` on the normal force. A swing foot has f^L = f^U = 0.

    Args:
        mu: friction coefficient mu_i >= 0.
        normal: (3,) contact normal in world.
        f_min: f^L >= 0 [N].
        f_max: f^U >= f^L [N] (may be inf).

    Returns:
        N: (3, 6), b: (6,).
    """
    mu = float(mu)
    if not np.isfinite(mu) or mu < 0.0:
        raise ValueError(f"mu must be a finite nonnegative number, got {mu}")
    if not (np.isfinite(f_min) and f_min >= 0.0):
        raise ValueError(f"f_min must be finite and nonnegative, got {f_min}")
    if np.isnan(f_max) or f_max < f_min:
        raise ValueError(f"f_max must be >= f_min, got f_max={f_max}, f_min={f_min}")
    n, o, t = tangent_basis(normal)
    N = -np.column_stack([mu * n - o, mu * n + o, mu * n - t, mu * n + t, n, -n])
    b = np.array([0.0, 0.0, 0.0, 0.0, -float(f_min), float(f_max)])
    return N, b


def friction_violation(forces, contact, mu: float, normal=(0.0, 0.0, 1.0),
                       f_min: float = 0.0, f_max: float = np.inf) -> float:
    """Largest violation [N] of (5) over a set of forces (0 when all constraints hold).

    Args:
        forces: (..., n_feet, 3) world contact forces [N].
        contact: (..., n_feet) bool, True for stance; a swing foot must carry zero force.
    """
    forces = np.asarray(forces, dtype=float)
    contact = np.asarray(contact, dtype=bool)
    N, b = friction_pyramid(mu, normal, f_min, f_max)
    rows = forces @ N  # (..., n_feet, 6)
    stance_viol = np.max(rows - b, axis=-1)
    swing_viol = np.max(np.abs(forces), axis=-1)
    viol = np.where(contact, stance_viol, swing_viol)
    return float(max(0.0, np.max(viol))) if viol.size else 0.0


def effective_to_ground_friction(mu_effective: float, mu_foot: float) -> float:
    """Ground friction that gives ``mu_effective`` against a foot of ``mu_foot``.

    Drake combines two geometries' friction as ``2 mu1 mu2 / (mu1 + mu2)``.
    """
    if not 0 < mu_effective < 2 * mu_foot:
        raise ConfigError(f"friction {mu_effective} is not reachable with feet of mu "
                          f"{mu_foot} (must be below {2 * mu_foot})")
    return mu_effective * mu_foot / (2 * mu_foot - mu_effective)
