"""When a run counts as a fall (pure numpy): one definition for the simulator's stop and
for anything that judges a logged run."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass
class FallCriteria:
    """When a run counts as a fall and stops early."""

    # Base height below this fraction of the nominal standing height [-].
    min_height_frac: float = 0.6
    # Tilt (angle between body z and world z) above this [rad].
    max_tilt: float = 1.0

    def validate(self) -> None:
        if not 0.0 <= self.min_height_frac < 1.0:
            raise ValueError(f"min_height_frac must be in [0, 1), got {self.min_height_frac}")
        if not 0.0 < self.max_tilt <= math.pi:
            raise ValueError(f"max_tilt must be in (0, pi] rad, got {self.max_tilt}")


def tilt_of_quaternion(qw: float, qx: float, qy: float, qz: float) -> float:
    """Angle between the body z axis and the world z axis [rad], of a (not necessarily
    unit) quaternion: ``arccos(R[2, 2])`` with ``R[2, 2] = 1 - 2 (x^2 + y^2) / |q|^2``;
    independent of yaw (``= arccos(cos(roll) cos(pitch))``)."""
    n2 = qw * qw + qx * qx + qy * qy + qz * qz
    if not n2 > 0.0:
        return math.nan
    return math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * (qx * qx + qy * qy) / n2)))


def is_fallen(base_height: float, quat_wxyz, body_contact: bool, *, nominal_height: float,
              criteria: FallCriteria) -> bool:
    """True if the robot has fallen: the base lower than ``min_height_frac`` of the
    nominal height, a tilt beyond ``max_tilt``, the body (not a foot) on the ground, or a
    non-finite state.

    Args:
        base_height: base height above the ground [m].
        quat_wxyz: the base orientation (4 floats).
        body_contact: whether a non-foot body touches the ground.
        nominal_height: the standing base height [m], > 0.
        criteria: the thresholds.
    """
    tilt = tilt_of_quaternion(*quat_wxyz)
    if not (math.isfinite(base_height) and math.isfinite(tilt)):
        return True
    return (base_height < criteria.min_height_frac * nominal_height
            or tilt > criteria.max_tilt or bool(body_contact))
