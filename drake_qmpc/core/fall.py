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


#: Why a run counts as a fall, by code (0: it has not fallen): the base too low, tilted too
#: far, the body (not a foot) on the ground, or a non-finite state.
FALL_REASONS = ("", "height", "tilt", "body_contact", "non_finite")


def fall_reason(base_height: float, quat_wxyz, body_contact: bool, *, nominal_height: float,
                criteria: FallCriteria) -> tuple[int, float]:
    """Why the robot has fallen: ``(code, value)``, the code an index into
    :data:`FALL_REASONS` (0: not fallen) and the value measured (the base height [m], the
    tilt [rad]; NaN for the others). The checks in the order of :data:`FALL_REASONS`.

    Args: as :func:`is_fallen`.
    """
    tilt = tilt_of_quaternion(*quat_wxyz)
    if not (math.isfinite(base_height) and math.isfinite(tilt)):
        return 4, math.nan
    if base_height < criteria.min_height_frac * nominal_height:
        return 1, float(base_height)
    if tilt > criteria.max_tilt:
        return 2, float(tilt)
    if body_contact:
        return 3, math.nan
    return 0, math.nan


def describe_fall(code: int, value: float, *, nominal_height: float, criteria: FallCriteria
                  ) -> str:
    """One phrase for a fall's reason (:func:`fall_reason`), e.g. ``"tilt 1.12 rad above
    max_tilt 1.00 rad"``."""
    name = FALL_REASONS[int(code)]
    if name == "height":
        return (f"base height {value:.3f} m below {criteria.min_height_frac:g} of the stance "
                f"height {nominal_height:.3f} m")
    if name == "tilt":
        return f"tilt {value:.2f} rad above max_tilt {criteria.max_tilt:.2f} rad"
    if name == "body_contact":
        return "the body touched the ground"
    if name == "non_finite":
        return "the state is not finite"
    return ""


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
    return fall_reason(base_height, quat_wxyz, body_contact, nominal_height=nominal_height,
                       criteria=criteria)[0] != 0
