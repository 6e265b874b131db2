"""The controller's modes and when it changes them: passive, damping and locomotion, an
e-stop, and the faults that end locomotion.

The peers' finite-state machines (MIT's ``ControlFSM``: passive, stand-up, locomotion,
damping) are the model. Here a mode is a number (:data:`MODES`) held in the Context of
:class:`drake_qmpc.systems.modes.ModeManager`; :func:`next_mode` is the whole transition
rule, a pure function of the last mode, the request, the e-stop and the fault timers:

- the **e-stop** gives ``damping`` at once, from any mode, and holds it while pressed;
- a **request** (``mode_request`` input: a mode's number, or -1 for none) is obeyed when
  the e-stop is released, except that locomotion is not re-entered while a fault holds;
- in ``locomotion``, a **fault** held for longer than its time gives ``damping``: a
  non-finite estimate (``nonfinite_s``), joint torques at the effort limits
  (``saturation_s``), a tilt past ``tilt_limit`` (``tilt_s``).

The torques of each mode (:class:`drake_qmpc.systems.torque.TorqueController`): ``passive``
none, ``damping`` joint damping ``-kd qdot`` (:func:`damping_torques`, bounded by the effort
limits, so an e-stop never spikes), ``locomotion`` the paper's law
(:mod:`drake_qmpc.core.torques`). Standing up and lying down are not modes yet.
"""

import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.jit import jitable, njit

#: The modes, by number.
PASSIVE, DAMPING, LOCOMOTION = 0, 1, 2
MODES = {"passive": PASSIVE, "damping": DAMPING, "locomotion": LOCOMOTION}
#: Why a mode was entered, by number (the ``reason`` of the mode log).
REASONS = {0: "start", 1: "request", 2: "e-stop", 3: "non-finite estimate",
           4: "torques at the effort limits", 5: "tilt past the recoverable"}
START, REQUEST, ESTOP, NONFINITE, SATURATION, TILT = range(6)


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
    # The mode at the start: "locomotion", "damping" or "passive".
    initial: str = "locomotion"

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


@jitable
def next_mode_floats(mode, request, estop, nonfinite, saturated, tilted, limits):
    """:func:`next_mode` on numbers: ``limits`` = (nonfinite_s, saturation_s, tilt_s)."""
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
    if (request == PASSIVE or request == DAMPING or request == LOCOMOTION) and request != mode:
        if request == LOCOMOTION and fault >= 0:
            return mode, -1
        return request, REQUEST
    return mode, -1


def next_mode(mode: int, request: int, estop: bool, faults: tuple[float, float, float],
              cfg: ModeConfig) -> tuple[int, int]:
    """The mode after this tick and the reason, if it changed (else the same mode and -1).

    Args:
        mode: the mode so far; request: a requested mode's number or -1.
        estop: the e-stop is pressed.
        faults: how long [s] each fault has held: non-finite estimate, saturation, tilt.
    """
    return next_mode_floats(int(mode), int(request), bool(estop), float(faults[0]),
                            float(faults[1]), float(faults[2]),
                            (cfg.nonfinite_s, cfg.saturation_s, cfg.tilt_s))


@jitable
def tilt_of(quat_wxyz) -> float:
    """The angle between the body's z axis and the vertical [deg] (NaN in, NaN out)."""
    w, x, y, z = quat_wxyz
    n = w * w + x * x + y * y + z * z
    zz = 1.0 - 2.0 * (x * x + y * y) / n if n > 0 else math.nan  # R[2, 2]
    return math.degrees(math.acos(min(1.0, max(-1.0, zz)))) if math.isfinite(zz) else math.nan


def damping_torques(qdot: np.ndarray, damping: float, limits: np.ndarray) -> np.ndarray:
    """``-kd qdot`` within the effort limits; a non-finite rate gives no torque."""
    qdot = np.where(np.isfinite(qdot), qdot, 0.0)
    return np.clip(-damping * qdot, -limits, limits)


def _mode_tick(x, tau, limits, quat0, h, estop, request, cfg, mode, timers) -> None:
    """One tick of :class:`~drake_qmpc.systems.modes.ModeManager` in place: ``mode`` (3,)
    [mode, reason, entered at] (entered at is set by the caller), ``timers`` (3,) how long
    each fault has held; ``cfg`` = (nonfinite_s, saturation_s, tilt_s, tilt_limit)."""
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
        tilted = tilt_of((x[quat0], x[quat0 + 1], x[quat0 + 2], x[quat0 + 3])) > cfg[3]
    timers[0] = timers[0] + h if not finite else 0.0
    timers[1] = timers[1] + h if saturated else 0.0
    timers[2] = timers[2] + h if tilted else 0.0
    new, reason = next_mode_floats(int(mode[0]), request, estop, timers[0], timers[1],
                                   timers[2], (cfg[0], cfg[1], cfg[2]))
    if reason >= 0:
        mode[0], mode[1], mode[2] = float(new), float(reason), -1.0


_mode_tick = njit(_mode_tick)
