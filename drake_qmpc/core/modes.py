"""The controller's modes and when it changes them: passive, damping, lie down, stand up
and locomotion, an e-stop, and the faults that end locomotion.

The peers' finite-state machines (MIT's ``ControlFSM``: passive, stand-up, locomotion,
damping) are the model. Here a mode is a number (:data:`MODES`) held in the Context of
:class:`drake_qmpc.systems.modes.ModeManager`; :func:`next_mode` is the whole transition
rule, a pure function of the last mode and how long it has held, the request, the e-stop
and the fault timers:

- the **e-stop** gives ``damping`` at once, from any mode, and holds it while pressed;
- a **request** (``mode_request`` input, or the scenario's ``modes.requests``: a mode's
  number, or -1 for none) is obeyed when the e-stop is released, except that locomotion
  and standing up are not entered while a fault holds;
- in ``locomotion``, a **fault** held for longer than its time gives ``damping``: a
  non-finite estimate (``nonfinite_s``), joint torques at the effort limits
  (``saturation_s``), a tilt past ``tilt_limit`` (``tilt_s``); standing up ends so at a
  non-finite estimate or the tilt (its torques are at the limits by design);
- ``damping`` entered at a fault gives ``lie_down`` after ``lie_down_after_s``, if set (the
  e-stop's damping holds: it is the operator's);
- ``stand_up`` gives ``locomotion`` once its ``stand_up_s`` and ``settle_s`` are over.

The torques of each mode (:class:`drake_qmpc.systems.torque.TorqueController`): ``passive``
none, ``damping`` joint damping ``-kd qdot`` (:func:`damping_torques`, bounded by the effort
limits, so an e-stop never spikes), ``lie_down`` and ``stand_up`` a joint-space move from
the joints at the mode's start to the lying pose (:func:`lying_joints`) or the nominal
stance, on the quintic smoothstep (:func:`posture_torques`), ``locomotion`` the paper's law
(:mod:`drake_qmpc.core.torques`).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.jit import jitable, njit
from drake_qmpc.core.leg_formulas import foot_and_jacobian
from drake_qmpc.core.leg_kinematics import foot_positions, hip_pitch_positions_base, leg_ik
from drake_qmpc.core.profiles import quintic_smoothstep
from drake_qmpc.core.so3 import quat_to_rotation_floats

#: The modes, by number.
PASSIVE, DAMPING, LOCOMOTION, LIE_DOWN, STAND_UP = 0, 1, 2, 3, 4
MODES = {"passive": PASSIVE, "damping": DAMPING, "locomotion": LOCOMOTION,
         "lie_down": LIE_DOWN, "stand_up": STAND_UP}
#: Why a mode was entered, by number (the ``reason`` of the mode log).
REASONS = {0: "start", 1: "request", 2: "e-stop", 3: "non-finite estimate",
           4: "torques at the effort limits", 5: "tilt past the recoverable",
           6: "lying down after a fault", 7: "stood up"}
START, REQUEST, ESTOP, NONFINITE, SATURATION, TILT, AFTER_FAULT, STOOD_UP = range(8)


@dataclass
class ModeRequest:
    """A mode requested at a time of the scenario, as a press of ``mode_request``."""

    at: float = 0.0  # [s]
    mode: str = "locomotion"  # a name of MODES

    def validate(self) -> None:
        if not self.at >= 0:
            raise ValueError(f"at must be >= 0 s, got {self.at}")
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {self.mode!r}")


@dataclass
class ModeConfig:
    """When locomotion gives up, and how the damping mode damps."""

    # Joint damping of the damping mode [N m s/rad].
    damping: float = 2.0
    # A non-finite estimate held this long ends locomotion [s] (a shorter one: the torque
    # controller holds its last good command, the MPC its plan).
    nonfinite_s: float = 0.1
    # Joint torques at the effort limits (within 1 %) this long end it [s].
    saturation_s: float = 0.5
    # A tilt (the body's z axis from the vertical) past this, held tilt_s, ends it [deg].
    tilt_limit: float = 60.0
    tilt_s: float = 0.05
    # The mode at the start: a name of MODES ("stand_up": from lying, as on a real robot).
    initial: str = "locomotion"
    # After a fault, the damping mode lies the robot down after this [s] (the damping lets
    # the legs settle first: a lie-down begun with feet in the air, mid-trot, shakes the
    # legs); None: it holds damping.
    lie_down_after_s: float | None = 0.3
    # Lying down and standing up take this long [s]; a stand-up then holds the stance
    # settle_s before locomotion.
    lie_down_s: float = 1.5
    stand_up_s: float = 1.5
    settle_s: float = 0.3
    # The lying pose: each foot's depth below its hip, as a fraction of the nominal
    # stance's (the robot's own; its joint limits bound the fold).
    lying_depth: float = 0.3
    # The joints' stiffness while lying down or standing up: the effort limit at this
    # error [rad] (kp = effort limit / error, per joint: the robot's own limits), and the
    # damping kd = kp * damping_time [s].
    posture_error_at_limit: float = 0.3
    posture_damping_time: float = 0.01
    # Modes requested on the scenario's time line, as presses of mode_request.
    requests: list[ModeRequest] = field(default_factory=list)

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not self.damping >= 0:
            raise ValueError(f"damping must be >= 0 N m s/rad, got {self.damping}")
        for name in ("nonfinite_s", "saturation_s", "tilt_s"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0 s, got {getattr(self, name)}")
        if not 0 < self.tilt_limit <= 180:
            raise ValueError(f"tilt_limit must be in (0, 180] deg, got {self.tilt_limit}")
        if self.initial not in MODES:
            raise ValueError(f"initial must be one of {', '.join(MODES)}, got {self.initial!r}")
        for name in ("lie_down_after_s", "settle_s"):
            if getattr(self, name) is not None and not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0 s, got {getattr(self, name)}")
        for name in ("lie_down_s", "stand_up_s", "posture_error_at_limit",
                     "posture_damping_time"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if not 0 < self.lying_depth <= 1:
            raise ValueError(f"lying_depth must be in (0, 1], got {self.lying_depth}")
        for i, request in enumerate(self.requests):
            try:
                request.validate()
            except ValueError as err:
                raise ValueError(f"requests[{i}]: {err}") from err

    def limits(self) -> tuple[float, float, float, float, float]:
        """The times :func:`next_mode_floats` reads: (nonfinite_s, saturation_s, tilt_s,
        lie_down_after_s, stand_up_s + settle_s)."""
        after = math.inf if self.lie_down_after_s is None else self.lie_down_after_s
        return (self.nonfinite_s, self.saturation_s, self.tilt_s, after,
                self.stand_up_s + self.settle_s)


@jitable
def next_mode_floats(mode, reason, elapsed, request, estop, nonfinite, saturated, tilted,
                     limits):
    """:func:`next_mode` on numbers: ``limits`` as :meth:`ModeConfig.limits`."""
    if estop:
        return (DAMPING, ESTOP) if mode != DAMPING else (mode, -1)
    fault = -1
    if nonfinite > limits[0]:
        fault = NONFINITE
    elif saturated > limits[1]:
        fault = SATURATION
    elif tilted > limits[2]:
        fault = TILT
    if mode == LOCOMOTION and fault >= 0:
        return DAMPING, fault
    if mode == STAND_UP and (fault == NONFINITE or fault == TILT):
        return DAMPING, fault
    valid = request == PASSIVE or request == DAMPING or request == LOCOMOTION \
        or request == LIE_DOWN or request == STAND_UP
    if valid and request != mode:
        if (request == LOCOMOTION or request == STAND_UP) and fault >= 0:
            return mode, -1
        return request, REQUEST
    if mode == DAMPING and (reason == NONFINITE or reason == SATURATION or reason == TILT) \
            and elapsed > limits[3]:
        return LIE_DOWN, AFTER_FAULT
    if mode == STAND_UP and elapsed > limits[4]:
        return LOCOMOTION, STOOD_UP
    return mode, -1


def next_mode(mode: int, request: int, estop: bool, faults: tuple[float, float, float],
              cfg: ModeConfig, *, reason: int = START,
              elapsed: float = 0.0) -> tuple[int, int]:
    """The mode after this tick and the reason, if it changed (else the same mode and -1).

    Args:
        mode: the mode so far; request: a requested mode's number or -1.
        estop: the e-stop is pressed.
        faults: how long [s] each fault has held: non-finite estimate, saturation, tilt.
        reason: why the mode so far was entered; elapsed: how long ago [s].
    """
    return next_mode_floats(int(mode), int(reason), float(elapsed), int(request),
                            bool(estop), float(faults[0]), float(faults[1]),
                            float(faults[2]), cfg.limits())


@jitable
def tilt_of(quat_wxyz) -> float:
    """The angle between the body's z axis and the vertical [deg] (NaN in, NaN out)."""
    w, x, y, z = quat_wxyz
    n = w * w + x * x + y * y + z * z
    zz = 1.0 - 2.0 * (x * x + y * y) / n if n > 0 else math.nan  # R[2, 2]
    return math.degrees(math.acos(min(1.0, max(-1.0, zz)))) if math.isfinite(zz) else math.nan


def damping_torques(qdot: np.ndarray, damping, limits: np.ndarray) -> np.ndarray:
    """``-kd qdot`` (kd a float or per joint) within the effort limits; a non-finite rate
    gives no torque."""
    qdot = np.where(np.isfinite(qdot), qdot, 0.0)
    return np.clip(-damping * qdot, -limits, limits)


def _mode_tick(x, tau, limits, quat0, h, t, estop, request, cfg, mode, timers) -> None:
    """One tick of :class:`~drake_qmpc.systems.modes.ModeManager` at time ``t`` in place:
    ``mode`` (3,) [mode, reason, entered at], ``timers`` (3,) how long each fault has held;
    ``cfg`` = :meth:`ModeConfig.limits` and the tilt limit [deg]."""
    finite = True
    for v in x:
        if not math.isfinite(v):
            finite = False
            break
    saturated = False
    for k in range(tau.shape[0]):
        if abs(tau[k]) >= 0.99 * limits[k]:
            saturated = True
            break
    tilted = False
    if finite:
        tilted = tilt_of((x[quat0], x[quat0 + 1], x[quat0 + 2], x[quat0 + 3])) > cfg[5]
    timers[0] = timers[0] + h if not finite else 0.0
    timers[1] = timers[1] + h if saturated else 0.0
    timers[2] = timers[2] + h if tilted else 0.0
    new, reason = next_mode_floats(int(mode[0]), int(mode[1]), t - mode[2], request, estop,
                                   timers[0], timers[1], timers[2],
                                   (cfg[0], cfg[1], cfg[2], cfg[3], cfg[4]))
    if reason >= 0:
        mode[0], mode[1], mode[2] = float(new), float(reason), t


_mode_tick = njit(_mode_tick)


def lying_joints(q, geom, fraction: float, depths) -> np.ndarray:
    """The lying pose (12,) [rad] from the joints ``q``: each foot where it is in the base
    frame, raised to ``fraction`` of ``depths`` (4,) [m], its depth below its hip in the
    nominal stance (the legs folded under the body without moving the feet over the
    ground; inverse kinematics projects them into the legs' workspace and limits)."""
    feet = np.array(foot_positions(np.asarray(q, dtype=float), geom))
    hips = hip_pitch_positions_base(geom)
    feet[:, 2] = hips[:, 2] - fraction * np.asarray(depths, dtype=float)
    return np.array(leg_ik(feet, geom=geom)[0])


def stance_depths(q_nominal, geom) -> np.ndarray:
    """Each foot's depth below its hip in the nominal stance [m] (4,)."""
    return hip_pitch_positions_base(geom)[:, 2] - np.array(
        foot_positions(np.asarray(q_nominal, dtype=float), geom))[:, 2]


def lying_start(q_nominal, geom, fraction: float) -> tuple[np.ndarray, float]:
    """A robot that starts lying: the lying pose (:func:`lying_joints` from the nominal
    stance) and the base's height [m] at which its feet touch level ground."""
    q = lying_joints(q_nominal, geom, fraction, stance_depths(q_nominal, geom))
    lowest = float(np.min(np.array(foot_positions(q, geom))[:, 2]))
    return q, geom.foot_radius - lowest


def posture_torques(q, qdot, quat, q_from, q_to, s, s_dot, kp, kd, weight_share, fk,
                    limits) -> np.ndarray:
    """The joint torques (12,) of a move from ``q_from`` to ``q_to`` (lying down, standing
    up): PD about ``q_from + S(s) (q_to - q_from)`` (the quintic smoothstep) with its rate,
    plus ``weight_share`` (N, on each foot, along the world's vertical: the share of the
    robot's weight the feet carry at this point of the move) as ``tau = -J_B^T R^T f``, the
    stance feed-forward of Eq. (8), within the effort limits.

    Args:
        q, qdot: the joints (12,) [rad, rad/s]; quat: the base's attitude (w, x, y, z), or
            non-finite (taken as level).
        s, s_dot: the move's phase in [0, 1] and its rate [1/s].
        kp, kd: per joint (12,); fk: the legs' constants (``geom._fk``).
    """
    S, dS = quintic_smoothstep(min(max(s, 0.0), 1.0))
    dS = dS * s_dot if s < 1.0 else 0.0
    q_ref = q_from + S * (q_to - q_from)
    tau = kp * (q_ref - q) + kd * (dS * (q_to - q_from) - qdot)
    if weight_share > 0:
        quat = tuple(float(v) for v in quat)
        r = quat_to_rotation_floats(quat) if all(map(math.isfinite, quat)) else \
            (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        f_B = np.array([r[6], r[7], r[8]]) * weight_share  # R^T (0, 0, f)
        for i in range(4):
            j = 3 * i
            _, J = foot_and_jacobian(q[j], q[j + 1], q[j + 2], fk[i], True)
            tau[j:j + 3] -= np.asarray(J).reshape(3, 3).T @ f_B
    tau = np.where(np.isfinite(tau), tau, 0.0)
    return np.clip(tau, -limits, limits)
