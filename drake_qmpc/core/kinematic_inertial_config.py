"""The ``kinematic_inertial`` estimator's parameters (scenario YAML:
``estimator.kinematic_inertial``); the estimator itself is
:mod:`drake_qmpc.core.kinematic_inertial`'s."""

import math
from dataclasses import dataclass


@dataclass
class KinematicInertialConfig:
    """Parameters of the ``kinematic_inertial`` estimator (scenario YAML:
    ``estimator.kinematic_inertial``). Noises are standard deviations."""

    # -- attitude (Mahony filter) --
    # Proportional gain of the accelerometer's correction [rad/s per unit error]: the
    # bandwidth at which roll and pitch follow the accelerometer (small: trotting shakes).
    attitude_kp: float = 0.3
    # Integral gain [rad/s^2 per unit error]: how fast the gyro bias is learned (slowly:
    # a fast integral learns the trot's transients as a bias).
    attitude_ki: float = 0.01
    # Cutoff of the base acceleration the accelerometer's reading is compensated for [Hz]:
    # the derivative of the KF's velocity (which the legs' kinematics hold), low-passed;
    # 0: no compensation (a sustained acceleration then tilts the estimate).
    acceleration_cutoff_hz: float = 2.0
    # The accelerometer corrects with full weight when its reading's norm is the expected
    # one and the base does not accelerate, and none when the norm's error plus half the
    # estimated acceleration reach this fraction of g (linear in between) [-]; 0 ignores
    # the accelerometer.
    accel_gate: float = 2.0
    # -- position and velocity (Kalman filter) --
    # White noise of the IMU acceleration, the KF's input [m/s^2/sqrt(Hz)].
    accel_noise: float = 0.1
    # Process noise of the base position [m/sqrt(s)].
    position_process_noise: float = 0.002
    # Process noise of a foot in contact, a still foot that may slip [m/sqrt(s)].
    foot_process_noise: float = 0.005
    # Process noise of a swinging foot, free to move [m/sqrt(s)].
    swing_foot_process_noise: float = 2.0
    # Error of a foot's position relative to the base from the leg kinematics [m].
    kinematic_position_noise: float = 0.002
    # Error of the base velocity a foot in contact implies (joint velocities, a rolling
    # or sliding foot) [m/s].
    kinematic_velocity_noise: float = 0.05
    # Error of the flat-ground assumption on a contact foot's height [m]; 0 measures no
    # foot height (uneven ground: the height then drifts as x and y do).
    foot_height_noise: float = 0.005
    # Height of the flat ground [m] (the foot sphere's center is a foot radius above it).
    ground_height: float = 0.0
    # A foot's trust ramps from 0 to 1 over this time after its touchdown [s].
    trust_ramp: float = 0.02
    # Slip gate: a contact foot whose still-foot velocity is farther than this many
    # standard deviations from the predicted base velocity loses trust as the square of
    # the ratio [-]; 0: no gate.
    slip_gate: float = 3.0
    # Height gate: a contact foot's flat-ground height measurement farther than this many
    # standard deviations from the foot's estimated height is dropped (the foot stands on
    # a step or a stone, not on the flat ground) [-]; 0: no gate.
    height_gate: float = 5.0
    # Initial standard deviations of the base velocity [m/s] and of the feet relative to
    # the base [m] (the position and attitude start from the initial state).
    initial_velocity_std: float = 0.1
    initial_foot_std: float = 0.01
    # -- contacts --
    # Vertical ground force on a foot at which the force alone says "contact" with
    # probability 0.5 [N], and the logistic's width [N].
    contact_force_threshold: float = 15.0
    contact_force_width: float = 5.0
    # Prior probability of contact for a foot the gait schedules in stance (1 minus it
    # for a scheduled swing) [-], in (0, 1).
    schedule_confidence: float = 0.8
    # Hysteresis on the fused probability: contact is declared above contact_on and
    # released below contact_off [-].
    contact_on: float = 0.7
    contact_off: float = 0.3
    # Subtract the legs' own gravity torques from the measured ones (when the robot's
    # model has the legs' inertia).
    leg_gravity: bool = True

    _NONNEGATIVE = ("attitude_kp", "attitude_ki", "acceleration_cutoff_hz", "accel_gate", "accel_noise",
                    "position_process_noise", "foot_height_noise", "trust_ramp", "slip_gate",
                    "height_gate")
    _POSITIVE = ("foot_process_noise", "swing_foot_process_noise", "kinematic_position_noise",
                 "kinematic_velocity_noise", "initial_velocity_std", "initial_foot_std",
                 "contact_force_width")

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        for name in self._NONNEGATIVE + self._POSITIVE + (
                "ground_height", "contact_force_threshold", "schedule_confidence",
                "contact_on", "contact_off"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        for name in self._NONNEGATIVE:
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in self._POSITIVE:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("schedule_confidence", "contact_on", "contact_off"):
            if not 0 < getattr(self, name) < 1:
                raise ValueError(f"{name} must be in (0, 1), got {getattr(self, name)}")
        if not self.contact_off <= self.contact_on:
            raise ValueError(f"contact_off must be <= contact_on, got {self.contact_off} > "
                             f"{self.contact_on}")
        if not isinstance(self.leg_gravity, bool):
            raise ValueError(  # noqa: TRY004 (bad config: a ValueError, as the others)
                f"leg_gravity must be true or false, got {self.leg_gravity!r}")
