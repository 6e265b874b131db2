"""The robot's simulated sensors (Fig. 2): IMU, joint encoders and torques, motion capture.

:class:`Sensors` is one Diagram holding them, built from the plant. Its output ports
(INTERFACES.md, issue 14):

- ``accel`` (3): specific force in the IMU frame [m/s^2] (Drake's ``Accelerometer``),
- ``gyro`` (3): angular velocity in the IMU frame [rad/s] (Drake's ``Gyroscope``),
- ``joint_q``, ``joint_v``, ``joint_tau`` (12 each): encoder angles, joint rates, measured
  torques, in the canonical joint order (``model.state_layout``: legs FL, FR, RL, RR),
- ``mocap_pose`` (7: x, y, z, qw, qx, qy, qz) and ``mocap_valid`` (1: 0 or 1).

The IMU frame is ``sensors.imu.position`` and ``rpy`` in the robot's IMU frame (its robot
YAML's ``imu_frame``; by default the base frame at its origin). The onboard sensors are sampled
when read: a reading at time t is the true signal at t (or at t - ``latency.sensing``, through
a delay line at the plant's step) plus the noise of sample ``k = floor(t / period)``
(:mod:`drake_qmpc.core.sensors`: the IMU's bias random walk too is a pure function of the
seed and k, so they hold no state). Motion capture is discrete state: captured at its
rate, released ``mocap.latency_s`` later.

The onboard sensors run at 500 Hz in the closed loop, so their Python is kept to one
callback per sample: :class:`SensorNoise` looks up the sample's noise row (every term of
every sensor, drawn a block of samples at a time), and Drake's C++ primitives (``Adder``,
``Demultiplexer``, ``Gain``) add it to the true signals and count the encoders, in the
order of operations of :mod:`drake_qmpc.core.sensors`'s ``*_sample`` functions (so the
outputs are theirs bit for bit).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import (
    BasicVector,
    Diagram,
    DiagramBuilder,
    LeafSystem,
)
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    DiscreteTimeDelay,
    Gain,
    MatrixGain,
    Multiplexer,
    ZeroOrderHold,
)
from pydrake.systems.sensors import Accelerometer, Gyroscope

from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.sensors import (
    SAMPLES_PER_BLOCK,
    LatencyConfig,
    MocapConfig,
    SensorsConfig,
    delay_steps,
    encoder_noise_rows,
    imu_noise_rows,
    imu_scales,
    mocap_capture,
    torque_noise_rows,
)

#: The Sensors diagram's output ports.
SENSOR_PORTS = ("accel", "gyro", "joint_q", "joint_v", "joint_tau", "mocap_pose",
                "mocap_valid")


def _step_of(t: float, period: float) -> int:
    return int(math.floor(t / period + 1e-6))


class SensorNoise(LeafSystem):
    """The onboard sensors' noise terms of sample ``k = floor(t / period)``: one output
    ``noise``, the concatenation of ``terms`` (name, size), a function of the time only.

    A term of sample k is row ``k mod SAMPLES_PER_BLOCK`` of ``rows(block)`` (a
    (SAMPLES_PER_BLOCK, size) array, a pure function of the block; the last block is
    memoized), so a sample costs one row lookup; C++ adders put the terms on the true
    signals (:class:`Sensors`).
    """

    def __init__(self, period: float, terms):
        super().__init__()
        self._period = float(period)
        self._terms = tuple(terms)  # (name, size, rows(block) -> (SAMPLES_PER_BLOCK, size))
        self._memo = (-1, None)
        size = sum(n for _, n, _ in self._terms)
        self.DeclareVectorOutputPort("noise", size, self._CalcNoise,
                                     prerequisites_of_calc={self.time_ticket()})

    @property
    def sizes(self) -> list[int]:
        return [n for _, n, _ in self._terms]

    def block_rows(self, block: int) -> np.ndarray:
        """(SAMPLES_PER_BLOCK, size): every term of the samples of ``block``."""
        rows = np.hstack([rows_of(block) for _, _, rows_of in self._terms])
        rows.setflags(write=False)
        return rows

    def _CalcNoise(self, context, output: BasicVector):
        block, i = divmod(_step_of(context.get_time(), self._period), SAMPLES_PER_BLOCK)
        memo_block, rows = self._memo
        if memo_block != block:
            rows = self.block_rows(block)
            self._memo = (block, rows)  # one assignment: safe across threads
        output.SetFromVector(rows[i])


#: 1.5 * 2^52: for |y| < 2^51, ``(y + _RINT) - _RINT`` is y rounded to the nearest
#: integer, ties to even (IEEE double arithmetic), i.e. ``np.rint(y)``.
_RINT = 1.5 * 2.0**52


def quantizer(b: DiagramBuilder, n: int, counts_per_rev: int):
    """The encoders' count in C++ (no Python per sample): the (input, output) ports of
    ``((u / lsb + _RINT) - _RINT) lsb``, bit for bit
    :func:`drake_qmpc.core.sensors.quantize` (``np.rint(u * (1 / lsb)) * lsb``, for
    angles below 2^51 counts)."""
    lsb = 2.0 * math.pi / counts_per_rev
    to_counts = b.AddNamedSystem("encoder_counts", Gain(1.0 / lsb, n))
    port = to_counts.get_output_port()
    for sign in (1.0, -1.0):
        add = b.AddNamedSystem(f"encoder_round{'_back' if sign < 0 else ''}", Adder(2, n))
        shift = b.AddNamedSystem(f"encoder_round_shift{'_back' if sign < 0 else ''}",
                                 ConstantVectorSource(np.full(n, sign * _RINT)))
        b.Connect(port, add.get_input_port(0))
        b.Connect(shift.get_output_port(), add.get_input_port(1))
        port = add.get_output_port()
    to_angle = b.AddNamedSystem("encoder_angles", Gain(lsb, n))
    b.Connect(port, to_angle.get_input_port())
    return to_counts.get_input_port(), to_angle.get_output_port()


class MotionCapture(LeafSystem):
    """Motion capture of the base pose: capture k at ``k / rate_hz``, released
    ``latency_s`` later, with noise and dropouts.

    Inputs ``plant_state`` (canonical layout) and, ticking every two steps,
    ``previous_pose`` (7: [p, quat] at the last plant step, a C++ ZeroOrderHold of
    :class:`Sensors`); output ``sample``, its state, whose first 8 entries are the released
    pose (7) and its validity (1): a state output port (read at 500 Hz, it costs no Python;
    :class:`Sensors` splits them off as ``mocap_pose`` and ``mocap_valid`` in C++). An invalid capture
    (a dropout) keeps the last valid pose with ``mocap_valid`` 0.

    The plant is discrete, so its state between two of its steps is that of the last
    one: a capture at time c sees the pose an event at the first step at or after c
    sees, and a reader ticking after a release at r sees it as after one at the last
    step at or before r. So the captures and releases run on the plant's step grid (120 Hz
    captures off it made the simulator stop 240 more times a second, ~10 % of the closed
    loop): every ``tick_steps`` steps (1, or 2 for readers ticking every two steps, as
    the 500 Hz estimator: then a capture due one step before a tick takes
    ``previous_pose``, and a release due one step before it happens at the tick before),
    with the same samples at the readers' ticks as at the exact times (but at exact ties
    of floating-point times, and for a latency under a tick, whose release waits for its
    capture's tick). Ticks with nothing due return at once (a constant schedule).

    State, one group: the released pose; its validity; the captures waiting for release
    (oldest first, of [pose (7), valid (1), k (1)]), their count, an unused slot, the
    dropout's captures left. :meth:`Prime` (called by :class:`Sensors`' ``Prime``) fills the
    released sample with the robot's initial pose, so an estimator initializing from
    motion capture starts at it; the initialization event does the same from the
    Context it sees.
    """

    def __init__(self, model: QuadrupedModel, cfg: MocapConfig, seed: int, step: float,
                 tick_steps: int = 1):
        super().__init__()
        if tick_steps not in (1, 2):
            raise ValueError(f"tick_steps must be 1 or 2, got {tick_steps}")
        layout = model.state_layout
        self._pose_of_state = np.r_[layout.p, layout.quat]  # [p, quat] of the state
        self._cfg, self._seed = cfg, int(seed)
        self._T, self._lat, self._step = cfg.period, cfg.latency_s, float(step)
        self._m = int(tick_steps)
        self._n = int(math.floor((cfg.latency_s + 2 * step) / cfg.period + 1e-9)) + 2
        self._state_in = self.DeclareVectorInputPort("plant_state", layout.size)
        self._previous_in = (self.DeclareVectorInputPort("previous_pose", 7)
                             if self._m == 2 else None)
        # A robot standing at the origin until primed.
        rest = np.array([0.0, 0.0, model.nominal_base_height, 1.0, 0.0, 0.0, 0.0, 1.0])
        # One group (a tick reads and writes it once): [released pose (7), its validity
        # (1), the queue (9 n), its count, (unused), the dropout's captures left].
        self._Q = 8
        self._size = 8 + 9 * self._n + 3
        self._s = self.DeclareDiscreteState(np.concatenate([rest, np.zeros(self._size - 8)]))
        # At the plant's own step times (others would make the simulator stop between
        # the plant's steps; 2 step = step + step exactly in floating point).
        self.DeclarePeriodicDiscreteUpdateEvent(self._m * self._step, 0.0, self._Tick)
        self._cycle, self._phases = self._due_phases()
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        # The whole state: Sensors splits the released pose and validity off (C++).
        self.DeclareStateOutputPort("sample", self._s)

    @property
    def tick_steps(self) -> int:
        return self._m

    def _true_pose(self, context) -> np.ndarray:
        return self._state_in.Eval(context)[self._pose_of_state]

    def _at_rest(self, context, discrete_state) -> None:
        """No capture waiting; the released one the true pose now, valid."""
        s = np.zeros(self._size)
        s[0:7], s[7] = self._true_pose(context), 1.0
        discrete_state.get_mutable_vector(self._s).SetFromVector(s)

    def Prime(self, context) -> None:
        """Fill the state from the true pose in ``context`` (this system's)."""
        self._at_rest(context, context.get_mutable_discrete_state())

    def _Initialize(self, context, discrete_state):
        self._at_rest(context, discrete_state)

    def _capture_step(self, k: int) -> int:
        """The plant step of capture k: the first at or after ``k period``."""
        return math.ceil(k * self._T / self._step - 1e-9)

    def _release_tick(self, k: float) -> int:
        """The step of the tick releasing capture k: the last at or before ``k period +
        latency``, and not before its capture's tick."""
        m = self._m
        release = math.floor((k * self._T + self._lat) / self._step + 1e-9) // m * m
        return max(release, -(-self._capture_step(int(k)) // m) * m)

    def _due_phases(self):
        """(cycle, phases): the ticks with a capture or a release are the steps ``n``
        with ``n % cycle`` in ``phases`` when ``period / step`` is a fraction p/q of a
        small q (120 Hz at 1 ms: 25/3); (0, None) otherwise (every tick computes)."""
        ratio = Fraction(self._T / self._step).limit_denominator(64)
        if abs(float(ratio) * self._step - self._T) > 1e-12 * self._T \
                or ratio.denominator > 16:
            return 0, None
        cycle = math.lcm(ratio.numerator, self._m)  # steps; q captures each
        per_cycle = ratio.denominator * cycle // ratio.numerator
        lag = math.floor((self._lat + 2 * self._step) / self._T) + 1
        phases = {-(-self._capture_step(j) // self._m) * self._m % cycle
                  for j in range(per_cycle)}
        phases |= {self._release_tick(j) % cycle for j in range(lag, lag + per_cycle)}
        return cycle, frozenset(phases)

    def _Tick(self, context, discrete_state):
        t = context.get_time()
        m = self._m
        n_t = round(t / self._step)
        if self._cycle and n_t % self._cycle not in self._phases:
            return  # most ticks: nothing due
        n, Q = self._n, self._Q
        s = context.get_discrete_state(self._s).get_value().tolist()
        count = int(s[Q + 9 * n])
        # Captures whose step falls in (n_t - m, n_t].
        k = max(0, math.ceil((n_t - m + 1) * self._step / self._T - 1e-9) - 1)
        while k * self._T <= t + 1e-9:
            c = self._capture_step(k)
            if n_t - m < c <= n_t:
                if c == n_t:
                    seen = self._true_pose(context)
                else:  # one step before this tick
                    seen = self._previous_in.Eval(context)
                pose, valid, left = mocap_capture(seen[:3], seen[3:], self._cfg, self._seed,
                                                  k, int(s[Q + 9 * n + 2]))
                if count == n:  # (cannot happen: n exceeds the captures within a latency)
                    raise RuntimeError("MotionCapture: release queue full")
                j = Q + 9 * count
                s[j:j + 9] = [*pose.tolist(), 1.0 if valid else 0.0, float(k)]
                count += 1
                s[Q + 9 * n + 2] = left
            k += 1
        while count and self._release_tick(s[Q + 8]) <= n_t:
            if s[Q + 7] > 0.5:
                s[0:8] = s[Q:Q + 8]
            else:
                s[7] = 0.0
            s[Q:Q + 9 * (n - 1)] = s[Q + 9:Q + 9 * n]
            count -= 1
        s[Q + 9 * n] = count
        discrete_state.get_mutable_vector(self._s).SetFromVector(s)


class Sensors(Diagram):
    """The robot's sensors, one Diagram (see the module's docstring for the ports).

    Input ports: ``body_poses``, ``body_spatial_velocities``, ``body_spatial_accelerations``
    (the plant's), ``plant_state`` (canonical layout), ``applied_torques`` (12, canonical:
    the torques the motors apply). Only the outputs named in ``outputs`` are built (a
    sensor nobody reads costs nothing), and only the inputs they need.

    ``latency.sensing`` > 0 puts a delay line (Drake's ``DiscreteTimeDelay``, at the plant's
    step ``step``) on the onboard sensors' true signals; :meth:`Prime` fills it with the
    initial values. ``reader_period``: the period of the estimator reading the motion
    capture (two steps: :class:`MotionCapture` ticks every two steps).
    """

    def __init__(self, plant, model: QuadrupedModel, cfg: SensorsConfig,
                 latency: LatencyConfig, step: float, outputs=SENSOR_PORTS,
                 reader_period: float | None = None):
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
        self._mocap = None
        self._previous_pose = None
        self._R_BS = cfg.imu.pose_in_base(model)[0]
        self._g = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
        self._base = plant.GetBodyByName(model.base_body)
        self._plant = plant
        self._n_delay = n_delay
        # the noise terms: (name, size, the adder's input, rows(block)), one SensorNoise
        noise = []

        def delayed(port, size, kind):
            if n_delay == 0:
                return port
            d = b.AddNamedSystem(f"sensing_delay_{kind}",
                                 DiscreteTimeDelay(step, n_delay, size))
            b.Connect(port, d.get_input_port())
            self._delays.append((d, kind))
            return d.get_output_port()

        if "accel" in outputs or "gyro" in outputs:
            R_BS, p_BS = cfg.imu.pose_in_base(model)
            X_BS = RigidTransform(RotationMatrix(R_BS), p_BS)
            acc = b.AddNamedSystem("accelerometer", Accelerometer(self._base, X_BS, self._g))
            gyr = b.AddNamedSystem("gyroscope", Gyroscope(self._base, X_BS))
            poses = b.ExportInput(acc.get_body_poses_input_port(), "body_poses")
            velocities = b.ExportInput(acc.get_body_velocities_input_port(),
                                       "body_spatial_velocities")
            b.ExportInput(acc.get_body_accelerations_input_port(),
                          "body_spatial_accelerations")
            b.ConnectInput(poses, gyr.get_body_poses_input_port())
            b.ConnectInput(velocities, gyr.get_body_velocities_input_port())
            # accel, gyro = ((true + constant bias) + bias walk) + white noise
            true = b.AddNamedSystem("imu_true", Multiplexer([3, 3]))
            b.Connect(delayed(acc.get_measurement_output_port(), 3, "accel"),
                      true.get_input_port(0))
            b.Connect(delayed(gyr.get_measurement_output_port(), 3, "gyro"),
                      true.get_input_port(1))
            imu = b.AddNamedSystem("imu", Adder(4, 6))
            constant = b.AddNamedSystem("imu_bias", ConstantVectorSource(
                imu_scales(cfg.imu)[1]))
            b.Connect(true.get_output_port(), imu.get_input_port(0))
            b.Connect(constant.get_output_port(), imu.get_input_port(1))
            noise.append(("imu_walk", 6, imu.get_input_port(2),
                          lambda k, c=cfg.imu, s=cfg.seed: imu_noise_rows(c, s, k)[0]))
            noise.append(("imu_white", 6, imu.get_input_port(3),
                          lambda k, c=cfg.imu, s=cfg.seed: imu_noise_rows(c, s, k)[1]))
            split = b.AddNamedSystem("imu_split", Demultiplexer([3, 3]))
            b.Connect(imu.get_output_port(), split.get_input_port())
            for i, name in enumerate(("accel", "gyro")):
                if name in outputs:
                    b.ExportOutput(split.get_output_port(i), name)
        plant_state = None
        enc = cfg.encoders
        if "joint_q" in outputs or "joint_v" in outputs:
            # the canonical state [quat, p, q, w, v, qd] -> q, qd (in C++: bit for bit)
            L = layout
            if not (L.quat.stop == L.p.start and L.p.stop == L.q.start
                    and L.q.stop == L.w.start and L.w.stop == L.v.start
                    and L.v.stop == L.qd.start and L.qd.stop == L.size):
                raise ValueError("Sensors: the state layout is not [quat, p, q, w, v, qd]")
            joints = b.AddNamedSystem("joint_state", Demultiplexer(
                [L.q.start, n_joints, L.qd.start - L.q.stop, n_joints]))
            plant_state = b.ExportInput(delayed_input(b, self, joints.get_input_port(),
                                                      layout.size, "state", step, n_delay),
                                        "plant_state")
            noisy = enc.position_noise > 0 or enc.velocity_noise > 0
            for name, i, which in (("joint_q", 1, 0), ("joint_v", 3, 1)):
                if name not in outputs:
                    continue
                signal = joints.get_output_port(i)
                if noisy:  # true + noise
                    add = b.AddNamedSystem(f"{name}_noise", Adder(2, n_joints))
                    b.Connect(signal, add.get_input_port(0))
                    noise.append((name, n_joints, add.get_input_port(1),
                                  lambda k, w=which: encoder_noise_rows(
                                      enc, cfg.seed, k, n_joints)[w]))
                    signal = add.get_output_port()
                if name == "joint_q" and enc.counts_per_rev > 0:
                    counts_in, counts_out = quantizer(b, n_joints, enc.counts_per_rev)
                    b.Connect(signal, counts_in)
                    signal = counts_out
                b.ExportOutput(signal, name)
        if "joint_tau" in outputs:
            # (true + bias) + white noise
            terms = [cfg.torque.bias != 0, cfg.torque.noise > 0]
            tau = b.AddNamedSystem("joint_tau_noise", Adder(1 + sum(terms), n_joints))
            b.ExportInput(delayed_input(b, self, tau.get_input_port(0), n_joints, "torque",
                                        step, n_delay), "applied_torques")
            if terms[0]:
                bias = b.AddNamedSystem("torque_bias", ConstantVectorSource(
                    np.full(n_joints, float(cfg.torque.bias))))
                b.Connect(bias.get_output_port(), tau.get_input_port(1))
            if terms[1]:
                noise.append(("joint_tau", n_joints, tau.get_input_port(1 + terms[0]),
                              lambda k: torque_noise_rows(cfg.torque, cfg.seed, k,
                                                          n_joints)))
            b.ExportOutput(tau.get_output_port(), "joint_tau")
        if noise:
            source = b.AddNamedSystem("sensor_noise", SensorNoise(
                cfg.imu.period, [(name, n, rows) for name, n, _, rows in noise]))
            split = b.AddNamedSystem("sensor_noise_split", Demultiplexer(source.sizes))
            b.Connect(source.get_output_port(), split.get_input_port())
            for i, (_, _, port, _) in enumerate(noise):
                b.Connect(split.get_output_port(i), port)
        if "mocap_pose" in outputs or "mocap_valid" in outputs:
            # Ticking with a reader every two steps (the 500 Hz estimator) halves its
            # Python events; then it reads the pose of the last step from a C++ hold.
            tick = 2 if reader_period is not None and abs(reader_period - 2 * step) \
                < 1e-12 * step else 1
            mocap = b.AddNamedSystem("mocap", MotionCapture(model, cfg.mocap, cfg.seed,
                                                            step, tick_steps=tick))
            self._mocap = mocap
            # Motion capture has its own latency: it reads the undelayed state.
            if plant_state is None:
                plant_state = b.ExportInput(mocap.GetInputPort("plant_state"), "plant_state")
            else:
                b.ConnectInput(plant_state, mocap.GetInputPort("plant_state"))
            if tick == 2:
                select = np.zeros((7, layout.size))
                select[0:3, layout.p] = np.eye(3)
                select[3:7, layout.quat] = np.eye(4)
                pose = b.AddNamedSystem("mocap_pose_of_state", MatrixGain(select))
                self._previous_pose = b.AddNamedSystem("mocap_previous_pose",
                                                       ZeroOrderHold(step, 7))
                b.ConnectInput(plant_state, pose.get_input_port())
                b.Connect(pose.get_output_port(), self._previous_pose.get_input_port())
                b.Connect(self._previous_pose.get_output_port(),
                          mocap.GetInputPort("previous_pose"))
            split = b.AddNamedSystem("mocap_split", Demultiplexer(
                [7, 1, mocap.GetOutputPort("sample").size() - 8]))
            b.Connect(mocap.GetOutputPort("sample"), split.get_input_port())
            for i, name in enumerate(("mocap_pose", "mocap_valid")):
                if name in outputs:
                    b.ExportOutput(split.get_output_port(i), name)
        b.BuildInto(self)
        self.set_name("sensors")

    def Prime(self, root_context, diagram=None) -> None:
        """Fill the sensing delay lines with the initial signals (a robot at rest: the
        accelerometer's reads the gravity's specific force ``-R_WB^T g``) and the motion
        capture with the initial pose."""
        if self._mocap is not None:
            self._mocap.Prime(self._mocap.GetMyMutableContextFromRoot(root_context))
        if self._previous_pose is not None:
            ctx = self._previous_pose.GetMyMutableContextFromRoot(root_context)
            value = np.asarray(self._previous_pose.get_input_port().Eval(ctx), dtype=float)
            ctx.SetDiscreteState(value)
        if not self._delays:
            return
        plant_context = self._plant.GetMyContextFromRoot(root_context)
        R_WB = self._plant.EvalBodyPoseInWorld(plant_context, self._base).rotation().matrix()
        for delay, kind in self._delays:
            ctx = delay.GetMyMutableContextFromRoot(root_context)
            if kind == "accel":
                value = -(R_WB @ self._R_BS).T @ self._g  # the IMU's frame, at rest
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
