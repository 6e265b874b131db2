"""StateEstimator: the estimated robot state of Fig. 2, from the plant state.

Like the paper's estimator (motion capture fused with an IMU, Sec. IV-A) it reports the
base pose and twist, the joint states and the feet's contact points, and low-pass filters
the estimated velocities. Optional Gaussian noise and constant biases (seeded, off by
default) stand in for sensor error.
"""


import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, LegGeometry, foot_positions_floats
from drake_qmpc.core.so3 import exp_so3, quat_to_rotation_floats, rotation_to_rpy

# The estimated state has the plant's own layout x = [q; v] (documented in robot.py).
from drake_qmpc.robot import NQ, NV, NX  # noqa: F401  (re-exported for the systems)


@dataclass
class EstimatorConfig:
    """Parameters of the StateEstimator."""

    # Update period [s] (the paper: 500 Hz).
    period: float = 0.002
    # Cutoff of the first-order low-pass on the estimated base and joint velocities [Hz];
    # 0 disables the filter.
    velocity_cutoff_hz: float = 60.0

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"period must be > 0, got {self.period}")
        if self.velocity_cutoff_hz < 0:
            raise ValueError(f"velocity_cutoff_hz must be >= 0, got {self.velocity_cutoff_hz}")


@dataclass
class SensorNoise:
    """Estimation error: white Gaussian noise and constant biases (seeded; off by default)."""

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


def quat_wxyz_to_rotation(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion [w, x, y, z]."""
    return np.array(quat_to_rotation_floats(np.asarray(q, dtype=float).tolist())).reshape(3, 3)


def rotation_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] with w >= 0 of a rotation matrix."""
    from pydrake.math import RotationMatrix

    q = RotationMatrix(np.asarray(R, dtype=float)).ToQuaternion().wxyz()
    return q if q[0] >= 0 else -q


def unpack_state(x: np.ndarray) -> dict[str, np.ndarray]:
    """Named views of a plant-layout state x = [quat, p, q_j, w, v, qd_j] (37,)."""
    return {
        "quat": x[0:4], "p": x[4:7], "q": x[7:19],
        "w": x[19:22], "v": x[22:25], "qd": x[25:37],
    }


def contact_points_world(x: np.ndarray, geom: LegGeometry = DEFAULT_GEOMETRY) -> np.ndarray:
    """(4, 3) ground contact points of the feet: sphere centers minus the radius along z."""
    xs = np.asarray(x, dtype=float).tolist()
    r = quat_to_rotation_floats(xs[0:4])
    px, py, pz = xs[4:7]
    pz -= geom.foot_radius
    out = []
    for fx, fy, fz in foot_positions_floats(xs[7:19], geom):  # p + R p_BF
        out.append((px + (r[0] * fx + r[1] * fy + r[2] * fz),
                    py + (r[3] * fx + r[4] * fy + r[5] * fz),
                    pz + (r[6] * fx + r[7] * fy + r[8] * fz)))
    return np.array(out)


class StateEstimator(LeafSystem):
    """Estimates the base and joint state (and the feet's contact points) at 500 Hz.

    .. pydrake_system::

        name: StateEstimator
        input_ports:
        - plant_state
        output_ports:
        - estimated_state
        - foot_positions
        - body_state

    ``estimated_state`` has the plant's layout x = [quat_WB (wxyz), p_WB, q_joints,
    w_WB_W, v_WB_W, qdot_joints] (37,). ``foot_positions`` (12,) stacks the four feet's
    contact points p_WF in world (leg order FL, FR, RL, RR). ``body_state`` (12,) is
    [p_WB, roll-pitch-yaw, v_WB_W, w_WB_W] for logs and plots.
    """

    def __init__(self, config: EstimatorConfig | None = None,
                 noise: SensorNoise | None = None, geometry: LegGeometry = DEFAULT_GEOMETRY):
        super().__init__()
        self._cfg = config or EstimatorConfig()
        self._cfg.validate()
        self._noise = noise or SensorNoise()
        self._noise.validate()
        self._noisy = self._noise.active
        self._geom = geometry
        fc = self._cfg.velocity_cutoff_hz
        self._alpha = 1.0 if fc <= 0 else 1.0 - np.exp(-2.0 * np.pi * fc * self._cfg.period)
        self._plant_state_port = self.DeclareVectorInputPort("plant_state", NX)
        # Until the initialization event reads the plant, hold a valid (identity) pose.
        x_default = np.zeros(NX)
        x_default[0] = 1.0
        self._state_index = self.DeclareDiscreteState(x_default)
        # The feet's contact points are computed with the estimate (every consumer needs
        # them every tick) and output straight from the state, like the estimate itself.
        self._feet_index = self.DeclareDiscreteState(
            contact_points_world(x_default, geometry).reshape(-1))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._cfg.period, offset_sec=0.0, update=self._Update)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self._estimated_port = self.DeclareStateOutputPort("estimated_state", self._state_index)
        self._feet_port = self.DeclareStateOutputPort("foot_positions", self._feet_index)
        self._body_port = self.DeclareVectorOutputPort(
            "body_state", 12, self._CalcBody,
            prerequisites_of_calc={self.discrete_state_ticket(self._state_index)})

    # -- events ----------------------------------------------------------------------
    def _Initialize(self, context, discrete_state):
        self._Store(discrete_state, self._measure(context, step=0))

    def _Update(self, context, discrete_state):
        step = round(context.get_time() / self._cfg.period)
        meas = self._measure(context, step)
        prev = context.get_discrete_state(self._state_index).get_value()
        x = meas.copy()
        # Low-pass filter the velocities (the paper's filter on the estimated velocity).
        x[NQ:] = prev[NQ:] + self._alpha * (meas[NQ:] - prev[NQ:])
        if not math.isfinite(x.sum()):
            # A corrupt measurement never enters the filter: keep the previous estimate.
            x = prev.copy() if math.isfinite(prev.sum()) else meas
        self._Store(discrete_state, x)

    def _Store(self, discrete_state, x: np.ndarray) -> None:
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(x)
        discrete_state.get_mutable_vector(self._feet_index).SetFromVector(
            contact_points_world(x, self._geom).reshape(-1))

    def _measure(self, context, step: int) -> np.ndarray:
        x = np.array(self._plant_state_port.Eval(context), dtype=float)
        n = self._noise
        if not self._noisy or not math.isfinite(x.sum()):
            return x
        rng = np.random.default_rng([n.seed, step])
        s = unpack_state(x)
        R = quat_wxyz_to_rotation(s["quat"])
        dR = exp_so3(np.asarray(n.orientation_bias) + n.orientation * rng.normal(size=3))
        x[0:4] = rotation_to_quat_wxyz(dR @ R)
        x[4:7] += np.asarray(n.position_bias) + n.position * rng.normal(size=3)
        x[7:19] += n.joint_position * rng.normal(size=12)
        x[19:22] += np.asarray(n.angular_velocity_bias) + n.angular_velocity * rng.normal(size=3)
        x[22:25] += n.linear_velocity * rng.normal(size=3)
        x[25:37] += n.joint_velocity * rng.normal(size=12)
        return x

    # -- outputs ---------------------------------------------------------------------
    def _CalcBody(self, context, output: BasicVector):
        x = context.get_discrete_state(self._state_index).get_value()
        s = unpack_state(x)
        rpy = rotation_to_rpy(quat_wxyz_to_rotation(s["quat"]))
        output.SetFromVector(np.concatenate([s["p"], rpy, s["v"], s["w"]]))
