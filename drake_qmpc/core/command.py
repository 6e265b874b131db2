"""A velocity command as the body reference (pure numpy).

The command (:data:`~drake_qmpc.core.layout.COMMAND`) is ``u = (v_x, v_y, yaw_rate,
height, roll, pitch)``: the base's forward and lateral speed in its heading frame (the
frame of its yaw) [m/s], its yaw rate [rad/s], its height above the ground [m] and roll
and pitch offsets [rad]. It is turned into the body reference the way MIT Cheetah's
``ConvexMPCLocomotion`` turns its gamepad command into one:

* **Smoothing and acceleration limits** (:func:`filter_command`, every reference tick):
  the command the reference follows, ``s``, moves towards the (clamped) target ``u`` as a
  first-order low-pass of time constant ``tau`` whose rate of change is limited by the
  acceleration limits ``a``:
  ``s <- s + clip((u - s) min(1, dt / tau), -a dt, a dt)`` (``tau = 0``: a pure ramp).
* **Integration** (:func:`advance_anchor`): the desired planar pose (x, y, yaw), the
  reference's "anchor", is integrated with the filtered command,
  ``yaw <- yaw + r dt``, ``p_xy <- p_xy + Rz(yaw) (v_x, v_y) dt``, and kept within
  ``max_position_error`` / ``max_yaw_error`` of the measured pose (MIT clamps its
  ``world_position_desired`` the same way), so a robot that lags is not asked to catch up
  a reference that ran away.
* **The horizon** (:func:`horizon_reference`): from the anchor, the reference at the MPC
  steps ``t_k = t + k dt`` continues to ramp towards the target within the acceleration
  limits, ``s_k = s + clip(u - s, -a t_k', a t_k')`` (``t_k' = k dt``), and is integrated
  step by step, each step an exact arc at its midpoint speed and yaw rate:
  ``yaw_{k+1} = yaw_k + r_m dt``, ``p_{k+1} = p_k + Rz(yaw_k) E(r_m dt) (v_x, v_y)_m dt``
  with ``E(a) = [[sin a / a, (cos a - 1) / a], [(1 - cos a) / a, sin a / a]]``. A constant
  command gives exactly a circular arc (a straight line for ``r = 0``), a ramp of speed
  at zero yaw rate exactly ``x = a t^2 / 2`` (when its end falls on a step boundary).
  MIT extrapolates the world velocity in a straight line; the arc keeps a turning robot's
  reference on its circle.
"""


import dataclasses
import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from drake_qmpc.core.gait import GAIT_NAMES, GaitConfig, gait_index
from drake_qmpc.core.layout import COMMAND, VectorLayout
from drake_qmpc.core.so3 import rpy_rates_to_angular_velocity, rpy_to_rotation

#: Filter and anchor state kept in the command reference's Context (9,): the filtered
#: command ``s`` (6, COMMAND layout), the anchor ``x``, ``y`` [m] and ``yaw`` [rad].
COMMAND_FILTER = VectorLayout("command_filter", [
    ("s", COMMAND.columns), ("x", ("x",)), ("y", ("y",)), ("yaw", ("yaw",))])
FILTER_SIZE = COMMAND_FILTER.size
_S = COMMAND_FILTER.s
_X, _Y, _YAW = (COMMAND_FILTER.index(b) for b in ("x", "y", "yaw"))
_HEIGHT = COMMAND.index("height")


@dataclass
class CommandLimits:
    """What a command may ask and how fast it may change (checked by :meth:`validate`): a
    scenario's ``command_limits``.

    The defaults are the paper's robot's (table1). A scenario gets its robot's, derived
    from the robot's size (:mod:`drake_qmpc.core.robot_scaling`) unless its robot YAML
    gives them (``defaults.command_limits``).
    """

    # Largest forward speed [m/s] and largest backward speed (a positive number) [m/s].
    v_x_max: float = 1.5
    v_x_min: float = 0.8
    # Largest lateral speed [m/s].
    v_y_max: float = 0.6
    # Largest yaw rate [rad/s].
    yaw_rate_max: float = 1.5
    # Base height range [m].
    height_min: float = 0.18
    height_max: float = 0.34
    # Largest roll and pitch offsets [rad].
    roll_max: float = 0.3
    pitch_max: float = 0.3
    # Acceleration limits of (v_x, v_y, yaw_rate, height, roll, pitch): [m/s^2, m/s^2,
    # rad/s^2, m/s, rad/s, rad/s].
    accel: list[float] = field(default_factory=lambda: [1.0, 1.0, 2.0, 0.2, 0.5, 0.5])
    # Time constant of the command's low-pass filter [s] (0: acceleration limits only).
    tau: float = 0.1
    # The anchor stays within this distance [m] and yaw [rad] of the measured pose.
    max_position_error: float = 0.1
    max_yaw_error: float = 0.2

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        for name in ("v_x_max", "v_x_min", "v_y_max", "yaw_rate_max", "roll_max",
                     "pitch_max", "tau", "max_position_error", "max_yaw_error"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if not (0.0 < self.height_min <= self.height_max < math.inf):
            raise ValueError(f"height_min, height_max must satisfy 0 < height_min <= "
                             f"height_max, got {self.height_min}, {self.height_max}")
        accel = np.asarray(self.accel, dtype=float)
        if accel.shape != (COMMAND.size,) or not np.all(np.isfinite(accel) & (accel > 0)):
            raise ValueError(f"accel must be {COMMAND.size} finite numbers > 0 "
                             f"(v_x, v_y, yaw_rate, height, roll, pitch), got {self.accel}")

    def lower(self) -> np.ndarray:
        """(6,) lower bounds of a command."""
        return np.array([-self.v_x_min, -self.v_y_max, -self.yaw_rate_max, self.height_min,
                         -self.roll_max, -self.pitch_max])

    def upper(self) -> np.ndarray:
        """(6,) upper bounds of a command."""
        return np.array([self.v_x_max, self.v_y_max, self.yaw_rate_max, self.height_max,
                         self.roll_max, self.pitch_max])


def describe_limits(limits: CommandLimits) -> str:
    """The limits in one line, e.g. ``v_x -0.8..1.5 m/s, v_y +-0.6 m/s, yaw rate +-1.5
    rad/s, height 0.18..0.34 m``."""
    return (f"v_x -{limits.v_x_min:g}..{limits.v_x_max:g} m/s, v_y +-{limits.v_y_max:g} m/s, "
            f"yaw rate +-{limits.yaw_rate_max:g} rad/s, height {limits.height_min:g}.."
            f"{limits.height_max:g} m")


def clamp_command(command, limits: CommandLimits) -> tuple[np.ndarray, list[str]]:
    """The command clamped to the limits, and the names of the entries that were clamped.

    Args:
        command: (6,) a command in the COMMAND layout.
        limits: the limits.

    Returns:
        ``(clamped (6,), names)``; a non-finite entry is replaced by 0 clipped to its
        bounds (the height: ``height_min``) and named.
    """
    u = np.asarray(command, dtype=float).reshape(COMMAND.size)
    lo, hi = limits.lower(), limits.upper()
    finite = np.isfinite(u)
    safe = np.where(finite, u, np.clip(0.0, lo, hi))
    out = np.clip(safe, lo, hi)
    names = [COMMAND.columns[i] for i in range(COMMAND.size)
             if not finite[i] or out[i] != u[i]]
    return out, names


def initial_filter(command, x: float, y: float, yaw: float) -> np.ndarray:
    """(9,) filter state at rest: the filtered command = ``command`` (a standing one),
    the anchor at the measured pose."""
    out = np.empty(FILTER_SIZE)
    out[_S] = command
    out[_X], out[_Y] = x, y
    out[_YAW] = yaw
    return out


def anchor_pose(state) -> tuple[float, float, float]:
    """The anchor of a (9,) filter state: its x, y [m] and yaw [rad], as floats."""
    return float(state[_X]), float(state[_Y]), float(state[_YAW])


def filter_command(s, target, dt: float, limits: CommandLimits) -> np.ndarray:
    """One step of the command's smoothing: the low-pass towards ``target``, rate-limited.

    ``s + clip((target - s) min(1, dt / tau), -a dt, a dt)`` (``tau = 0``: ``alpha = 1``).

    Args:
        s: (6,) the filtered command.
        target: (6,) the (clamped) command.
        dt: step [s], > 0.
        limits: acceleration limits ``accel`` and time constant ``tau``.

    Returns:
        (6,) the filtered command after ``dt``.
    """
    s = np.asarray(s, dtype=float)
    alpha = 1.0 if limits.tau <= 0.0 else min(1.0, dt / limits.tau)
    step = np.asarray(limits.accel, dtype=float) * dt
    return s + np.clip((np.asarray(target, dtype=float) - s) * alpha, -step, step)


def _arc(angle: float) -> tuple[float, float]:
    """(sin a / a, (1 - cos a) / a), by series near 0."""
    if abs(angle) < 1e-4:
        a2 = angle * angle
        return 1.0 - a2 / 6.0, angle / 2.0 - angle * a2 / 24.0
    return math.sin(angle) / angle, (1.0 - math.cos(angle)) / angle


def _arc_step(yaw: float, vx: float, vy: float, rate: float, dt: float
              ) -> tuple[float, float]:
    """World displacement over dt of a body at heading speed (vx, vy) turning at ``rate``
    from heading ``yaw``: ``Rz(yaw) E(rate dt) (vx, vy) dt`` (exact)."""
    sa, ca = _arc(rate * dt)
    # E (vx, vy): the displacement in the initial heading frame, per unit time.
    ex = sa * vx - ca * vy
    ey = ca * vx + sa * vy
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * ex - s * ey) * dt, (s * ex + c * ey) * dt


def advance_anchor(state, target, dt: float, limits: CommandLimits, x: float, y: float,
                   yaw: float) -> np.ndarray:
    """One reference tick: filter the command, integrate the anchor, keep it near the robot.

    Args:
        state: (9,) [filtered command (6), anchor x, y, yaw].
        target: (6,) the clamped command.
        dt: tick [s].
        limits: the limits.
        x, y, yaw: the measured base position [m] and yaw [rad].

    Returns:
        (9,) the state after the tick.
    """
    state = np.asarray(state, dtype=float)
    s = filter_command(state[_S], target, dt, limits)
    ax, ay, ayaw = state[_X], state[_Y], state[_YAW]
    # Integrate with the command at the middle of the tick (exact for a ramp).
    m = 0.5 * (state[_S] + s)
    dx, dy = _arc_step(ayaw, m[0], m[1], m[2], dt)
    ax, ay, ayaw = ax + dx, ay + dy, ayaw + m[2] * dt
    e = limits.max_position_error
    ax = min(max(ax, x - e), x + e)
    ay = min(max(ay, y - e), y + e)
    # yaw is unwrapped in the anchor; compare with the measured one modulo 2 pi.
    # The anchor's yaw is unwrapped: shift it by its excess over the bound only.
    d = math.remainder(ayaw - yaw, 2.0 * math.pi)
    ayaw += min(max(d, -limits.max_yaw_error), limits.max_yaw_error) - d
    out = np.empty(FILTER_SIZE)
    out[_S], out[_X], out[_Y], out[_YAW] = s, ax, ay, ayaw
    return out


def ramp(s, target, elapsed, accel) -> np.ndarray:
    """The acceleration-limited continuation of ``s`` towards ``target`` after ``elapsed``
    seconds: ``s + clip(target - s, -a elapsed, a elapsed)``, broadcast over ``elapsed``
    (n,) -> (n, 6)."""
    s = np.asarray(s, dtype=float)
    a = np.asarray(accel, dtype=float) * np.asarray(elapsed, dtype=float)[..., None]
    return s + np.clip(np.asarray(target, dtype=float) - s, -a, a)


#: Columns of a reference row, as drake_qmpc.core.body_reference.GridSampler.COLUMNS:
#: p (3), v (3), rpy (3), rpy_dot (3), w (3), R (9).
ROW_SIZE = 24


def horizon_reference(state, target, dt: float, steps: int, limits: CommandLimits
                      ) -> np.ndarray:
    """The body reference at ``t_k = t + k dt``, k = 0..steps-1, from the filter state at t.

    Args:
        state: (9,) [filtered command (6), anchor x, y, yaw] at t.
        target: (6,) the clamped command.
        dt: MPC step [s]; steps: number of rows (K + 1 for x_0..x_K).
        limits: the acceleration limits.

    Returns:
        (steps, 24) rows [p, v, rpy, rpy_dot, w_WB_W, R_WB (row-major)] of the base: p_z
        is the commanded height, v the world velocity ``Rz(yaw_k) (v_x, v_y)`` plus the
        height's rate, rpy = (roll, pitch, yaw_k).
    """
    state = np.asarray(state, dtype=float)
    s0 = state[_S]
    accel = np.asarray(limits.accel, dtype=float)
    k = np.arange(steps)
    at = ramp(s0, target, k * dt, accel)  # the command at t_k
    mid = ramp(s0, target, (k + 0.5) * dt, accel)  # at the middle of step k
    # Rate of each ramp at t_k (one-sided: the rate of the step that starts at t_k).
    rate = (ramp(s0, target, (k + 1) * dt, accel) - at) / dt
    x, y, yaw = anchor_pose(state)
    p = np.empty((steps, 3))
    yaws = np.empty(steps)
    mids = mid.tolist()
    for i in range(steps):
        p[i, 0], p[i, 1], yaws[i] = x, y, yaw
        vx, vy, r = mids[i][0], mids[i][1], mids[i][2]
        dx, dy = _arc_step(yaw, vx, vy, r, dt)
        x, y, yaw = x + dx, y + dy, yaw + r * dt
    p[:, 2] = at[:, 3]
    c, s = np.cos(yaws), np.sin(yaws)
    v = np.stack([c * at[:, 0] - s * at[:, 1], s * at[:, 0] + c * at[:, 1], rate[:, 3]], axis=1)
    rpy = np.stack([at[:, 4], at[:, 5], yaws], axis=1)
    rpy_dot = np.stack([rate[:, 4], rate[:, 5], at[:, 2]], axis=1)
    w = rpy_rates_to_angular_velocity(rpy, rpy_dot)
    R = rpy_to_rotation(rpy).reshape(steps, 9)
    return np.hstack([p, v, rpy, rpy_dot, w, R])


@dataclass
class CommandMode:
    """How the reference system follows a velocity command and a gait input (built by the
    diagram from the scenario).

    Attributes:
        limits: what a command may ask and how fast it changes.
        gaits: GaitConfig per gait index (GAIT_NAMES order).
        switch_lead: least time from a gait request to the switch [s] (the MPC sees the
            new schedule this long before it starts).
        default: (6,) the command before any input (standing at the nominal height).
        initial_gait: index of the gait the run starts in.
    """

    limits: CommandLimits
    gaits: list
    switch_lead: float = 0.25
    default: np.ndarray = field(default_factory=lambda: np.array([0, 0, 0, 0.3, 0, 0.0]))
    initial_gait: int = 0


# --------------------------------------------------------------------------------------
# A command timeline (a scenario's `reference: !CommandTimelineParams`)
# --------------------------------------------------------------------------------------


@dataclass
class CommandStep:
    """One entry of a command timeline: from time ``t`` the command moves to these values
    (linearly over ``ramp`` seconds, or at once) and the gait ``gait`` is requested."""

    # When the step starts [s].
    t: float = 0.0
    # Gait requested from t (a name of GAIT_NAMES); "" keeps the previous step's.
    gait: str = ""
    # Heading-frame forward and lateral speed [m/s], yaw rate [rad/s].
    v_x: float = 0.0
    v_y: float = 0.0
    yaw_rate: float = 0.0
    # Base height [m]; None = the timeline's base_height.
    height: float | None = None
    # Roll and pitch offsets [rad].
    roll: float = 0.0
    pitch: float = 0.0
    # The command goes linearly from the previous step's values to these over this time
    # [s] (0: a step, which the acceleration limits and the filter still smooth).
    ramp: float = 0.0


@dataclass
class CommandTimelineParams:
    """A velocity command timeline in place of an offline body reference: the diagram's
    ``command`` and ``gait`` inputs are driven by it (:func:`timeline_at`)."""

    #: Name of this kind of reference (drake_qmpc.robots' per-reference defaults).
    name: ClassVar[str] = "command"

    # Length of the run [s].
    duration: float = 5.0
    # Base height of the steps that give none [m].
    base_height: float = 0.30
    # The steps, in increasing time; before the first, standing still.
    steps: list[CommandStep] = field(default_factory=lambda: [CommandStep(gait="stand")])
    # Least time from a gait request to the switch [s] (the MPC's horizon sees it coming).
    switch_lead: float = 0.25
    # Changes to the gait table's rows for this run, by name (e.g. {name: pace, period:
    # 0.25}); fields left out keep the table's values.
    gaits: list[GaitConfig] = field(default_factory=list)

    def validate(self) -> None:
        """Raise ValueError naming the first bad field (``steps[2].gait: ...``)."""
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"duration must be finite and > 0 [s], got {self.duration}")
        if not (math.isfinite(self.base_height) and self.base_height > 0.0):
            raise ValueError(f"base_height must be finite and > 0 [m], got {self.base_height}")
        if not (math.isfinite(self.switch_lead) and self.switch_lead >= 0.0):
            raise ValueError(f"switch_lead must be finite and >= 0 [s], got {self.switch_lead}")
        seen = set()
        for i, g in enumerate(self.gaits):
            try:
                g.validate()
            except ValueError as err:
                raise ValueError(f"gaits[{i}].{err}") from None
            if g.name in seen:
                raise ValueError(f"gaits[{i}].name: {g.name!r} is given twice")
            seen.add(g.name)
        if not self.steps:
            raise ValueError("steps: give at least one step")
        previous = -math.inf
        for i, step in enumerate(self.steps):
            where = f"steps[{i}]"
            for name in ("t", "v_x", "v_y", "yaw_rate", "roll", "pitch", "ramp"):
                value = getattr(step, name)
                if not isinstance(value, (int, float)) or not math.isfinite(value):
                    raise ValueError(f"{where}.{name} must be a finite number, got {value!r}")
            if step.height is not None and not (math.isfinite(step.height)
                                                and step.height > 0.0):
                raise ValueError(f"{where}.height must be > 0 [m], got {step.height}")
            if step.t < 0.0:
                raise ValueError(f"{where}.t must be >= 0 [s], got {step.t}")
            if step.t <= previous:
                raise ValueError(f"{where}.t: the timeline is out of order ({step.t} s "
                                 f"after {previous} s); give the steps in increasing time")
            if step.ramp < 0.0:
                raise ValueError(f"{where}.ramp must be >= 0 [s], got {step.ramp}")
            if step.gait and step.gait not in GAIT_NAMES:
                raise ValueError(f"{where}.gait: unknown gait {step.gait!r}; known: "
                                 f"{', '.join(GAIT_NAMES)}")
            previous = step.t
        if not self.steps[0].gait:
            self.steps[0].gait = "stand"

    def gait_configs(self) -> list[GaitConfig]:
        """GaitConfig per gait index (GAIT_NAMES order): the table's, with ``gaits``."""
        given = {g.name: g for g in self.gaits}
        out = []
        for name in GAIT_NAMES:
            cfg = given.get(name)
            cfg = GaitConfig(name=name) if cfg is None else dataclasses.replace(cfg)
            cfg.start_time = 0.0
            cfg.validate()
            out.append(cfg)
        return out

    def initial_gait(self) -> int:
        return gait_index(self.steps[0].gait or "stand")

    def values(self, step: CommandStep) -> np.ndarray:
        """(6,) the command of a step (its height defaulted)."""
        h = self.base_height if step.height is None else step.height
        return np.array([step.v_x, step.v_y, step.yaw_rate, h, step.roll, step.pitch], float)


def timeline_at(params: CommandTimelineParams, t: float) -> tuple[np.ndarray, int]:
    """The command (6,) and the requested gait index of a timeline at time t.

    Before the first step: standing at ``base_height`` in the first step's gait. In a
    step's ramp, the command is linear from the previous step's values (the standing
    command before the first) to the step's.
    """
    standing = np.array([0.0, 0.0, 0.0, params.base_height, 0.0, 0.0])
    previous, gait = standing, params.steps[0].gait or "stand"
    command = standing
    for step in params.steps:
        if t < step.t:
            break
        values = params.values(step)
        if step.gait:
            gait = step.gait
        if step.ramp > 0.0 and t < step.t + step.ramp:
            a = (t - step.t) / step.ramp
            command = previous + a * (values - previous)
        else:
            command = values
        previous = values
    return command, gait_index(gait)


def open_loop_path(params: CommandTimelineParams, lim: CommandLimits, dt: float = 0.02
                   ) -> np.ndarray:
    """(n, 3) the base path a timeline asks for under the limits ``lim``, integrated open
    loop from the origin (every step's command followed exactly, after the acceleration
    limits): for framing a camera or drawing the reference's path."""
    n = int(math.ceil(params.duration / dt)) + 1
    state = initial_filter(timeline_at(params, 0.0)[0], 0.0, 0.0, 0.0)
    out = np.empty((n, 3))
    far = CommandLimits(**{**dataclasses.asdict(lim), "max_position_error": math.inf,
                           "max_yaw_error": math.inf})
    for i in range(n):
        out[i] = (state[_X], state[_Y], state[_S][_HEIGHT])
        target = clamp_command(timeline_at(params, i * dt)[0], lim)[0]
        state = advance_anchor(state, target, dt, far, *anchor_pose(state))
    return out


def reference_row(state, target, dt: float, limits: CommandLimits) -> np.ndarray:
    """Row 0 of :func:`horizon_reference` (the reference now), on floats: the legs' 500 Hz
    path reads it (about 10x cheaper than the vectorized horizon for one row)."""
    st = state.tolist() if isinstance(state, np.ndarray) else list(state)
    tg = target.tolist() if isinstance(target, np.ndarray) else list(target)
    acc = limits.accel
    # The ramp's rate over the first step, (s(dt) - s) / dt.
    rate = [min(max(tg[i] - st[i], -acc[i] * dt), acc[i] * dt) / dt for i in range(6)]
    vx, vy, r, h, roll, pitch = st[:6]
    x, y, yaw = st[_X], st[_Y], st[_YAW]
    c, s = math.cos(yaw), math.sin(yaw)
    rd, pd = rate[4], rate[5]
    cp, sp, cr, sr = math.cos(pitch), math.sin(pitch), math.cos(roll), math.sin(roll)
    # w_WB_W from the rpy rates (roll rd, pitch pd, yaw r): Rz Ry [rd,0,0] + Rz [0,pd,0]
    # + [0,0,r], as drake_qmpc.core.so3.rpy_rates_to_angular_velocity.
    wx = c * cp * rd - s * pd
    wy = s * cp * rd + c * pd
    wz = -sp * rd + r
    # R = Rz(yaw) Ry(pitch) Rx(roll), row-major.
    R = [c * cp, c * sp * sr - s * cr, c * sp * cr + s * sr,
         s * cp, s * sp * sr + c * cr, s * sp * cr - c * sr,
         -sp, cp * sr, cp * cr]
    return np.array([x, y, h, c * vx - s * vy, s * vx + c * vy, rate[3], roll, pitch, yaw,
                     rd, pd, r, wx, wy, wz, *R])
