"""The scenario values that depend on the robot, derived from the robot itself (pure numpy).

A robot YAML's ``defaults`` may set any scenario value; what it leaves out that depends on
the robot's size comes from here, computed from its :class:`~drake_qmpc.core.model.QuadrupedModel`
(the URDF's masses and kinematics and the YAML's stance), never from another robot. A
scenario is loaded as: the code's defaults, then :func:`derived_defaults`, then the robot
YAML's ``defaults``, then the scenario file, then ``--weights`` files
(:func:`drake_qmpc.scenario.load_scenario`).

The laws, with ``m`` the robot's mass [kg], ``W = m g`` its weight [N], ``h`` its stance
base height [m], ``d0`` the mean depth of the feet's centres below the hip-pitch joints at
the stance [m] and ``L`` the mean leg length (thigh + shank) [m]:

* **base height**: ``h`` (every reference's ``base_height``).
* **command limits** (``command_limits``): the height range ``[h - 3/7 d0, h + 1/7 d0]``
  (the paper's robot: 0.18-0.34 m about 0.30 m), the top capped where the feet would be
  deeper than ``0.95 L``; speeds and the yaw rate by Froude similarity from the paper's
  robot (``v ~ sqrt(g h)``, ``yaw rate ~ sqrt(g / h)``: 1.5 m/s forward, 0.8 m/s back,
  0.6 m/s sideways, 1.5 rad/s at ``h`` = 0.30 m), the height rate likewise, the anchor's
  position error with ``h``; roll and pitch offsets are angles and keep their defaults.
* **MPC force bounds and weight**: ``f_max = 1.2 W``, ``f_min = 0.0075 W`` per foot, the
  force weight ``w_f = 1.65 / W^2`` (the state errors' weights are the paper's; this keeps
  their balance against the forces, which scale with ``W``); the MPC's inertia the robot's
  composite one.
* **joint-torque gains**, power laws in ``m`` fitted to the gains tuned on the shipped
  robots (2.5 kg Solo12 to 87 kg HyQ): stance joint damping ``0.076 m`` N m s/rad, swing
  joint stiffness ``2.5 m^0.8`` N m/rad and damping ``0.215 m^0.6`` N m s/rad, swing-foot
  impedance ``90 m^0.8`` N/m and ``1.92 m^0.8`` N s/m; gravity compensation of the legs
  when they are more than 10 % of the mass.
* **gait and footholds**: swing height ``0.18 L``, largest foothold step ``0.57 L``.
* **the kinematic-inertial estimator's contact force** threshold ``0.116 W`` and width
  ``0.0387 W`` (15 N and 5 N for the paper's robot).
* **the attitude experiments' amplitudes**: the paper's, reduced where the legs cannot
  follow them: roll (pitch) such that the hips rise or sink by ``hip_y sin(roll)``
  (``hip_x sin(pitch)``) at most ``min(0.3 d0, 0.9 L - d0)``.

Values are rounded (heights and lengths to the millimetre, speeds to 0.01, gains to two
significant digits) so that a robot's scenario YAML reads as numbers a person would write.
The fall check needs nothing here: it is relative to the robot's stance height
(:class:`~drake_qmpc.core.fall.FallCriteria`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.constants import GRAVITY
from drake_qmpc.core.model import QuadrupedModel

__all__ = ["RobotSize", "derived_defaults", "robot_size"]

#: The paper's robot's command speeds at its 0.30 m base height, scaled to others by Froude
#: similarity: [m/s] forward, backward, sideways; [rad/s] yaw rate; [m/s] height rate.
_FROUDE_HEIGHT = 0.30
_SPEEDS = {"v_x_max": 1.5, "v_x_min": 0.8, "v_y_max": 0.6}
_YAW_RATE = 1.5
_HEIGHT_RATE = 0.2
_ACCEL = (1.0, 1.0, 2.0)  # v_x, v_y [m/s^2], yaw [rad/s^2]: Froude-invariant (~ g, g/h)
_ANGLE_RATES = (0.5, 0.5)  # roll, pitch [rad/s]
_POSITION_ERROR = 0.1  # [m] at 0.30 m
#: The paper's attitude amplitudes [rad] (roll, pitch) of stand_attitude and of
#: trot_circle_attitude; the robot's are these or less.
_PAPER_AMPLITUDES = {"stand_attitude": (0.4487989505128276, 0.4487989505128276),
                     "trot_circle_attitude": (0.3141592653589793, 0.3141592653589793)}


@dataclass(frozen=True)
class RobotSize:
    """The few numbers of a robot the laws use (see the module docstring)."""

    mass: float  # [kg]
    weight: float  # [N]
    height: float  # the stance base height h [m]
    depth: float  # the feet's mean depth below the hip-pitch joints at the stance, d0 [m]
    leg_length: float  # thigh + shank, L [m]
    leg_mass_fraction: float  # the legs' share of the mass
    hip_x: float  # the hips' mean distance ahead of / behind the base origin [m]
    hip_y: float  # and to its side [m]


def robot_size(model: QuadrupedModel) -> RobotSize:
    """The robot's mass, weight, stance height and depth, leg length, legs' share of the
    mass and the hips' mean distances from the base's centre, from ``model``."""
    g = model.geometry
    hips = np.array(g.hip_positions) + np.array(g.hip_offsets)  # hip-pitch joints, B
    leg_length = float(np.mean(np.linalg.norm(np.array(g.knee_offsets), axis=1)
                               + np.linalg.norm(np.array(g.foot_offsets), axis=1)))
    # The feet's centres lie foot_radius above the ground, the base origin h above it.
    depth = float(model.nominal_base_height - model.foot_radius + np.mean(hips[:, 2]))
    gravity = GRAVITY
    if model.leg_inertia is not None:
        gravity = float(np.linalg.norm(model.leg_inertia.gravity_W)) or GRAVITY
    legs = float(np.sum(model.leg_inertia.masses)) if model.leg_inertia is not None else 0.0
    return RobotSize(mass=model.mass, weight=model.mass * gravity,
                     height=model.nominal_base_height, depth=depth, leg_length=leg_length,
                     leg_mass_fraction=legs / model.mass if model.mass > 0 else 0.0,
                     hip_x=float(np.mean(np.abs(hips[:, 0]))),
                     hip_y=float(np.mean(np.abs(hips[:, 1]))))


def _sig(x: float, digits: int = 2) -> float:
    """``x`` to ``digits`` significant digits."""
    if x == 0 or not math.isfinite(x):
        return x
    return round(x, digits - 1 - math.floor(math.log10(abs(x))))


def _mm(x: float) -> float:
    return round(x, 3)


def _command_limits(s: RobotSize) -> dict:
    froude = math.sqrt(s.height / _FROUDE_HEIGHT)
    deepest = max(s.depth, min(8.0 / 7.0 * s.depth, 0.95 * s.leg_length))
    limits = {name: round(v * froude, 2) for name, v in _SPEEDS.items()}
    limits["yaw_rate_max"] = round(_YAW_RATE / froude, 2)
    limits["height_min"] = _mm(s.height - 3.0 / 7.0 * s.depth)
    limits["height_max"] = _mm(s.height + (deepest - s.depth))
    limits["accel"] = [*_ACCEL, _mm(_HEIGHT_RATE * froude), *_ANGLE_RATES]
    limits["max_position_error"] = _mm(_POSITION_ERROR * s.height / _FROUDE_HEIGHT)
    return limits


def _torque(s: RobotSize) -> dict:
    m = s.mass
    kd_stance = _sig(0.076 * m)

    def three(x):
        return [_sig(x)] * 3

    return {"kd_stance": [kd_stance] * 3, "safe_damping": kd_stance,
            "kp_swing": three(2.5 * m ** 0.8), "kd_swing": three(0.215 * m ** 0.6),
            "kp_cartesian": three(90.0 * m ** 0.8), "kd_cartesian": three(1.92 * m ** 0.8),
            "gravity_compensation": bool(s.leg_mass_fraction > 0.1)}


def _amplitude(paper: float, rise: float, arm: float) -> float:
    """The paper's amplitude, or the angle that lifts a hip ``arm`` off the centre by
    ``rise``, whichever is smaller [rad]."""
    if arm <= 0:
        return paper
    return round(min(paper, math.asin(min(1.0, max(0.0, rise) / arm))), 3)


def derived_defaults(model: QuadrupedModel) -> dict:
    """The robot-dependent scenario values of ``model``, as a robot YAML's ``defaults``
    mapping (a partial scenario, with ``references`` per trajectory).

    Raises:
        ValueError: the model's mass, stance height or depth is not positive.
    """
    s = robot_size(model)
    if not (s.mass > 0 and s.height > 0 and s.depth > 0 and s.leg_length > 0):
        raise ValueError(f"the robot's mass, stance height, stance depth and leg length "
                         f"must be > 0, got {s}")
    W = s.weight
    rise = min(0.3 * s.depth, 0.9 * s.leg_length - s.depth)
    refs: dict = {"all": {"base_height": _mm(s.height)}}
    for name, (roll, pitch) in _PAPER_AMPLITUDES.items():
        refs[name] = {"roll_amplitude": _amplitude(roll, rise, s.hip_y),
                      "pitch_amplitude": _amplitude(pitch, rise, s.hip_x)}
    return {
        "command_limits": _command_limits(s),
        "mpc": {"inertia_source": "composite", "mass": _mm(s.mass),
                "f_max": _sig(1.2 * W), "f_min": _sig(0.0075 * W, 1),
                "w_f": [_sig(1.65 / W ** 2)] * 3},
        "torque": _torque(s),
        "gait": {"swing_height": round(0.18 * s.leg_length, 2)},
        "foothold": {"max_step": round(0.57 * s.leg_length, 2)},
        "estimator": {"kinematic_inertial": {
            "contact_force_threshold": _sig(0.116 * W),
            "contact_force_width": _sig(0.0387 * W, 1)}},
        "references": refs,
    }
