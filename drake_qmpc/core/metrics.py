"""Metrics of a closed-loop run: tracking errors, QP solve times, fall detection.

The quantities are those the paper reports in Section IV: maximum and mean tracking errors
of x, y and the Euler angles (Sec. IV-B: "maximum tracking error in x ... 0.109 m", "mean
tracking errors in x and y ... 0.035 m and 0.023 m"), and the MPC computation times
("less than 0.18 ms every time and averagely 0.089 ms ... 83.5% ... less than 0.1 ms").

Pure numpy. Every returned value is a plain Python ``float``/``int``/``bool``/``None``, so the
results can be written with ``json.dump`` as they are.
"""

from __future__ import annotations

import numpy as np

from drake_qmpc.core.so3 import quat_wxyz_to_rotation, rotation_to_rpy, wrap_angle

__all__ = [
    "TRACKED_COORDINATES",
    "TRACKING_UNITS",
    "new_solve_rows",
    "resample",
    "rpy_of_quaternions",
    "solve_time_stats",
    "tracking_errors",
]

TRACKED_COORDINATES = ("x", "y", "z", "roll", "pitch", "yaw")
"""Keys of :func:`tracking_errors`, in the order of the columns of ``[p, rpy]``."""

TRACKING_UNITS = {"x": "m", "y": "m", "z": "m", "roll": "rad", "pitch": "rad", "yaw": "rad"}
"""Unit of each of :data:`TRACKED_COORDINATES`."""


def _as_series(name: str, a: np.ndarray, n: int | None, width: int | None) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    expected = (n,) if width is None else (n, width)
    if (
        a.ndim != len(expected)
        or (n is not None and a.shape[0] != n)
        or (width is not None and a.shape[1] != width)
    ):
        raise ValueError(f"{name} must have shape {expected}, got {a.shape}")
    return a


def time_mean(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Time average of the columns of y (N, m) over t (N,), by the trapezoid rule.

    Falls back to the sample mean when the log spans no time (one sample, or equal times).
    """
    span = t[-1] - t[0]
    if t.size < 2 or span <= 0.0:
        return y.mean(axis=0)
    dt = np.diff(t)[:, None]
    return (0.5 * (y[1:] + y[:-1]) * dt).sum(axis=0) / span


def tracking_errors(
    t: np.ndarray,
    p: np.ndarray,
    rpy: np.ndarray,
    p_ref: np.ndarray,
    rpy_ref: np.ndarray,
) -> dict[str, dict[str, float]]:
    """Maximum and mean absolute tracking errors of position and roll-pitch-yaw.

    The angle errors are wrapped to [-pi, pi) before taking their absolute value, so a
    reference yaw of 3.1 rad against a measured -3.1 rad is an error of 2 pi - 6.2 = 0.083 rad
    (the paper's "discontinuity in yaw is simply due to angle wrapping", Sec. IV-B). The mean
    is the time average (trapezoid rule over ``t``), so unevenly spaced logs are weighted by
    time; on a uniform grid it is the sample mean up to the half-weight of the end samples.

    Args:
        t: (N,) nondecreasing sample times [s], N >= 1.
        p: (N, 3) measured CoM or base position in the world [m].
        rpy: (N, 3) measured roll, pitch, yaw [rad] (wrapped or not).
        p_ref: (N, 3) reference position [m].
        rpy_ref: (N, 3) reference roll, pitch, yaw [rad] (wrapped or not).

    Returns:
        ``{"x": {"max": m, "mean": m}, "y": ..., "z": ..., "roll": {"max": rad, "mean": rad},
        "pitch": ..., "yaw": ...}`` with plain floats.

    Raises:
        ValueError: on empty input, mismatched shapes, or decreasing times.
    """
    t = _as_series("t", t, None, None)
    n = t.shape[0]
    if n == 0:
        raise ValueError("tracking_errors needs at least one sample, got an empty log")
    if np.any(np.diff(t) < 0.0):
        raise ValueError("t must be nondecreasing")
    p = _as_series("p", p, n, 3)
    rpy = _as_series("rpy", rpy, n, 3)
    p_ref = _as_series("p_ref", p_ref, n, 3)
    rpy_ref = _as_series("rpy_ref", rpy_ref, n, 3)
    err = np.abs(np.hstack([p - p_ref, wrap_angle(rpy - rpy_ref)]))
    maxima = err.max(axis=0)
    means = time_mean(t, err)
    return {
        key: {"max": float(maxima[j]), "mean": float(means[j])}
        for j, key in enumerate(TRACKED_COORDINATES)
    }


def rpy_of_quaternions(quat_wxyz: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw of a series of quaternions (Drake's convention, see ``core.so3``).

    Args:
        quat_wxyz: (N, 4) quaternions [w, x, y, z], not necessarily unit.

    Returns:
        (N, 3) roll, pitch, yaw [rad]; yaw wrapped to [-pi, pi].
    """
    q = _as_series("quat_wxyz", quat_wxyz, None, 4)
    rpy = np.zeros((q.shape[0], 3))
    for k, row in enumerate(q.tolist()):
        rpy[k] = rotation_to_rpy(quat_wxyz_to_rotation(row))
    return rpy


def resample(t: np.ndarray, t_src: np.ndarray, x_src: np.ndarray) -> np.ndarray:
    """Columns of ``x_src`` sampled at ``t_src``, linearly interpolated at the times ``t``.

    Returns ``x_src`` itself when the times agree (the logs of one simulation sampled at one
    rate); beyond the ends the end values are held. Interpolate only continuous signals (an
    unwrapped yaw, not a wrapped one).

    Args:
        t: (N,) times wanted [s].
        t_src: (M,) increasing sample times [s], M >= 1.
        x_src: (M, n) samples.

    Returns:
        (N, n) samples at ``t``.
    """
    t = _as_series("t", t, None, None)
    t_src = _as_series("t_src", t_src, None, None)
    x_src = np.asarray(x_src, dtype=float)
    if x_src.ndim != 2 or x_src.shape[0] != t_src.shape[0] or t_src.size == 0:
        raise ValueError(f"x_src must have shape ({t_src.shape[0]}, n), n >= 1, got "
                         f"{x_src.shape}")
    if t.shape == t_src.shape and np.array_equal(t, t_src):
        return x_src
    return np.column_stack([np.interp(t, t_src, x_src[:, j]) for j in range(x_src.shape[1])])


def new_solve_rows(n_solves: np.ndarray) -> np.ndarray:
    """Which samples of the MPC's solve log report a new QP solve.

    The log samples the MPC's output every MPC period, starting before the first solve (a
    count of 0 at t = 0); a sample reports a new solve when the running count of solves went
    up since the sample before.

    Args:
        n_solves: (N,) the running count of solves at each sample (``solve_info``'s
            ``n_solves`` column).

    Returns:
        (N,) bool mask.
    """
    counts = _as_series("n_solves", n_solves, None, None)
    return np.diff(np.concatenate([[0.0], counts])) > 0


def solve_time_stats(solve_times_s: np.ndarray, fallbacks: int) -> dict[str, float | int | None]:
    """Statistics of the MPC's QP solve times, in milliseconds as the paper reports them.

    Percentiles use numpy's default "linear" method (interpolation between order statistics,
    Hyndman-Fan type 7).

    Args:
        solve_times_s: (M,) wall-clock time of each solve [s], finite and >= 0; may be empty.
        fallbacks: number of solves whose result was replaced by a fallback (failed QP) [-].

    Returns:
        ``solves`` (int, M), ``mean_ms``, ``p50_ms``, ``p99_ms``, ``max_ms`` [ms],
        ``frac_under_0_1ms`` (fraction of solves strictly below 0.1 ms, in [0, 1]) and
        ``fallbacks`` (int). With no solves, the times and the fraction are ``None``.

    Raises:
        ValueError: for a negative or non-finite time, a non-1-D array, or negative fallbacks.
    """
    times = np.asarray(solve_times_s, dtype=float)
    if times.ndim != 1:
        raise ValueError(f"solve_times_s must be 1-D, got shape {times.shape}")
    if not np.all(np.isfinite(times)) or np.any(times < 0.0):
        raise ValueError("solve_times_s must be finite and >= 0")
    if int(fallbacks) != fallbacks or fallbacks < 0:
        raise ValueError(f"fallbacks must be a nonnegative integer, got {fallbacks}")
    stats: dict[str, float | int | None] = {"solves": int(times.size)}
    if times.size == 0:
        stats.update(mean_ms=None, p50_ms=None, p99_ms=None, max_ms=None, frac_under_0_1ms=None)
    else:
        ms = times * 1e3
        p50, p99 = np.percentile(ms, [50.0, 99.0])
        stats.update(
            mean_ms=float(ms.mean()),
            p50_ms=float(p50),
            p99_ms=float(p99),
            max_ms=float(ms.max()),
            frac_under_0_1ms=float(np.count_nonzero(times < 1e-4) / times.size),
        )
    stats["fallbacks"] = int(fallbacks)
    return stats
