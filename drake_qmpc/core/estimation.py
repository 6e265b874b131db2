"""The state estimator's configuration and math (pure numpy): measurement error, the
velocity filter, and the feet's contact points from an estimate.

Like the paper's estimator (motion capture fused with an IMU, Sec. IV-A) the estimate is
the measured base pose and twist and joint state, with low-pass filtered velocities;
optional Gaussian noise and constant biases (seeded) stand in for sensor error.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.jit import jitable, njit, writable
from drake_qmpc.core.kinematic_inertial_config import KinematicInertialConfig
from drake_qmpc.core.layout import STATE, VectorLayout
from drake_qmpc.core.leg_kinematics import LegGeometry, feet_in_world
from drake_qmpc.core.mocap_imu import MocapImuConfig
from drake_qmpc.core.so3 import quat_exp, quat_mul

#: The values of ``estimator.kind``: ``truth`` reads the plant's true state (plus the
#: optional ``sensor_noise``); ``mocap_imu`` fuses motion capture with the IMU (the paper's
#: experiments); ``kinematic_inertial`` uses the onboard sensors only (IMU, encoders,
#: torques: Fig. 2).
ESTIMATOR_KINDS = ("truth", "mocap_imu", "kinematic_inertial")


@dataclass
class EstimatorConfig:
    """Parameters of the state estimator."""

    # Which estimator (ESTIMATOR_KINDS): truth, mocap_imu or kinematic_inertial.
    kind: str = "truth"
    # Update period [s] (the paper: 500 Hz).
    period: float = 0.002
    # Cutoff of the first-order low-pass on the estimated base and joint velocities [Hz];
    # 0 disables the filter.
    velocity_cutoff_hz: float = 60.0
    # Gains of the mocap_imu fusion.
    mocap_imu: MocapImuConfig = field(default_factory=MocapImuConfig)
    # Noises, gains and contact thresholds of the kinematic_inertial estimator.
    kinematic_inertial: KinematicInertialConfig = field(
        default_factory=KinematicInertialConfig)

    def validate(self) -> None:
        if self.kind not in ESTIMATOR_KINDS:
            raise ValueError(f"kind must be one of {', '.join(ESTIMATOR_KINDS)}, got "
                             f"{self.kind!r}")
        for name in ("mocap_imu", "kinematic_inertial"):
            try:
                getattr(self, name).validate()
            except ValueError as err:
                raise ValueError(f"{name}.{err}") from err
        if not self.period > 0:
            raise ValueError(f"period must be > 0, got {self.period}")
        if self.velocity_cutoff_hz < 0:
            raise ValueError(f"velocity_cutoff_hz must be >= 0, got {self.velocity_cutoff_hz}")


@dataclass
class TruthEstimatorNoise:
    """The truth estimator's error: white Gaussian noise and constant biases added to the
    true state (seeded; off by default). The scenario's ``sensor_noise``."""

    # Standard deviations of the noise added to each estimate (0 = none): base position
    # [m], base orientation [rad], base linear velocity [m/s], base angular velocity
    # [rad/s], joint position [rad], joint velocity [rad/s].
    position: float = 0.0
    orientation: float = 0.0
    linear_velocity: float = 0.0
    angular_velocity: float = 0.0
    joint_position: float = 0.0
    joint_velocity: float = 0.0
    # Constant biases in world: base position [m], orientation (rotation vector) [rad],
    # angular velocity [rad/s], 3 values each.
    position_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    orientation_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    angular_velocity_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Seed of the noise; the noise at step n is drawn from the stream (seed, n).
    seed: int = 0

    _STDS = ("position", "orientation", "linear_velocity", "angular_velocity",
             "joint_position", "joint_velocity")
    _BIASES = ("position_bias", "orientation_bias", "angular_velocity_bias")

    def validate(self) -> None:
        for name in self._STDS:
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in self._BIASES:
            if len(getattr(self, name)) != 3:
                raise ValueError(f"{name} must have 3 values, got {getattr(self, name)}")

    @property
    def active(self) -> bool:
        return any(getattr(self, n) > 0 for n in self._STDS) or any(
            np.any(np.asarray(getattr(self, n)) != 0) for n in self._BIASES)


def low_pass_gain(cutoff_hz: float, period: float) -> float:
    """Gain alpha of the first-order low-pass ``y += alpha (u - y)`` sampled at ``period``
    [s] with cutoff ``cutoff_hz`` [Hz]; 1 (no filter) for a cutoff of 0."""
    return 1.0 if cutoff_hz <= 0 else 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period)


def filtered_estimate(previous: np.ndarray, measured: np.ndarray, alpha: float,
                      layout: VectorLayout = STATE) -> np.ndarray:
    """The next estimate: the measured pose, velocities low-pass filtered (gain alpha).

    A non-finite measurement never enters the filter: the previous estimate is kept (or,
    if that is not finite either, the measurement).

    Args:
        previous, measured: plant-layout states; alpha: :func:`low_pass_gain`.
    """
    out = np.empty(layout.size)
    _filter_into(writable(previous), writable(measured), float(alpha), layout.w.start, out)
    return out


@jitable
def _filter_into(previous, measured, alpha: float, v0: int, out) -> None:
    """:func:`filtered_estimate` into ``out``: the velocities [w, v, qd] from index
    ``v0`` on."""
    finite = True
    for k in range(out.shape[0]):
        m = measured[k]
        out[k] = previous[k] + alpha * (m - previous[k]) if k >= v0 else m
        if not math.isfinite(out[k]):
            finite = False
    if not finite:
        keep = True
        for k in range(out.shape[0]):
            if not math.isfinite(previous[k]):
                keep = False
        src = previous if keep else measured
        for k in range(out.shape[0]):
            out[k] = src[k]


def truth_tick(previous, measured, alpha: float, w0: int, quat0: int, p0: int, q0: int,
               fk, foot_radius: float, contact_height: float, x_out, feet_out,
               contact_out) -> None:
    """One tick of the truth estimator: :func:`filtered_estimate` into ``x_out``, the
    feet's contact points (:func:`contact_points_world`) into ``feet_out`` (12) and
    whether each is below ``contact_height`` above z = 0 into ``contact_out`` (4, 0/1);
    the state's angular velocity, quaternion, position and joint angles at ``w0``,
    ``quat0``, ``p0``, ``q0``; ``fk`` the legs' constants (4, 13)."""
    _filter_into(previous, measured, alpha, w0, x_out)
    feet_in_world(x_out[quat0:quat0 + 4], x_out[p0:p0 + 3], x_out[q0:q0 + 12], fk,
                  foot_radius, feet_out)
    for i in range(4):
        contact_out[i] = 1.0 if feet_out[3 * i + 2] < contact_height else 0.0


truth_tick = njit(truth_tick)


def perturbed_measurement(x: np.ndarray, noise: TruthEstimatorNoise, step: int,
                          layout: VectorLayout = STATE) -> np.ndarray:
    """The state x with the sensor error of ``noise`` at sample
    ``step``: the noise is drawn from the stream (seed, step), so a run is reproducible
    and two runs of one seed agree whatever else ran before.

    The draws, in order: the orientation's (3), the position's (3), the joint angles' (n),
    the angular velocity's (3), the linear velocity's (3), the joint rates' (n), standard
    normals of the stream scaled by the standard deviations; the orientation error is the
    rotation ``exp(bias + sigma z)`` applied in world (``R <- dR R``); applied by one
    compiled call (:func:`_perturb_into`)."""
    x = np.array(x, dtype=float)
    if not math.isfinite(x.sum()):
        return x
    L = layout
    n_joints = L.q.stop - L.q.start
    z = np.random.default_rng([noise.seed, step]).standard_normal(12 + 2 * n_joints)
    _perturb_into(x, z, _noise_arrays(noise), L.quat.start, L.p.start, L.q.start, L.w.start,
                  L.v.start, L.qd.start, n_joints)
    return x


def _noise_arrays(noise: TruthEstimatorNoise) -> np.ndarray:
    """(15,) [sigma_p, sigma_o, sigma_w, sigma_v, sigma_q, sigma_qd, p bias (3),
    orientation bias (3), angular velocity bias (3)], kept on ``noise`` (the 500 Hz path
    reads it every tick; a dataclass's fields do not change under a run)."""
    key = (noise.position, noise.orientation, noise.angular_velocity, noise.linear_velocity,
           noise.joint_position, noise.joint_velocity, *noise.position_bias,
           *noise.orientation_bias, *noise.angular_velocity_bias)
    cached = noise.__dict__.get("_arrays")
    if cached is None or cached[0] != key:
        cached = (key, np.array(key, dtype=float))
        object.__setattr__(noise, "_arrays", cached)
    return cached[1]


def _perturb_into(x, z, c, quat0, p0, q0, w0, v0, qd0, n) -> None:
    """The kernel of :func:`perturbed_measurement`: ``x`` perturbed in place by the
    standard normals ``z`` (12 + 2 n) and the constants ``c`` of :func:`_noise_arrays`."""
    # Orientation: dq (x) q / |q|, the quaternion of dR R, with w >= 0.
    w, qx, qy, qz = x[quat0], x[quat0 + 1], x[quat0 + 2], x[quat0 + 3]
    norm = math.sqrt(w * w + qx * qx + qy * qy + qz * qz)
    dq = quat_exp(c[9] + c[1] * z[0], c[10] + c[1] * z[1], c[11] + c[1] * z[2])
    r = quat_mul(dq, (w / norm, qx / norm, qy / norm, qz / norm))
    sign = -1.0 if r[0] < 0.0 else 1.0
    for k in range(4):
        x[quat0 + k] = sign * r[k]
    for k in range(3):
        x[p0 + k] += c[6 + k] + c[0] * z[3 + k]
    for k in range(n):
        x[q0 + k] += c[4] * z[6 + k]
    for k in range(3):
        x[w0 + k] += c[12 + k] + c[2] * z[6 + n + k]
        x[v0 + k] += c[3] * z[9 + n + k]
    for k in range(n):
        x[qd0 + k] += c[5] * z[12 + n + k]


_perturb_into = njit(_perturb_into)


def contact_points_world(x: np.ndarray, geom: LegGeometry,
                         layout: VectorLayout = STATE) -> np.ndarray:
    """(4, 3) ground contact points of the feet in world: ``p_WB + R_WB p_BF`` (the foot
    sphere's center) minus the foot radius along z, from a plant-layout state x."""
    xs = np.asarray(x, dtype=float).tolist()
    out = np.empty(12)
    feet_in_world(xs[layout.quat], xs[layout.p], xs[layout.q], geom._fk, geom.foot_radius, out)
    return out.reshape(4, 3)
