"""Time profiles: the quintic smoothstep, a smooth window built from it, the trapezoid.

The paper's reference trajectories (:mod:`drake_qmpc.core.experiments`) ramp their speeds
and amplitudes with these, and the swing feet
(:func:`drake_qmpc.core.foothold.swing_trajectory`) follow the smoothstep from lift-off to
touchdown.
"""

import numpy as np

from drake_qmpc.core.jit import jitable

__all__ = ["envelope", "quintic_smoothstep", "smootherstep", "trapezoid", "trapezoid_duration"]


@jitable
def quintic_smoothstep(x):
    """The quintic smoothstep ``S(x) = 10x^3 - 15x^4 + 6x^5`` and its derivative ``S'(x)``.

    S rises from S(0) = 0 to S(1) = 1 with zero first and second derivatives at both
    ends, so a signal shaped by it is C2 where it starts and ends (the ramps of the
    references, the swing feet of :func:`drake_qmpc.core.foothold.swing_trajectory`).

    Args:
        x: a float or an array, in [0, 1] (not clipped); a float stays on floats (the
            500 Hz swing path).

    Returns:
        S(x) and S'(x), floats or arrays like ``x``.
    """
    x2 = x * x
    return x2 * x * (10.0 - 15.0 * x + 6.0 * x2), 30.0 * x2 * (1.0 - x) ** 2


def smootherstep(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`quintic_smoothstep` on x clipped to [0, 1], and its integral.

    Returns:
        S, dS/dx, and the integral of S from 0 to x.
    """
    x = np.clip(x, 0.0, 1.0)
    s, ds = quintic_smoothstep(x)
    return s, ds, x**4 * (2.5 + x * (-3.0 + x))


def envelope(tau: np.ndarray, length: float, ramp: float) -> tuple[np.ndarray, np.ndarray]:
    """Smooth window on [0, length]: quintic rise over ``ramp``, 1, quintic fall over ``ramp``.

    Args:
        tau: (N,) local time [s]; the window is 0 outside [0, length].
        length: window length [s], >= 2 ramp.
        ramp: ramp length [s].

    Returns:
        e (N,) [-] and de/dtau (N,) [1/s].
    """
    s_in, ds_in, _ = smootherstep(tau / ramp)
    s_out, ds_out, _ = smootherstep((length - tau) / ramp)
    return s_in * s_out, (ds_in * s_out - s_in * ds_out) / ramp


def trapezoid_duration(distance: float, v_max: float, a_max: float) -> float:
    """Duration [s] of a rest-to-rest trapezoidal (or triangular) profile over ``distance``."""
    if distance >= v_max**2 / a_max:
        return distance / v_max + v_max / a_max
    return 2.0 * np.sqrt(distance / a_max)


def trapezoid(
    tau: np.ndarray, distance: float, v_max: float, a_max: float
) -> tuple[np.ndarray, np.ndarray]:
    """Rest-to-rest trapezoidal velocity profile, triangular if v_max cannot be reached.

    Args:
        tau: (N,) local time [s]; clipped to [0, duration].
        distance: travel >= 0 [m or rad].
        v_max: peak rate [m/s or rad/s].
        a_max: acceleration and deceleration [m/s^2 or rad/s^2].

    Returns:
        s (N,) travel and s_dot (N,) rate, with s(duration) = distance and rate 0 at both ends.
    """
    v_peak = min(v_max, np.sqrt(distance * a_max))
    t_acc = v_peak / a_max
    total = trapezoid_duration(distance, v_max, a_max)
    t_dec = total - t_acc
    tau = np.clip(tau, 0.0, total)
    s = np.where(
        tau < t_acc,
        0.5 * a_max * tau**2,
        np.where(
            tau < t_dec,
            0.5 * a_max * t_acc**2 + v_peak * (tau - t_acc),
            distance - 0.5 * a_max * (total - tau) ** 2,
        ),
    )
    s_dot = np.minimum.reduce([a_max * tau, np.full_like(tau, v_peak), a_max * (total - tau)])
    return s, s_dot

