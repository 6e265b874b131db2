"""Push recovery by stepping: when a standing robot's capture point leaves its support
polygon, it steps (a gait), and stands again once it has come to rest.

The instantaneous capture point of the linear inverted pendulum,
``xi = p_xy + v_xy / omega`` with ``omega = sqrt(g / h)`` (h the CoM's height above the
feet), is where the robot would have to put its feet to stop (Pratt et al., "Capture
point: a step toward humanoid push recovery", 2006). Standing, the feet cannot move: a
push that carries ``xi`` out of the polygon of the stance feet (less a ``margin``) tips
the robot over the polygon's edge, whatever the stance forces do. Stepping moves the
polygon: the gait's footholds (Raibert's heuristic, :mod:`drake_qmpc.core.foothold`) land
ahead of the motion, the MPC brakes, and the robot stands again once its speed has stayed
below ``calm_speed`` for ``calm_s``.

:func:`recovery_tick` is the whole rule, a pure function of the state and the inputs
(:class:`drake_qmpc.systems.push_recovery.PushRecovery` holds the state in its Context).
"""


import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.gait import GAIT_NAMES

GRAVITY = 9.81


@dataclass
class PushRecoveryConfig:
    """When a standing robot steps, with which gait, and when it stands again."""

    # Off by default: a standing robot never steps (the paper's behaviour).
    enabled: bool = False
    # The gait it steps with (a name of GAIT_NAMES), at a period of
    # period_factor * sqrt(h / g) [s] (h the robot's stance height: a pendulum's time, so a
    # tall robot steps slower; 2.0 gives table1 0.35 s, Go1 0.33 s, ANYmal C 0.46 s), unless
    # the command timeline's gaits give that gait's period; None: the gait table's period.
    gait: str = "trot"
    period_factor: float | None = 2.0
    # The capture point may come this close to the support polygon's edge [m] (> 0: steps
    # before the edge; < 0: lets it pass the edge by that much).
    margin: float = 0.0
    # It stands again once its horizontal speed has stayed below calm_speed [m/s] for
    # calm_s [s], and not before it has stepped for min_step_s [s].
    calm_speed: float = 0.15
    calm_s: float = 0.5
    min_step_s: float = 0.6

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        if self.gait not in GAIT_NAMES or self.gait == "stand":
            raise ValueError(f"gait must be a stepping gait of {', '.join(GAIT_NAMES[1:])}, "
                             f"got {self.gait!r}")
        if self.period_factor is not None and not (math.isfinite(self.period_factor)
                                                   and self.period_factor > 0):
            raise ValueError(f"period_factor must be > 0 (or null), got {self.period_factor}")
        if not math.isfinite(self.margin):
            raise ValueError(f"margin must be finite [m], got {self.margin}")
        for name in ("calm_speed", "calm_s", "min_step_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, got {value}")


def stepping_period(cfg: PushRecoveryConfig, stance_height: float) -> float | None:
    """The stepping gait's period [s] for a robot standing ``stance_height`` [m] high, or
    None (the gait's own)."""
    if cfg.period_factor is None:
        return None
    return cfg.period_factor * math.sqrt(stance_height / GRAVITY)


def capture_point(p_xy, v_xy, height: float) -> np.ndarray:
    """The instantaneous capture point ``p + v / sqrt(g / h)`` (2,) [m]."""
    omega = math.sqrt(GRAVITY / max(float(height), 1e-6))
    return np.asarray(p_xy, dtype=float) + np.asarray(v_xy, dtype=float) / omega


def support_margin(point, feet_xy) -> float:
    """The signed distance [m] from ``point`` (2,) to the edge of the convex hull of the
    feet ``feet_xy`` (n, 2): > 0 inside, < 0 outside (for fewer than 3 feet, minus the
    distance to the segment or point they span)."""
    pts = np.asarray(feet_xy, dtype=float).reshape(-1, 2)
    q = np.asarray(point, dtype=float)
    hull = _convex_hull(pts)
    if len(hull) < 3:
        if len(hull) == 1:
            return -float(np.linalg.norm(q - hull[0]))
        a, b = hull[0], hull[1]
        s = np.clip(np.dot(q - a, b - a) / max(np.dot(b - a, b - a), 1e-12), 0.0, 1.0)
        return -float(np.linalg.norm(q - (a + s * (b - a))))
    inside = math.inf
    outside = 0.0
    for i in range(len(hull)):  # counter-clockwise: the inside is left of each edge
        a, b = hull[i], hull[(i + 1) % len(hull)]
        e = b - a
        length = float(np.linalg.norm(e))
        d = float(e[0] * (q[1] - a[1]) - e[1] * (q[0] - a[0])) / length  # left: > 0
        inside = min(inside, d)
        if d < 0:
            s = np.clip(np.dot(q - a, e) / (length * length), 0.0, 1.0)
            outside = max(outside, float(np.linalg.norm(q - (a + s * e))))
    return inside if inside >= 0 else -outside


def _convex_hull(pts: np.ndarray) -> np.ndarray:
    """The convex hull of 2D points, counter-clockwise (Andrew's monotone chain)."""
    pts = np.unique(pts, axis=0)
    if len(pts) <= 2:
        return pts
    order = pts[np.lexsort((pts[:, 1], pts[:, 0]))]

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in order:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in order[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def recovery_tick(state, t: float, standing: bool, p_xy, v_xy, height: float, feet_xy,
                  cfg: PushRecoveryConfig) -> tuple[np.ndarray, bool]:
    """The recovery's state after this tick and whether the robot steps now.

    Args:
        state: (3,) [stepping (0/1), stepping since [s], calm since [s] (NaN: not calm)].
        t: the time [s]; standing: the gait asked for is ``stand``.
        p_xy, v_xy: the base's estimated position and velocity in world (2,) [m, m/s];
            height: its height above the feet [m].
        feet_xy: the stance feet's contact points (n, 2) in world [m].
        cfg: the recovery's settings.

    Returns:
        The new state and whether to step (gait ``cfg.gait``) in place of standing.
    """
    s = np.asarray(state, dtype=float).copy()
    values = np.concatenate([np.ravel(p_xy), np.ravel(v_xy), [height]])
    if not standing or not np.all(np.isfinite(values)):
        s[:] = (0.0, math.nan, math.nan)  # asked to walk (or blind): the gait asked for
        return s, False
    speed = float(np.hypot(*np.ravel(v_xy)))
    if s[0] < 0.5:
        feet = np.asarray(feet_xy, dtype=float).reshape(-1, 2)
        feet = feet[np.all(np.isfinite(feet), axis=1)]
        xi = capture_point(p_xy, v_xy, height)
        if len(feet) and support_margin(xi, feet) < cfg.margin:
            s[:] = (1.0, t, math.nan)
            return s, True
        return s, False
    # Stepping: calm long enough (and stepped long enough), then stand.
    if speed < cfg.calm_speed:
        if not math.isfinite(s[2]):
            s[2] = t
    else:
        s[2] = math.nan
    if t - s[1] >= cfg.min_step_s and math.isfinite(s[2]) and t - s[2] >= cfg.calm_s:
        s[:] = (0.0, math.nan, math.nan)
        return s, False
    return s, True
