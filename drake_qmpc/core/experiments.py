"""The paper's experiments (Section IV) as offline body references: parameters and builders.

Each trajectory is built from a dataclass of parameters (see :func:`make_reference` and the
tagged union :data:`ReferenceParams` a scenario holds) into a
:class:`~drake_qmpc.core.body_reference.BodyReference`, sampled once on a uniform grid:

- ``stand``: constant pose at ``(0, 0, h0)``, zero attitude; also the reference of trotting
  in place (the gait makes the robot trot).
- ``trot_straight`` (Sec. IV-B): trot 2 m forward, turn around clockwise, trot back to the
  start, turn around counterclockwise. Trapezoidal speed and yaw-rate profiles.
- ``stand_attitude`` (Sec. IV-C): while standing, roll, then pitch, then yaw oscillations,
  then a mixed oscillation of all three.
- ``trot_circle_attitude`` (Sec. IV-D): trot a circle of radius 1 m while following a
  periodic mixed roll and pitch oscillation.

The conventions (frames, roll-pitch-yaw, the unwrapped yaw) are those of
:mod:`drake_qmpc.core.body_reference`.
"""

from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any, ClassVar, TypeVar, get_args

import numpy as np

from drake_qmpc.core.body_reference import BodyReference
from drake_qmpc.core.command import CommandTimelineParams
from drake_qmpc.core.profiles import envelope, smootherstep, trapezoid, trapezoid_duration

__all__ = [
    "REFERENCE_BUILDERS",
    "ReferenceParams",
    "StandAttitudeParams",
    "StandParams",
    "TrotCircleAttitudeParams",
    "TrotStraightParams",
    "make_reference",
    "stand",
    "stand_attitude",
    "trot_circle_attitude",
    "trot_straight",
]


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
# Sampling
# --------------------------------------------------------------------------------------


def _grid(duration: float, sample_period: float) -> np.ndarray:
    """Uniform grid on [0, duration] with spacing <= sample_period [s]."""
    n = int(np.ceil(duration / sample_period - 1e-9)) + 1
    return np.linspace(0.0, duration, max(n, 2))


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
    t_walk = trapezoid_duration(prm.distance, prm.cruise_speed, prm.acceleration)
    t_turn = trapezoid_duration(np.pi, prm.yaw_rate, prm.yaw_acceleration)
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
            s, s_dot = trapezoid(tau[after], prm.distance, prm.cruise_speed, prm.acceleration)
            heading = np.array([np.cos(yaw0), np.sin(yaw0), 0.0])
            p[after] = p0 + s[:, None] * heading
            v[after] = s_dot[:, None] * heading
            rpy[after, 2] = yaw0
            rpy_dot[after, 2] = 0.0
            p0 = p0 + prm.distance * heading
            t0 += t_walk + prm.pause_time
        else:
            s, s_dot = trapezoid(tau[after], np.pi, prm.yaw_rate, prm.yaw_acceleration)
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
        e, e_dot = envelope(tau, length, prm.ramp_time)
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
    s_in, _, i_in = smootherstep(tau / r_v)
    s_out, _, i_out = smootherstep((length - tau) / r_v)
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
    e, e_dot = envelope(tau, length, prm.attitude_ramp_time)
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
