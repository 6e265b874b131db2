"""Disturbances and faults as scenario options, as data (the systems that apply them are in
:mod:`drake_qmpc.systems.disturbances`; the world's own configuration, terrain and payload,
is in :mod:`drake_qmpc.robots.environment`).

- ``pushes``: external wrenches on the base through the plant's ``applied_spatial_force``
  input (``PushApplier``).
- ``faults``: QP failures and non-finite estimates injected in time windows
  (``StateFaultInjector``, and ``CentroidalMpc``'s failure windows).
"""

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Push:
    """A constant wrench on the base CoM over a time window."""

    # Start time [s] and duration [s].
    start: float = 1.0
    duration: float = 0.1
    # Force on the base at its CoM, in world [N].
    force: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Torque on the base, in world [N m].
    torque: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not self.start >= 0:
            raise ValueError(f"start must be >= 0, got {self.start}")
        if not self.duration > 0:
            raise ValueError(f"duration must be > 0, got {self.duration}")
        for name in ("force", "torque"):
            value = getattr(self, name)
            if len(value) != 3 or not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be 3 finite numbers, got {value}")

    @property
    def impulse(self) -> float:
        """Magnitude of the linear impulse [N s]."""
        return float(np.linalg.norm(self.force) * self.duration)


@dataclass
class TimeWindow:
    """A time interval [start, end) [s]."""

    start: float = 0.0
    end: float = 0.0

    def validate(self) -> None:
        """Raise ValueError unless 0 <= start < end."""
        if not (self.start >= 0 and self.end > self.start):
            raise ValueError(f"need 0 <= start < end, got start {self.start}, end {self.end}")

    def contains(self, t: float) -> bool:
        return self.start <= t < self.end


@dataclass
class MotorCut:
    """One motor's torque cut to zero over a time window."""

    # The joint, by its index in leg order (0-11: FL abad, hip, knee, FR ..., RR knee).
    joint: int = 0
    start: float = 0.0
    end: float = 0.0

    def validate(self) -> None:
        if not (isinstance(self.joint, int) and 0 <= self.joint < 12):
            raise ValueError(f"joint must be a joint index in 0..11, got {self.joint!r}")
        TimeWindow(self.start, self.end).validate()


@dataclass
class Faults:
    """Software faults injected on purpose (test hooks)."""

    # While inside a window, every QP solve is treated as failed (the MPC's fallback).
    qp_failure: list[TimeWindow] = field(default_factory=list)
    # While inside a window, the estimated state seen by the controllers is NaN.
    nan_state: list[TimeWindow] = field(default_factory=list)
    # While inside a window, the base's estimate (attitude, position, their rates) is NaN,
    # as from a diverging estimator; the joints (their encoders) are not.
    nan_base: list[TimeWindow] = field(default_factory=list)
    # While inside a window, the e-stop is pressed (drake_qmpc.core.modes).
    e_stop: list[TimeWindow] = field(default_factory=list)
    # Weak motors: each motor gives at most this share of its effort limit (the controller
    # does not know: it still plans with the full limits).
    motor_strength: float = 1.0
    # Motors that give no torque over a window.
    motor_cuts: list[MotorCut] = field(default_factory=list)

    @property
    def motors_faulty(self) -> bool:
        """Whether the motors are weak or cut at some time."""
        return self.motor_strength != 1.0 or bool(self.motor_cuts)

    def validate(self) -> None:
        """Raise ValueError naming the first bad window."""
        for name in ("qp_failure", "nan_state", "nan_base", "e_stop", "motor_cuts"):
            for i, window in enumerate(getattr(self, name)):
                try:
                    window.validate()
                except ValueError as err:
                    raise ValueError(f"{name}[{i}]: {err}") from err
        if not 0 <= self.motor_strength <= 1:
            raise ValueError(f"motor_strength must be in [0, 1], got {self.motor_strength}")


def motor_torques(tau, t: float, limits, strength: float, cuts) -> np.ndarray:
    """The torques the motors give for the commanded ``tau`` at time ``t``: within
    ``strength`` of their effort ``limits``, and zero for a cut motor."""
    out = np.clip(np.asarray(tau, dtype=float), -strength * limits, strength * limits)
    for cut in cuts:
        if cut.start <= t < cut.end:
            out[cut.joint] = 0.0
    return out


def push_wrench(pushes, t: float) -> np.ndarray:
    """[torque (3), force (3)] in world that the pushes apply at time t [N m, N]."""
    w = np.zeros(6)
    for p in pushes:
        if p.start <= t < p.start + p.duration:
            w[:3] += p.torque
            w[3:] += p.force
    return w
