"""The robot's simulated sensors (Fig. 2): IMU, joint encoders and torques, motion capture.

:class:`Sensors` is one Diagram holding them, built from the plant. Its output ports
(INTERFACES.md, issue 14):

- ``accel`` (3): specific force in the IMU frame [m/s^2] (Drake's ``Accelerometer``),
- ``gyro`` (3): angular velocity in the IMU frame [rad/s] (Drake's ``Gyroscope``),
- ``joint_q``, ``joint_v``, ``joint_tau`` (12 each): encoder angles, joint rates, measured
  torques, in the canonical joint order (``model.state_layout``: legs FL, FR, RL, RR),
- ``mocap_pose`` (7: x, y, z, qw, qx, qy, qz) and ``mocap_valid`` (1: 0 or 1).

The IMU frame is the base body's frame (at its origin). The onboard sensors are sampled
when read: a reading at time t is the true signal at t (or at t - ``latency.sensing``, through
a delay line at the plant's step) plus the noise of sample ``k = floor(t / period)``
(:mod:`drake_qmpc.core.sensors`); the IMU's bias random walk is discrete state, stepped at
the IMU's rate. Motion capture is discrete state too: captured at its rate, released
``mocap.latency_s`` later.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import (
    BasicVector,
    Diagram,
    DiagramBuilder,
    LeafSystem,
    ValueProducer,
)
from pydrake.systems.primitives import DiscreteTimeDelay
from pydrake.systems.sensors import Accelerometer, Gyroscope

from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.sensors import (
    ImuConfig,
    LatencyConfig,
    MocapConfig,
    SensorsConfig,
    delay_steps,
    encoder_sample,
    imu_sample,
    imu_scales,
    mocap_capture,
    torque_sample,
)

#: The Sensors diagram's output ports.
SENSOR_PORTS = ("accel", "gyro", "joint_q", "joint_v", "joint_tau", "mocap_pose",
                "mocap_valid")


def _step_of(t: float, period: float) -> int:
    return int(math.floor(t / period + 1e-6))


def _cache_of(system, name, size, calc, prerequisites):
    return system.DeclareCacheEntry(
        name, ValueProducer(allocate=AbstractValue.Make(np.zeros(size)).Clone, calc=calc),
        prerequisites_of_calc=prerequisites)


class ImuNoise(LeafSystem):
    """The IMU's errors on the true specific force and angular velocity.

    Inputs ``accel_true``, ``gyro_true`` (3 each, IMU frame); outputs ``accel``, ``gyro``.
    Stateless: the bias random walk at sample k is a pure function of the seed and k
    (:func:`drake_qmpc.core.sensors.imu_sample`).
    """

    def __init__(self, cfg: ImuConfig, seed: int):
        super().__init__()
        self._cfg, self._seed = cfg, int(seed)
        self._scales = imu_scales(cfg)
        self._accel_in = self.DeclareVectorInputPort("accel_true", 3)
        self._gyro_in = self.DeclareVectorInputPort("gyro_true", 3)
        self._cache = _cache_of(self, "sample", 6, self._CalcSample, {
            self.time_ticket(), self.input_port_ticket(self._accel_in.get_index()),
            self.input_port_ticket(self._gyro_in.get_index())})
        deps = {self._cache.ticket()}
        self.DeclareVectorOutputPort("accel", 3, lambda c, o: o.SetFromVector(
            self._cache.Eval(c)[0:3]), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("gyro", 3, lambda c, o: o.SetFromVector(
            self._cache.Eval(c)[3:6]), prerequisites_of_calc=deps)

    def _CalcSample(self, context, value):
        k = _step_of(context.get_time(), self._cfg.period)
        accel, gyro = imu_sample(self._accel_in.Eval(context), self._gyro_in.Eval(context),
                                 self._cfg, self._seed, k, self._scales)
        value.set_value(np.concatenate([accel, gyro]))


class JointSensors(LeafSystem):
    """Encoders and torque measurement.

    Inputs ``plant_state`` (the canonical state layout), ``applied_torques`` (12,
    canonical); outputs ``joint_q``, ``joint_v``, ``joint_tau``.
    """

    def __init__(self, model: QuadrupedModel, cfg: SensorsConfig):
        super().__init__()
        layout = model.state_layout
        self._q, self._qd = layout.q, layout.qd
        n = layout.q.stop - layout.q.start
        self._cfg, self._seed = cfg, int(cfg.seed)
        self._period = cfg.imu.period
        self._state_in = self.DeclareVectorInputPort("plant_state", layout.size)
        self._tau_in = self.DeclareVectorInputPort("applied_torques", n)
        self._enc = _cache_of(self, "encoders", 2 * n, self._CalcEncoders, {
            self.time_ticket(), self.input_port_ticket(self._state_in.get_index())})
        deps = {self._enc.ticket()}
        self.DeclareVectorOutputPort("joint_q", n, lambda c, o: o.SetFromVector(
            self._enc.Eval(c)[:n]), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort("joint_v", n, lambda c, o: o.SetFromVector(
            self._enc.Eval(c)[n:]), prerequisites_of_calc=deps)
        self.DeclareVectorOutputPort(
            "joint_tau", n, self._CalcTau,
            prerequisites_of_calc={self.time_ticket(),
                                   self.input_port_ticket(self._tau_in.get_index())})

    def _CalcEncoders(self, context, value):
        x = self._state_in.Eval(context)
        k = _step_of(context.get_time(), self._period)
        q, v = encoder_sample(x[self._q], x[self._qd], self._cfg.encoders, self._seed, k)
        value.set_value(np.concatenate([q, v]))

    def _CalcTau(self, context, output: BasicVector):
        k = _step_of(context.get_time(), self._period)
        output.SetFromVector(torque_sample(self._tau_in.Eval(context), self._cfg.torque,
                                           self._seed, k))


class MotionCapture(LeafSystem):
    """Motion capture of the base pose: captured every ``1 / rate_hz``, released
    ``latency_s`` later (a release event at the latency's offset), with noise and
    dropouts.

    Input ``plant_state`` (canonical layout); outputs ``mocap_pose`` (7), ``mocap_valid``
    (1). An invalid capture (a dropout) keeps the last valid pose with ``mocap_valid`` 0.

    State: the captures waiting for release (``m = floor(latency / period) + 1`` of
    [pose (7), valid (1)]), the dropout's captures left, the released sample; a flag set
    by the initialization event.
    """

    def __init__(self, model: QuadrupedModel, cfg: MocapConfig, seed: int):
        super().__init__()
        layout = model.state_layout
        self._quat, self._p = layout.quat, layout.p
        self._cfg, self._seed = cfg, int(seed)
        T = cfg.period
        self._m = int(math.floor(cfg.latency_s / T + 1e-9)) + 1
        offset = cfg.latency_s - (self._m - 1) * T
        self._state_in = self.DeclareVectorInputPort("plant_state", layout.size)
        # [queue (8 m, oldest first), dropout_left (1), released (8)]
        self._s = self.DeclareDiscreteState(8 * self._m + 1 + 8)
        if offset < 1e-9:
            self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._CaptureAndRelease)
        else:
            self.DeclarePeriodicDiscreteUpdateEvent(T, 0.0, self._Capture)
            self.DeclarePeriodicDiscreteUpdateEvent(T, offset, self._Release)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        # Until the initialization event has run (every initialization event reads the
        # Context as it was before them), the outputs are the true pose, valid: so an
        # estimator initializing from motion capture starts at the robot's pose.
        self._ready = self.DeclareDiscreteState(1)
        ticket = {self.discrete_state_ticket(self._s), self.discrete_state_ticket(self._ready),
                  self.input_port_ticket(self._state_in.get_index())}
        self.DeclareVectorOutputPort("mocap_pose", 7, lambda c, o: o.SetFromVector(
            self._released_now(c)[0:7]), prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("mocap_valid", 1, lambda c, o: o.SetFromVector(
            self._released_now(c)[7:8]), prerequisites_of_calc=ticket)

    def _released_now(self, context) -> np.ndarray:
        if context.get_discrete_state(self._ready).get_value()[0] < 0.5:
            return np.concatenate([self._true_pose(context), [1.0]])
        return context.get_discrete_state(self._s).get_value()[-8:]

    def _true_pose(self, context) -> np.ndarray:
        x = self._state_in.Eval(context)
        return np.concatenate([x[self._p], x[self._quat]])

    def _Initialize(self, context, discrete_state):
        sample = np.concatenate([self._true_pose(context), [1.0]])
        s = np.concatenate([np.tile(sample, self._m), [0.0], sample])
        discrete_state.get_mutable_vector(self._s).SetFromVector(s)
        discrete_state.get_mutable_vector(self._ready).SetFromVector([1.0])

    def _captured(self, context, s: np.ndarray) -> np.ndarray:
        """``s`` with a new capture pushed into the queue."""
        k = _step_of(context.get_time(), self._cfg.period)
        x = self._true_pose(context)
        pose, valid, left = mocap_capture(x[:3], x[3:], self._cfg, self._seed, k,
                                          int(round(s[8 * self._m])))
        s = s.copy()
        s[:8 * (self._m - 1)] = s[8:8 * self._m]
        s[8 * (self._m - 1):8 * self._m] = np.concatenate([pose, [1.0 if valid else 0.0]])
        s[8 * self._m] = left
        return s

    @staticmethod
    def _released(s: np.ndarray) -> np.ndarray:
        """``s`` with the oldest capture released (an invalid one keeps the last pose)."""
        s = s.copy()
        if s[7] > 0.5:
            s[-8:] = s[:8]
        else:
            s[-1] = 0.0
        return s

    def _Capture(self, context, discrete_state):
        s = context.get_discrete_state(self._s).get_value()
        discrete_state.get_mutable_vector(self._s).SetFromVector(self._captured(context, s))

    def _Release(self, context, discrete_state):
        s = context.get_discrete_state(self._s).get_value()
        discrete_state.get_mutable_vector(self._s).SetFromVector(self._released(s))

    def _CaptureAndRelease(self, context, discrete_state):
        s = context.get_discrete_state(self._s).get_value()
        discrete_state.get_mutable_vector(self._s).SetFromVector(
            self._released(self._captured(context, s)))


class Sensors(Diagram):
    """The robot's sensors, one Diagram (see the module's docstring for the ports).

    Input ports: ``body_poses``, ``body_spatial_velocities``, ``body_spatial_accelerations``
    (the plant's), ``plant_state`` (canonical layout), ``applied_torques`` (12, canonical:
    the torques the motors apply). Only the outputs named in ``outputs`` are built (a
    sensor nobody reads costs nothing), and only the inputs they need.

    ``latency.sensing`` > 0 puts a delay line (Drake's ``DiscreteTimeDelay``, at the plant's
    step ``step``) on the onboard sensors' true signals; :meth:`Prime` fills it with the
    initial values.
    """

    def __init__(self, plant, model: QuadrupedModel, cfg: SensorsConfig,
                 latency: LatencyConfig, step: float, outputs=SENSOR_PORTS):
        super().__init__()
        outputs = tuple(outputs)
        unknown = [o for o in outputs if o not in SENSOR_PORTS]
        if unknown:
            raise ValueError(f"unknown sensor outputs {unknown}; known: {SENSOR_PORTS}")
        b = DiagramBuilder()
        layout = model.state_layout
        n_joints = layout.q.stop - layout.q.start
        n_delay = delay_steps(latency.sensing, step)
        self._delays: list[tuple[object, str]] = []
        self._g = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
        self._base = plant.GetBodyByName(model.base_body)
        self._plant = plant
        self._n_delay = n_delay

        def delayed(port, size, kind):
            if n_delay == 0:
                return port
            d = b.AddNamedSystem(f"sensing_delay_{kind}",
                                 DiscreteTimeDelay(step, n_delay, size))
            b.Connect(port, d.get_input_port())
            self._delays.append((d, kind))
            return d.get_output_port()

        if "accel" in outputs or "gyro" in outputs:
            acc = b.AddNamedSystem("accelerometer", Accelerometer(
                self._base, RigidTransform(), self._g))
            gyr = b.AddNamedSystem("gyroscope", Gyroscope(self._base, RigidTransform()))
            poses = b.ExportInput(acc.get_body_poses_input_port(), "body_poses")
            velocities = b.ExportInput(acc.get_body_velocities_input_port(),
                                       "body_spatial_velocities")
            b.ExportInput(acc.get_body_accelerations_input_port(),
                          "body_spatial_accelerations")
            b.ConnectInput(poses, gyr.get_body_poses_input_port())
            b.ConnectInput(velocities, gyr.get_body_velocities_input_port())
            imu = b.AddNamedSystem("imu", ImuNoise(cfg.imu, cfg.seed))
            b.Connect(delayed(acc.get_measurement_output_port(), 3, "accel"),
                      imu.GetInputPort("accel_true"))
            b.Connect(delayed(gyr.get_measurement_output_port(), 3, "gyro"),
                      imu.GetInputPort("gyro_true"))
            for name in ("accel", "gyro"):
                if name in outputs:
                    b.ExportOutput(imu.GetOutputPort(name), name)
        joint_outputs = [o for o in ("joint_q", "joint_v", "joint_tau") if o in outputs]
        plant_state = None
        if joint_outputs:
            joints = b.AddNamedSystem("joint_sensors", JointSensors(model, cfg))
            plant_state = b.ExportInput(
                delayed_input(b, self, joints.GetInputPort("plant_state"), layout.size,
                              "state", step, n_delay), "plant_state")
            b.ExportInput(delayed_input(b, self, joints.GetInputPort("applied_torques"),
                                        n_joints, "torque", step, n_delay),
                          "applied_torques")
            for name in joint_outputs:
                b.ExportOutput(joints.GetOutputPort(name), name)
        if "mocap_pose" in outputs or "mocap_valid" in outputs:
            mocap = b.AddNamedSystem("mocap", MotionCapture(model, cfg.mocap, cfg.seed))
            # Motion capture has its own latency: it reads the undelayed state.
            if plant_state is None:
                b.ExportInput(mocap.GetInputPort("plant_state"), "plant_state")
            else:
                b.ConnectInput(plant_state, mocap.GetInputPort("plant_state"))
            for name in ("mocap_pose", "mocap_valid"):
                if name in outputs:
                    b.ExportOutput(mocap.GetOutputPort(name), name)
        b.BuildInto(self)
        self.set_name("sensors")

    def Prime(self, root_context, diagram=None) -> None:
        """Fill the sensing delay lines with the initial signals (a robot at rest: the
        accelerometer's reads the gravity's specific force ``-R_WB^T g``)."""
        if not self._delays:
            return
        plant_context = self._plant.GetMyContextFromRoot(root_context)
        R_WB = self._plant.EvalBodyPoseInWorld(plant_context, self._base).rotation().matrix()
        for delay, kind in self._delays:
            ctx = delay.GetMyMutableContextFromRoot(root_context)
            if kind == "accel":
                value = -R_WB.T @ self._g
            elif kind == "gyro":
                value = np.zeros(3)
            else:
                value = np.asarray(delay.get_input_port().Eval(ctx), dtype=float)
            # (a DiscreteTimeDelay of n steps holds n + 1 samples)
            ctx.SetDiscreteState(np.tile(value, ctx.get_discrete_state_vector().size()
                                         // value.size))


def delayed_input(b: DiagramBuilder, owner: Sensors, port, size: int, kind: str,
                  step: float, n_delay: int):
    """The input port to export for ``port``: itself, or a delay line's input feeding it."""
    if n_delay == 0:
        return port
    d = b.AddNamedSystem(f"sensing_delay_{kind}", DiscreteTimeDelay(step, n_delay, size))
    b.Connect(d.get_output_port(), port)
    owner._delays.append((d, kind))
    return d.get_input_port()


def sensor_inputs_of(system) -> list[str]:
    """The names of ``system``'s input ports that are sensor outputs."""
    return [system.get_input_port(i).get_name() for i in range(system.num_input_ports())
            if system.get_input_port(i).get_name() in SENSOR_PORTS]
