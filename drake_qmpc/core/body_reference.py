"""The body reference: a trajectory of the CoM and the attitude, stored on a time grid.

The paper generates the CoM and attitude references offline "so that results of repetitive
trials on the same locomotion can be compared" (Sec. IV-A). Here every reference is sampled
once, deterministically, on a uniform time grid (1 ms by default) and stored as arrays; the
controller then reads it with cheap vectorized linear interpolation (:meth:`BodyReference.eval_many`
is called at 500 Hz for the 10 points of the MPC horizon). The paper's trajectories that fill
it are built in :mod:`drake_qmpc.core.experiments`.

Conventions: positions and velocities are of the CoM C in the world frame W [m, m/s];
attitude is Drake's roll-pitch-yaw, ``R_WB = Rz(yaw) Ry(pitch) Rx(roll)``; yaw is stored and
returned *unwrapped* (continuous: a full counterclockwise lap ends at yaw = 2 pi), so wrap it
with :func:`drake_qmpc.core.so3.wrap_angle` before comparing with a measured, wrapped yaw.
The angular velocity ``w_WB_W`` is computed exactly from the interpolated angles and rates.
"""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from drake_qmpc.core.grid import GridWindow
from drake_qmpc.core.so3 import rpy_rates_to_angular_velocity, rpy_to_rotation

__all__ = ["BodyReference", "BodySample", "GridSampler"]


@dataclass(frozen=True)
class BodySample:
    """The body reference at one time (arrays of shape (3,)) or at K times (shape (K, 3)).

    Attributes:
        t: () or (K,) sample times [s].
        p_WC: (3,) or (K, 3) CoM position in the world frame [m].
        v_WC: (3,) or (K, 3) CoM velocity in the world frame [m/s].
        rpy: (3,) or (K, 3) roll, pitch, yaw [rad]; yaw is unwrapped (continuous).
        rpy_dot: (3,) or (K, 3) time derivatives of roll, pitch, yaw [rad/s].
        w_WB_W: (3,) or (K, 3) angular velocity of the body in the world, expressed in the
            world frame [rad/s].
        R_WB: (3, 3) or (K, 3, 3) body orientation, ``Rz(yaw) Ry(pitch) Rx(roll)``.
    """

    t: np.ndarray
    p_WC: np.ndarray
    v_WC: np.ndarray
    rpy: np.ndarray
    rpy_dot: np.ndarray
    w_WB_W: np.ndarray
    R_WB: np.ndarray


class BodyReference:
    """A body reference stored on a uniform time grid, read by linear interpolation.

    Before ``t = 0`` the reference holds the first pose, after :attr:`duration` the final
    pose, both with zero velocity. Yaw is unwrapped at construction, so it is continuous
    even if the given samples were wrapped to [-pi, pi).

    Args:
        times: (N,) uniformly spaced sample times starting at 0 [s], N >= 2.
        p_WC: (N, 3) CoM positions in the world frame [m].
        v_WC: (N, 3) CoM velocities in the world frame [m/s].
        rpy: (N, 3) roll, pitch, yaw [rad].
        rpy_dot: (N, 3) their time derivatives [rad/s].
        name: label of the scenario, for logs and plots.

    Raises:
        ValueError: if the shapes disagree or the grid is not uniform and starting at 0.
    """

    def __init__(
        self,
        times: np.ndarray,
        p_WC: np.ndarray,
        v_WC: np.ndarray,
        rpy: np.ndarray,
        rpy_dot: np.ndarray,
        *,
        name: str = "",
    ) -> None:
        times = np.asarray(times, dtype=float)
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"times must be a 1-D array of >= 2 samples, got shape {times.shape}")
        h = (times[-1] - times[0]) / (times.size - 1)
        if times[0] != 0.0 or h <= 0.0 or not np.allclose(np.diff(times), h, rtol=1e-9, atol=1e-12):
            raise ValueError("times must be uniformly spaced, increasing, and start at 0")
        arrays = {"p_WC": p_WC, "v_WC": v_WC, "rpy": rpy, "rpy_dot": rpy_dot}
        for key, value in arrays.items():
            value = np.asarray(value, dtype=float)
            if value.shape != (times.size, 3):
                raise ValueError(f"{key} must have shape ({times.size}, 3), got {value.shape}")
            arrays[key] = value
        rpy_c = arrays["rpy"].copy()
        rpy_c[:, 2] = np.unwrap(rpy_c[:, 2])
        self._h = float(h)
        self._n = times.size
        self._times = times.copy()
        # One (N, 12) table [p, v, rpy, rpy_dot] so interpolation is a single gather.
        self._table = np.hstack([arrays["p_WC"], arrays["v_WC"], rpy_c, arrays["rpy_dot"]])
        self._times.setflags(write=False)
        self._table.setflags(write=False)
        self.name = name

    @property
    def duration(self) -> float:
        """Time of the last sample [s]; the final pose is held afterwards."""
        return float(self._times[-1])

    @property
    def sample_period(self) -> float:
        """Spacing of the stored grid [s]."""
        return self._h

    @property
    def times(self) -> np.ndarray:
        """(N,) read-only grid times [s]."""
        return self._times

    def eval_many(self, times: np.ndarray) -> BodySample:
        """The reference at K times, by linear interpolation on the grid.

        Args:
            times: (K,) query times [s], in any order; outside [0, duration] the first or
                final pose is held with zero velocity.

        Returns:
            A :class:`BodySample` with (K,) times, (K, 3) vectors and (K, 3, 3) rotations.
        """
        t = np.atleast_1d(np.asarray(times, dtype=float))
        u = t / self._h
        i = np.clip(np.floor(u).astype(np.intp), 0, self._n - 2)
        a = np.clip(u - i, 0.0, 1.0)[:, None]
        y = self._table[i] * (1.0 - a) + self._table[i + 1] * a
        outside = (t < 0.0) | (t > self._times[-1])
        if np.any(outside):
            y[outside, 3:6] = 0.0
            y[outside, 9:12] = 0.0
        rpy, rpy_dot = y[:, 6:9], y[:, 9:12]
        return BodySample(
            t=t,
            p_WC=y[:, 0:3],
            v_WC=y[:, 3:6],
            rpy=rpy,
            rpy_dot=rpy_dot,
            w_WB_W=rpy_rates_to_angular_velocity(rpy, rpy_dot),
            R_WB=rpy_to_rotation(rpy),
        )

    def eval(self, t: float) -> BodySample:
        """The reference at one time ``t`` [s]: a :class:`BodySample` of (3,) vectors."""
        s = self.eval_many(np.array([float(t)]))
        return BodySample(
            t=s.t[0],
            p_WC=s.p_WC[0],
            v_WC=s.v_WC[0],
            rpy=s.rpy[0],
            rpy_dot=s.rpy_dot[0],
            w_WB_W=s.w_WB_W[0],
            R_WB=s.R_WB[0],
        )

    def __repr__(self) -> str:
        return (
            f"BodyReference(name={self.name!r}, duration={self.duration:.3f} s, "
            f"sample_period={self._h * 1e3:.3f} ms)"
        )


class GridSampler:
    """A :class:`BodyReference` read on the time grid ``j * period`` through a
    :class:`~drake_qmpc.core.grid.GridWindow` (one ``eval_many`` per window of grid points;
    a time off the grid is evaluated directly).

    Args:
        reference: the reference.
        period: grid spacing [s], > 0.
        window: grid points sampled at once (at least what one read spans).
    """

    #: Columns of a row: p_WC, v_WC, rpy, rpy_dot, w_WB_W (3 each), R_WB (9, row-major).
    COLUMNS: ClassVar[dict[str, slice]] = {
        "p_WC": slice(0, 3), "v_WC": slice(3, 6), "rpy": slice(6, 9), "rpy_dot": slice(9, 12),
        "w_WB_W": slice(12, 15), "R_WB": slice(15, 24)}

    def __init__(self, reference: BodyReference, period: float, window: int = 500) -> None:
        self._ref = reference
        self._grid = GridWindow(lambda times: self._rows_of(reference.eval_many(times)),
                                period, window)

    @property
    def windows_sampled(self) -> int:
        return self._grid.windows_evaluated

    @staticmethod
    def _rows_of(s: BodySample) -> np.ndarray:
        return np.hstack([s.p_WC, s.v_WC, s.rpy, s.rpy_dot, s.w_WB_W,
                          s.R_WB.reshape(-1, 9)])

    def row(self, t: float) -> np.ndarray:
        """(24,) read-only row (see :attr:`COLUMNS`) of the reference at time t."""
        row = self._grid.row(t)
        if row is None:
            return self._rows_of(self._ref.eval_many(np.array([float(t)])))[0]
        return row

    def rows(self, times: np.ndarray) -> np.ndarray:
        """(n, 24) rows of the reference at the times ``times`` (n,); a read-only view
        when they are evenly spaced on the grid."""
        times = np.asarray(times, dtype=float)
        rows = self._grid.rows(times)
        return self._rows_of(self._ref.eval_many(times)) if rows is None else rows
