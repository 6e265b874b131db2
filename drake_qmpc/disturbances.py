"""Disturbances and faults as scenario options (the systems that apply them are in
:mod:`drake_qmpc.systems.disturbances`).

- ``pushes``: external wrenches on the base through the plant's
  ``applied_spatial_force`` input (``PushApplier``).
- ``payload``: an extra mass welded to the base that the controller does not know about.
- ``terrain``: ground friction, patches of other friction, a step.
- ``faults``: QP failures and non-finite estimates injected in time windows
  (``StateFaultInjector``, and ``CentroidalMpc``'s failure windows).

Sensor noise is the scenario's ``sensor_noise`` (:class:`drake_qmpc.systems.estimator.SensorNoise`).
"""


from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.errors import ConfigError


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
class Payload:
    """Extra mass on the base that the controller does not model (0 kg = none)."""

    # Mass [kg].
    mass: float = 0.0
    # Position of the payload's center in the base frame [m].
    offset: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.05])

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not self.mass >= 0:
            raise ValueError(f"mass must be >= 0, got {self.mass}")
        if len(self.offset) != 3 or not np.all(np.isfinite(self.offset)):
            raise ValueError(f"offset must be 3 finite numbers, got {self.offset}")


@dataclass
class FrictionPatch:
    """A rectangle of the ground with another friction coefficient (1 mm raised box)."""

    # Center (x, y) [m] and size (x, y) [m] of the patch.
    center: list[float] = field(default_factory=lambda: [1.0, 0.0])
    size: list[float] = field(default_factory=lambda: [1.0, 1.0])
    # Effective foot-ground friction coefficient on the patch.
    friction: float = 0.2

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not self.friction > 0:
            raise ValueError(f"friction must be > 0, got {self.friction}")
        if len(self.center) != 2 or not np.all(np.isfinite(self.center)):
            raise ValueError(f"center must be 2 finite numbers (x, y), got {self.center}")
        if len(self.size) != 2 or not min(self.size) > 0:
            raise ValueError(f"size must be 2 positive numbers (x, y), got {self.size}")


@dataclass
class Terrain:
    """The ground under the robot."""

    # Effective foot-ground friction coefficient (Table I: 0.5).
    friction: float = 0.5
    patches: list[FrictionPatch] = field(default_factory=list)
    # Height of a step up [m], in [0, 0.15] (no step down): the ground is raised by this
    # much from x = step_x [m] on, everywhere beyond; 0 = flat ground.
    step_height: float = 0.0
    step_x: float = 1.0

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        from drake_qmpc.robot import FOOT_FRICTION

        for path, mu in [("friction", self.friction)] + [
                (f"patches[{i}].friction", p.friction) for i, p in enumerate(self.patches)]:
            if not 0 < mu < 2 * FOOT_FRICTION:
                raise ValueError(f"{path} must be in (0, {2 * FOOT_FRICTION}) (reachable "
                                 f"against the feet's {FOOT_FRICTION}), got {mu}")
        for i, patch in enumerate(self.patches):
            try:
                patch.validate()
            except ValueError as err:
                raise ValueError(f"patches[{i}].{err}") from err
        if not 0 <= self.step_height <= 0.15:
            raise ValueError(f"step_height must be in [0, 0.15] m, got {self.step_height}")
        if not np.isfinite(self.step_x):
            raise ValueError(f"step_x must be finite, got {self.step_x}")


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
class Faults:
    """Software faults injected on purpose (test hooks)."""

    # While inside a window, every QP solve is treated as failed (the MPC's fallback).
    qp_failure: list[TimeWindow] = field(default_factory=list)
    # While inside a window, the estimated state seen by the controllers is NaN.
    nan_state: list[TimeWindow] = field(default_factory=list)

    def validate(self) -> None:
        """Raise ValueError naming the first bad window."""
        for name in ("qp_failure", "nan_state"):
            for i, window in enumerate(getattr(self, name)):
                try:
                    window.validate()
                except ValueError as err:
                    raise ValueError(f"{name}[{i}]: {err}") from err


def effective_to_ground_friction(mu_effective: float, mu_foot: float) -> float:
    """Ground friction that gives ``mu_effective`` against a foot of ``mu_foot``.

    Drake combines two geometries' friction as ``2 mu1 mu2 / (mu1 + mu2)``.
    """
    if not 0 < mu_effective < 2 * mu_foot:
        raise ConfigError(f"friction {mu_effective} is not reachable with feet of mu "
                          f"{mu_foot} (must be below {2 * mu_foot})")
    return mu_effective * mu_foot / (2 * mu_foot - mu_effective)


def push_wrench(pushes, t: float) -> np.ndarray:
    """[torque (3), force (3)] in world that the pushes apply at time t [N m, N]."""
    w = np.zeros(6)
    for p in pushes:
        if p.start <= t < p.start + p.duration:
            w[:3] += p.torque
            w[3:] += p.force
    return w
