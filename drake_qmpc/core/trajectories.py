"""Offline body reference trajectories for the experiments of Section IV of the paper.

The paper generates the CoM and attitude references offline "so that results of repetitive
trials on the same locomotion can be compared" (Sec. IV-A). Here every reference is sampled
once, deterministically, on a uniform time grid (1 ms by default) and stored as arrays; the
controller then reads it with cheap vectorized linear interpolation (:meth:`BodyReference.eval_many`
is called at 500 Hz for the 10 points of the MPC horizon).

Trajectories (each built from a dataclass of parameters, see :func:`make_reference` and the
tagged union :data:`ReferenceParams` a scenario holds):

- ``stand``: constant pose at ``(0, 0, h0)``, zero attitude; also the reference of trotting
  in place (the gait makes the robot trot).
- ``trot_straight`` (Sec. IV-B): trot 2 m forward, turn around clockwise, trot back to the
  start, turn around counterclockwise. Trapezoidal speed and yaw-rate profiles.
- ``stand_attitude`` (Sec. IV-C): while standing, roll, then pitch, then yaw oscillations,
  then a mixed oscillation of all three.
- ``trot_circle_attitude`` (Sec. IV-D): trot a circle of radius 1 m while following a
  periodic mixed roll and pitch oscillation.

Conventions: positions and velocities are of the CoM C in the world frame W [m, m/s];
attitude is Drake's roll-pitch-yaw, ``R_WB = Rz(yaw) Ry(pitch) Rx(roll)``; yaw is stored and
returned *unwrapped* (continuous: a full counterclockwise lap ends at yaw = 2 pi), so wrap it
with :func:`drake_qmpc.core.so3.wrap_angle` before comparing with a measured, wrapped yaw.
The angular velocity ``w_WB_W`` is computed exactly from the interpolated angles and rates.
"""

from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any, ClassVar, TypeVar, get_args

import numpy as np

from drake_qmpc.core.command import CommandTimelineParams
from drake_qmpc.core.grid import GridWindow
from drake_qmpc.core.so3 import rpy_rates_to_angular_velocity, rpy_to_rotation

__all__ = [
    "REFERENCE_BUILDERS",
    "BodyReference",
    "BodySample",
    "GridSampler",
    "ReferenceParams",
    "StandAttitudeParams",
    "StandParams",
    "TrotCircleAttitudeParams",
    "TrotStraightParams",
    "make_reference",
    "quintic_smoothstep",
    "stand",
    "stand_attitude",
    "trot_circle_attitude",
    "trot_straight",
]


# --------------------------------------------------------------------------------------
# Samples and the stored reference
# --------------------------------------------------------------------------------------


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


# --------------------------------------------------------------------------------------
# Parameters of the builders
# --------------------------------------------------------------------------------------
#
# One dataclass per trajectory. A scenario's ``reference`` is one of them (the tagged union
# :data:`ReferenceParams`), so a YAML file selects the trajectory by the tag, e.g.
# ``reference: !TrotStraightParams {cruise_speed: 0.4}``. They are plain (not frozen)
# dataclasses because Drake's YAML loader assigns fields one by one; ``validate()``
# checks them, and every builder calls it.


def _require_positive(obj: Any, *names: str) -> None:
    for n in names:
        value = getattr(obj, n)
        if not value > 0.0:
            raise ValueError(f"{n} must be > 0, got {value}")


def _require_nonnegative(obj: Any, *names: str) -> None:
    for n in names:
        value = getattr(obj, n)
        if not value >= 0.0:
            raise ValueError(f"{n} must be >= 0, got {value}")


@dataclass
class StandParams:
    """Parameters of :func:`stand`: a constant pose, also the body reference of trotting
    in place (the gait, not the reference, makes the robot step)."""

    #: Name of the trajectory (and of the :class:`BodyReference` it builds).
    name: ClassVar[str] = "stand"

    duration: float = 5.0  # length of the reference [s]
    base_height: float = 0.30  # nominal CoM height h0 above the ground [m]
    sample_period: float = 0.001  # largest spacing of the stored grid [s]

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        _require_positive(self, "duration", "base_height", "sample_period")


@dataclass
class TrotStraightParams:
    """Parameters of :func:`trot_straight` (Sec. IV-B)."""

    name: ClassVar[str] = "trot_straight"

    settle_time: float = 1.0  # standing still at the start [s]
    distance: float = 2.0  # length of each straight leg [m]
    cruise_speed: float = 0.5  # peak forward speed of the trapezoid [m/s]
    acceleration: float = 0.5  # forward acceleration and deceleration of the trapezoid [m/s^2]
    yaw_rate: float = 0.6  # peak yaw rate of the turns' trapezoid [rad/s]
    yaw_acceleration: float = 0.6  # yaw acceleration and deceleration of the turns [rad/s^2]
    pause_time: float = 0.0  # standing still between consecutive legs and turns [s]
    hold_time: float = 1.0  # standing still after the last turn [s]
    base_height: float = 0.30  # nominal CoM height h0 above the ground [m]
    sample_period: float = 0.001  # largest spacing of the stored grid [s]

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        _require_positive(
            self,
            "distance",
            "cruise_speed",
            "acceleration",
            "yaw_rate",
            "yaw_acceleration",
            "base_height",
            "sample_period",
        )
        _require_nonnegative(self, "settle_time", "pause_time", "hold_time")


@dataclass
class StandAttitudeParams:
    """Parameters of :func:`stand_attitude` (Sec. IV-C).

    Each oscillation is ``A e(tau) sin(2 pi tau / period + phase)`` with a smooth envelope
    ``e`` that rises 0 -> 1 over ``ramp_time``, stays at 1 for ``full_periods`` periods and
    falls 1 -> 0 over ``ramp_time`` (see :func:`stand_attitude`).
    """

    name: ClassVar[str] = "stand_attitude"

    settle_time: float = 1.0  # standing still before the first oscillation [s]
    roll_amplitude: float = np.pi / 7  # full amplitude of the roll oscillation [rad]
    pitch_amplitude: float = np.pi / 7  # full amplitude of the pitch oscillation [rad]
    yaw_amplitude: float = np.pi / 6  # full amplitude of the yaw oscillation [rad]
    period: float = 2.5  # period of every sine [s]
    full_periods: float = 2.0  # number of periods at full amplitude per oscillation [-]
    ramp_time: float = 1.25  # length of the envelope's ramp in, and of its ramp out [s]
    gap_time: float = 0.5  # standing still between consecutive oscillations [s]
    mixed_roll_phase: float = 0.0  # phase of roll in the mixed oscillation [rad]
    mixed_pitch_phase: float = 2.0 * np.pi / 3.0  # phase of pitch in the mixed oscillation [rad]
    mixed_yaw_phase: float = 4.0 * np.pi / 3.0  # phase of yaw in the mixed oscillation [rad]
    hold_time: float = 1.0  # standing still after the mixed oscillation [s]
    base_height: float = 0.30  # nominal CoM height h0 above the ground [m]
    sample_period: float = 0.001  # largest spacing of the stored grid [s]

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        _require_positive(self, "period", "full_periods", "ramp_time", "base_height")
        _require_positive(self, "sample_period")
        _require_nonnegative(
            self,
            "settle_time",
            "roll_amplitude",
            "pitch_amplitude",
            "yaw_amplitude",
            "gap_time",
            "hold_time",
        )


@dataclass
class TrotCircleAttitudeParams:
    """Parameters of :func:`trot_circle_attitude` (Sec. IV-D).

    The circle starts at the origin with heading +x and has its center at ``(0, radius)``,
    so the robot turns counterclockwise with its yaw along the tangent.
    """

    name: ClassVar[str] = "trot_circle_attitude"

    settle_time: float = 1.0  # standing still at the start [s]
    radius: float = 1.0  # radius of the circle [m]
    speed: float = 0.4  # tangential cruise speed [m/s]
    speed_ramp_time: float = 2.0  # smooth speed ramp up at the start, and down at the end [s]
    laps: float = 1.0  # number of laps around the circle [-]
    roll_amplitude: float = np.pi / 10  # full amplitude of the roll oscillation [rad]
    pitch_amplitude: float = np.pi / 10  # full amplitude of the pitch oscillation [rad]
    period: float = 2.0  # period of the roll and pitch sines [s]
    roll_phase: float = 0.0  # phase of the roll sine [rad]
    pitch_phase: float = np.pi / 2  # phase of the pitch sine [rad]; pi/2: a quarter period ahead
    attitude_ramp_time: float = 2.0  # smooth amplitude ramp in at the start, out at the end [s]
    hold_time: float = 1.0  # standing still after the lap(s) [s]
    base_height: float = 0.30  # nominal CoM height h0 above the ground [m]
    sample_period: float = 0.001  # largest spacing of the stored grid [s]

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        _require_positive(
            self, "radius", "speed", "speed_ramp_time", "laps", "period", "attitude_ramp_time"
        )
        _require_positive(self, "base_height", "sample_period")
        _require_nonnegative(self, "settle_time", "roll_amplitude", "pitch_amplitude", "hold_time")
        move_time = self.laps * 2.0 * np.pi * self.radius / self.speed + self.speed_ramp_time
        if move_time < 2.0 * self.speed_ramp_time:
            raise ValueError(
                "laps: the lap(s) are too short for the speed ramps; increase laps or "
                "radius, lower speed, or shorten speed_ramp_time"
            )
        if move_time < 2.0 * self.attitude_ramp_time:
            raise ValueError(
                "attitude_ramp_time: the motion is shorter than the two attitude ramps; "
                "shorten attitude_ramp_time"
            )


ReferenceParams = (StandParams | TrotStraightParams | StandAttitudeParams
                   | TrotCircleAttitudeParams | CommandTimelineParams)
"""The parameters of any trajectory: a tagged union, as Drake's YAML loader reads it (the
tag names the class, e.g. ``!TrotStraightParams {}``; an untagged mapping is the first,
:class:`StandParams`). :class:`~drake_qmpc.core.command.CommandTimelineParams` is a
velocity-command timeline in place of an offline trajectory (the diagram follows it in
closed loop; :func:`make_reference` does not build it)."""


# --------------------------------------------------------------------------------------
# Profiles
# --------------------------------------------------------------------------------------


def _grid(duration: float, sample_period: float) -> np.ndarray:
    """Uniform grid on [0, duration] with spacing <= sample_period [s]."""
    n = int(np.ceil(duration / sample_period - 1e-9)) + 1
    return np.linspace(0.0, duration, max(n, 2))


def quintic_smoothstep(x):
    """The quintic smoothstep ``S(x) = 10x^3 - 15x^4 + 6x^5`` and its derivative ``S'(x)``.

    S rises from S(0) = 0 to S(1) = 1 with zero first and second derivatives at both
    ends, so a signal shaped by it is C2 where it starts and ends (the reference ramps
    here, the swing feet of :func:`drake_qmpc.core.foothold.swing_trajectory`).

    Args:
        x: a float or an array, in [0, 1] (not clipped); a float stays on floats (the
            500 Hz swing path).

    Returns:
        S(x) and S'(x), floats or arrays like ``x``.
    """
    x2 = x * x
    return x2 * x * (10.0 - 15.0 * x + 6.0 * x2), 30.0 * x2 * (1.0 - x) ** 2


def _smootherstep(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`quintic_smoothstep` on x clipped to [0, 1], and its integral.

    Returns:
        S, dS/dx, and the integral of S from 0 to x.
    """
    x = np.clip(x, 0.0, 1.0)
    s, ds = quintic_smoothstep(x)
    return s, ds, x**4 * (2.5 + x * (-3.0 + x))


def _envelope(tau: np.ndarray, length: float, ramp: float) -> tuple[np.ndarray, np.ndarray]:
    """Smooth window on [0, length]: quintic rise over ``ramp``, 1, quintic fall over ``ramp``.

    Args:
        tau: (N,) local time [s]; the window is 0 outside [0, length].
        length: window length [s], >= 2 ramp.
        ramp: ramp length [s].

    Returns:
        e (N,) [-] and de/dtau (N,) [1/s].
    """
    s_in, ds_in, _ = _smootherstep(tau / ramp)
    s_out, ds_out, _ = _smootherstep((length - tau) / ramp)
    return s_in * s_out, (ds_in * s_out - s_in * ds_out) / ramp


def _trapezoid_duration(distance: float, v_max: float, a_max: float) -> float:
    """Duration [s] of a rest-to-rest trapezoidal (or triangular) profile over ``distance``."""
    if distance >= v_max**2 / a_max:
        return distance / v_max + v_max / a_max
    return 2.0 * np.sqrt(distance / a_max)


def _trapezoid(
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
    total = _trapezoid_duration(distance, v_max, a_max)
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


def _standing_arrays(n: int, base_height: float) -> tuple[np.ndarray, ...]:
    p = np.zeros((n, 3))
    p[:, 2] = base_height
    return p, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))


# --------------------------------------------------------------------------------------
# Builders
# --------------------------------------------------------------------------------------

_P = TypeVar("_P")


def _resolve(cls: type[_P], params: _P | None, overrides: dict[str, Any]) -> _P:
    """Start from ``params`` (or the defaults), replace the fields named in ``overrides``,
    and validate the result."""
    if params is None:
        params = cls()
    elif not isinstance(params, cls):
        raise ValueError(f"params must be a {cls.__name__}, got {type(params).__name__}")
    known = {f.name for f in fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} parameter(s) {unknown}; known: {sorted(known)}")
    params = replace(params, **overrides)  # type: ignore[type-var]
    params.validate()  # type: ignore[attr-defined]
    return params


def stand(params: StandParams | None = None, /, **overrides: Any) -> BodyReference:
    """Standing still: CoM at ``(0, 0, h0)``, zero attitude, for ``duration``.

    It is also the body reference of trotting in place: the gait makes the robot step.

    Args:
        params: the parameters; defaults to ``StandParams()``.
        **overrides: fields of :class:`StandParams` to replace, e.g. ``duration=3.0``.
    """
    prm = _resolve(StandParams, params, overrides)
    t = _grid(prm.duration, prm.sample_period)
    return BodyReference(t, *_standing_arrays(t.size, prm.base_height), name=prm.name)


def trot_straight(params: TrotStraightParams | None = None, /, **overrides: Any) -> BodyReference:
    """Sec. IV-B: trot forward, turn around clockwise, trot back, turn around counterclockwise.

    Timeline (defaults in brackets, total 24.47 s): stand ``settle_time`` [1 s]; walk
    ``distance`` [2 m] along +x with a trapezoidal speed profile (``cruise_speed`` [0.5 m/s]
    reached at ``acceleration`` [0.5 m/s^2]: 1 s up, 3 s cruise, 1 s down, 5 s); turn in
    place by -pi (clockwise seen from above) with a trapezoidal yaw-rate profile
    (``yaw_rate`` [0.6 rad/s] at ``yaw_acceleration`` [0.6 rad/s^2]: 1 s up, 4.24 s cruise,
    1 s down, 6.24 s); walk ``distance`` forward in the body frame, i.e. along -x, back to
    x = 0 (5 s); turn by +pi back to yaw 0 (6.24 s); stand ``hold_time`` [1 s]. An optional
    ``pause_time`` [0 s] separates consecutive legs. Roll and pitch are zero; the yaw goes
    0 -> -pi -> 0 continuously (no wrapping).

    Args:
        params: the parameters; defaults to ``TrotStraightParams()``.
        **overrides: fields of :class:`TrotStraightParams` to replace.
    """
    prm = _resolve(TrotStraightParams, params, overrides)
    t_walk = _trapezoid_duration(prm.distance, prm.cruise_speed, prm.acceleration)
    t_turn = _trapezoid_duration(np.pi, prm.yaw_rate, prm.yaw_acceleration)
    legs = [("walk", 1.0), ("turn", -1.0), ("walk", 1.0), ("turn", 1.0)]
    duration = prm.settle_time + 2.0 * (t_walk + t_turn) + 3.0 * prm.pause_time + prm.hold_time
    t = _grid(duration, prm.sample_period)
    p, v, rpy, rpy_dot = _standing_arrays(t.size, prm.base_height)

    # Each leg writes its motion from its start time onward (clipped profiles hold the
    # leg's end state); the next leg overwrites the part after its own start.
    t0 = prm.settle_time
    p0 = np.array([0.0, 0.0, prm.base_height])
    yaw0 = 0.0
    for kind, sign in legs:
        tau = t - t0
        after = tau >= 0.0
        if kind == "walk":
            s, s_dot = _trapezoid(tau[after], prm.distance, prm.cruise_speed, prm.acceleration)
            heading = np.array([np.cos(yaw0), np.sin(yaw0), 0.0])
            p[after] = p0 + s[:, None] * heading
            v[after] = s_dot[:, None] * heading
            rpy[after, 2] = yaw0
            rpy_dot[after, 2] = 0.0
            p0 = p0 + prm.distance * heading
            t0 += t_walk + prm.pause_time
        else:
            s, s_dot = _trapezoid(tau[after], np.pi, prm.yaw_rate, prm.yaw_acceleration)
            p[after] = p0
            v[after] = 0.0
            rpy[after, 2] = yaw0 + sign * s
            rpy_dot[after, 2] = sign * s_dot
            yaw0 += sign * np.pi
            t0 += t_turn + prm.pause_time
    return BodyReference(t, p, v, rpy, rpy_dot, name="trot_straight")


def stand_attitude(params: StandAttitudeParams | None = None, /, **overrides: Any) -> BodyReference:
    """Sec. IV-C: attitude oscillations while standing at ``(0, 0, h0)``.

    Four oscillations follow each other, separated by ``gap_time`` [0.5 s] of standing:
    roll alone, pitch alone, yaw alone, then all three at once ("mixed") with the phases
    ``mixed_*_phase`` [0, 2 pi/3, 4 pi/3: evenly staggered]. Each angle is

        angle(tau) = A e(tau) sin(2 pi tau / period + phase),   tau in [0, L],

    with L = 2 ramp_time + full_periods period [2 x 1.25 + 2 x 2.5 = 7.5 s] and the window
    e(tau) = S(tau / ramp_time) S((L - tau) / ramp_time), S the quintic smootherstep
    10x^3 - 15x^4 + 6x^5. Hence the amplitude rises smoothly over one half-period, stays at
    A = pi/7 (roll, pitch) or pi/6 (yaw) for two full periods, and falls over one
    half-period; |angle| <= A everywhere, and the angles are C2 (rates C1) since S' and S''
    vanish at the ramp ends. Timeline: settle [1 s], 4 oscillations [7.5 s each], 3 gaps,
    hold [1 s]: 33.5 s in total by default.

    Args:
        params: the parameters; defaults to ``StandAttitudeParams()``.
        **overrides: fields of :class:`StandAttitudeParams` to replace.
    """
    prm = _resolve(StandAttitudeParams, params, overrides)
    length = 2.0 * prm.ramp_time + prm.full_periods * prm.period
    omega = 2.0 * np.pi / prm.period
    amp = np.array([prm.roll_amplitude, prm.pitch_amplitude, prm.yaw_amplitude])
    # (amplitudes, phases) of the four oscillations, in order.
    oscillations = [
        (amp * [1.0, 0.0, 0.0], np.zeros(3)),
        (amp * [0.0, 1.0, 0.0], np.zeros(3)),
        (amp * [0.0, 0.0, 1.0], np.zeros(3)),
        (amp, np.array([prm.mixed_roll_phase, prm.mixed_pitch_phase, prm.mixed_yaw_phase])),
    ]
    duration = prm.settle_time + 4.0 * length + 3.0 * prm.gap_time + prm.hold_time
    t = _grid(duration, prm.sample_period)
    p, v, rpy, rpy_dot = _standing_arrays(t.size, prm.base_height)
    t0 = prm.settle_time
    for a, phase in oscillations:
        tau = t - t0
        e, e_dot = _envelope(tau, length, prm.ramp_time)
        arg = omega * tau[:, None] + phase
        rpy += a * e[:, None] * np.sin(arg)
        rpy_dot += a * (e_dot[:, None] * np.sin(arg) + e[:, None] * omega * np.cos(arg))
        t0 += length + prm.gap_time
    return BodyReference(t, p, v, rpy, rpy_dot, name="stand_attitude")


def trot_circle_attitude(
    params: TrotCircleAttitudeParams | None = None, /, **overrides: Any
) -> BodyReference:
    """Sec. IV-D: trot a circle while following a periodic mixed roll and pitch oscillation.

    After ``settle_time`` [1 s] of standing at the origin, the CoM moves counterclockwise
    along the circle of center ``(0, radius)`` [(0, 1) m] through the origin, with the yaw
    along the tangent (yaw = s / radius, s the arc length, unwrapped: one lap ends at
    yaw = 2 pi). The tangential speed is ``speed`` [0.4 m/s] times a smooth window (quintic
    smootherstep ramps of ``speed_ramp_time`` [2 s] up at the start and down at the end,
    peak tangential acceleration 1.875 speed / speed_ramp_time [0.375 m/s^2]); the motion
    lasts L = laps 2 pi radius / speed + speed_ramp_time [17.71 s for 1 lap], and the CoM is
    exactly on the circle throughout. Roll and pitch are ``A e(tau) sin(2 pi tau / period +
    phase)`` with tau the time since the motion started, amplitudes pi/10, period 2 s, roll
    phase 0 and pitch phase pi/2, and e a smooth window over the motion with quintic ramps
    of ``attitude_ramp_time`` [2 s] in and out. The reference then holds for ``hold_time``
    [1 s]: 19.71 s in total by default.

    Args:
        params: the parameters; defaults to ``TrotCircleAttitudeParams()``.
        **overrides: fields of :class:`TrotCircleAttitudeParams` to replace.
    """
    prm = _resolve(TrotCircleAttitudeParams, params, overrides)
    arc = prm.laps * 2.0 * np.pi * prm.radius
    r_v = prm.speed_ramp_time
    length = arc / prm.speed + r_v
    duration = prm.settle_time + length + prm.hold_time
    t = _grid(duration, prm.sample_period)
    p, v, rpy, rpy_dot = _standing_arrays(t.size, prm.base_height)

    tau = t - prm.settle_time
    s_in, _, i_in = _smootherstep(tau / r_v)
    s_out, _, i_out = _smootherstep((length - tau) / r_v)
    # Arc length: integral of speed * S_in * S_out, in closed form; the ramps do not overlap.
    s = prm.speed * (r_v * i_in + np.clip(tau, r_v, length - r_v) - r_v + r_v * (0.5 - i_out))
    s = np.where(tau <= 0.0, 0.0, s)
    s_dot = prm.speed * s_in * s_out
    yaw = s / prm.radius
    p[:, 0] = prm.radius * np.sin(yaw)
    p[:, 1] = prm.radius * (1.0 - np.cos(yaw))
    v[:, 0] = s_dot * np.cos(yaw)
    v[:, 1] = s_dot * np.sin(yaw)
    rpy[:, 2] = yaw
    rpy_dot[:, 2] = s_dot / prm.radius

    omega = 2.0 * np.pi / prm.period
    e, e_dot = _envelope(tau, length, prm.attitude_ramp_time)
    for axis, amp, phase in (
        (0, prm.roll_amplitude, prm.roll_phase),
        (1, prm.pitch_amplitude, prm.pitch_phase),
    ):
        arg = omega * tau + phase
        rpy[:, axis] = amp * e * np.sin(arg)
        rpy_dot[:, axis] = amp * (e_dot * np.sin(arg) + e * omega * np.cos(arg))
    return BodyReference(t, p, v, rpy, rpy_dot, name="trot_circle_attitude")


REFERENCE_BUILDERS: dict[str, Callable[..., BodyReference]] = {
    "stand": stand,
    "trot_straight": trot_straight,
    "stand_attitude": stand_attitude,
    "trot_circle_attitude": trot_circle_attitude,
}
"""Trajectory name -> builder; each builder takes its params dataclass or keyword overrides."""

_BUILDER_OF_PARAMS: dict[type, Callable[..., BodyReference]] = {
    params: REFERENCE_BUILDERS[params.name] for params in get_args(ReferenceParams)
    if params.name in REFERENCE_BUILDERS
}


def make_reference(params: ReferenceParams | str, /, **overrides: Any) -> BodyReference:
    """Build a body reference from its parameters, or by name.

    Args:
        params: a parameter dataclass of :data:`ReferenceParams` (which selects the
            trajectory), or the name of a trajectory, one of ``stand, trot_straight,
            stand_attitude, trot_circle_attitude`` (its default parameters).
        **overrides: fields of that parameter dataclass to replace, e.g.
            ``make_reference("trot_straight", cruise_speed=0.4)``.

    Raises:
        ValueError: for an unknown name or type, or an unknown or invalid parameter.
    """
    if isinstance(params, str):
        try:
            builder = REFERENCE_BUILDERS[params]
        except KeyError:
            raise ValueError(
                f"unknown reference name {params!r}; expected one of {sorted(REFERENCE_BUILDERS)}"
            ) from None
        return builder(**overrides)
    if isinstance(params, CommandTimelineParams):
        raise ValueError("a command timeline (!CommandTimelineParams) is followed in closed "
                         "loop, not built as an offline trajectory")
    try:
        builder = _BUILDER_OF_PARAMS[type(params)]
    except KeyError:
        raise ValueError(
            f"reference parameters must be one of "
            f"{[c.__name__ for c in _BUILDER_OF_PARAMS]}, got {type(params).__name__}"
        ) from None
    return builder(params, **overrides)
