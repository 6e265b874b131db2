"""The robot's simulated sensors (Fig. 2): IMU, joint encoders and torques, motion capture.

:class:`Sensors` is one Diagram holding them, built from the plant. Its output ports
(:data:`SENSOR_PORTS`, the sensor inputs of the estimator contract,
:mod:`drake_qmpc.systems.estimators`):

- ``accel`` (3): specific force in the IMU frame [m/s^2] (Drake's ``Accelerometer``),
- ``gyro`` (3): angular velocity in the IMU frame [rad/s] (Drake's ``Gyroscope``),
- ``joint_q``, ``joint_v``, ``joint_tau`` (12 each): encoder angles, joint rates, measured
  torques, in the canonical joint order (``model.state_layout``: legs FL, FR, RL, RR),
- ``mocap_pose`` (7: x, y, z, qw, qx, qy, qz) and ``mocap_valid`` (1: 0 or 1).

The IMU frame is ``sensors.imu.position`` and ``rpy`` in the robot's IMU frame (its robot
YAML's ``imu_frame``; by default the base frame at its origin). The onboard sensors are sampled
when read: a reading at time t is the true signal at t (or at t - ``latency.sensing``, through
a delay line at the plant's step) plus the noise of sample ``k = floor(t / period)``
(:mod:`drake_qmpc.core.sensor_noise`: the IMU's bias random walk too is a pure function of the
seed and k, so they hold no state). Motion capture is discrete state: captured at its
rate, released ``mocap.latency_s`` later.

The onboard sensors run at 500 Hz in the closed loop, so their Python is kept to one
callback per sample: :class:`SensorNoiseSource` looks up the sample's noise row (every term of
every sensor, drawn a block of samples at a time), and Drake's C++ primitives add it to
the true signals and count the encoders, in the order of operations of
:mod:`drake_qmpc.core.sensor_noise`'s ``*_sample`` functions (so the outputs are theirs bit for
bit). The true signals travel as one bus, [accel, gyro | plant state | torques], through
one delay line, one noise adder, one encoder count and one split: Drake spends about 2 us
on every system at every plant step (cache invalidation, event scheduling), which was a
third of what the sensor-based estimators cost the closed loop (docs/performance.md).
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
    EventStatus,
    LeafSystem,
)
from pydrake.systems.primitives import (
    Adder,
    AffineSystem,
    ConstantVectorSource,
    Demultiplexer,
    DiscreteTimeDelay,
    Gain,
    Multiplexer,
)
from pydrake.systems.sensors import Accelerometer, Gyroscope

from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.sensor_noise import (
    SAMPLES_PER_BLOCK,
    STREAM_MOCAP,
    encoder_noise_rows,
    imu_noise_rows,
    imu_scales,
    mocap_constants,
    mocap_tick_kernel,
    standard_normals,
    torque_noise_rows,
)
from drake_qmpc.core.sensors import LatencyConfig, MocapConfig, SensorsConfig, delay_steps

#: The Sensors diagram's output ports.
SENSOR_PORTS = ("accel", "gyro", "joint_q", "joint_v", "joint_tau", "mocap_pose",
                "mocap_valid")


#: A tick's report that it left the state alone (Drake then skips the update).
_DID_NOTHING = EventStatus.DidNothing()


def _step_of(t: float, period: float) -> int:
    return math.floor(t / period + 1e-6)


class SensorNoiseSource(LeafSystem):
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


def quantizer(b: DiagramBuilder, size: int, counts_per_rev: int, start: int, n: int):
    """The encoders' count in C++ (no Python per sample), on entries ``start:start + n``
    of a signal of ``size`` (the others pass): the (input, output) ports of
    ``((u / lsb + _RINT) - _RINT) lsb``, bit for bit
    :func:`drake_qmpc.core.sensor_noise.quantize` (``np.rint(u * (1 / lsb)) * lsb``, for
    angles below 2^51 counts; Drake's ``AffineSystem`` rounds its product and its sum
    each, as ``tests/systems/test_sensors.py`` checks on near-ties)."""
    lsb = 2.0 * math.pi / counts_per_rev
    scale, shift = np.ones(size), np.zeros(size)
    scale[start:start + n], shift[start:start + n] = 1.0 / lsb, _RINT

    def affine(name, D, y0):  # y = D u + y0, no state
        return b.AddNamedSystem(name, AffineSystem(
            np.zeros((0, 0)), np.zeros((0, size)), np.zeros(0), np.zeros((size, 0)), D, y0))

    to_counts = affine("encoder_counts", np.diag(scale), shift)  # u / lsb + _RINT
    back = affine("encoder_round", np.eye(size), -shift)  # - _RINT
    scale[start:start + n] = lsb
    to_angle = b.AddNamedSystem("encoder_angles", Gain(scale))
    b.Connect(to_counts.get_output_port(), back.get_input_port())
    b.Connect(back.get_output_port(), to_angle.get_input_port())
    return to_counts.get_input_port(), to_angle.get_output_port()


def bus_rows(size: int, pieces):
    """``rows(block)``: the (SAMPLES_PER_BLOCK, size) noise of a bus, ``pieces`` (start,
    rows_of(block)) laid at their starts, zeros elsewhere."""
    def rows(block: int) -> np.ndarray:
        out = np.zeros((SAMPLES_PER_BLOCK, size))
        for start, rows_of in pieces:
            r = rows_of(block)
            out[:, start:start + r.shape[1]] = r
        return out
    return rows


class MotionCapture(LeafSystem):
    """Motion capture of the base pose: capture k at ``k / rate_hz``, released
    ``latency_s`` later, with noise and dropouts.

    Input ``plant_state`` (canonical layout); output ``sample``, its state, whose first 8
    entries are the released pose (7) and its validity (1): a state output port (read at
    500 Hz, it costs no Python; :class:`Sensors` splits them off as ``mocap_pose`` and
    ``mocap_valid`` in C++). An invalid capture (a dropout) keeps the last valid pose with
    ``mocap_valid`` 0.

    The plant is discrete, so its state between two of its steps is that of the last
    one: a capture at time c sees the pose an event at the first step at or after c
    sees, and a reader ticking after a release at r sees it as after one at the last
    step at or before r. So the captures and releases run on the plant's step grid (120 Hz
    captures off it made the simulator stop 240 more times a second, ~10 % of the closed
    loop): a tick at every step, the same samples at the readers' ticks as at the exact
    times (but at exact ties of floating-point times). A tick with nothing due returns
    at once, telling Drake it did nothing (a constant schedule; Drake then leaves the state
    and what depends on it alone); a due one is one compiled kernel
    (:func:`drake_qmpc.core.sensor_noise.mocap_tick_kernel`).

    State, one group: the released pose; its validity; the captures waiting for release
    (oldest first, of [pose (7), valid (1), k (1)]), their count, an unused slot, the
    dropout's captures left. :meth:`Prime` (called by :class:`Sensors`' ``Prime``) fills the
    released sample with the robot's initial pose, so an estimator initializing from
    motion capture starts at it; the initialization event does the same from the
    Context it sees.
    """

    def __init__(self, model: QuadrupedModel, cfg: MocapConfig, seed: int, step: float):
        super().__init__()
        layout = model.state_layout
        self._pose_of_state = np.r_[layout.p, layout.quat]  # [p, quat] of the state
        self._seed = int(seed)
        self._T, self._lat, self._step = cfg.period, cfg.latency_s, float(step)
        self._n = math.floor((cfg.latency_s + 2 * step) / cfg.period + 1e-9) + 2
        self._state_in = self.DeclareVectorInputPort("plant_state", layout.size)
        # A robot standing at the origin until primed.
        rest = np.array([0.0, 0.0, model.nominal_base_height, 1.0, 0.0, 0.0, 0.0, 1.0])
        # One group (a tick reads and writes it once): [released pose (7), its validity
        # (1), the queue (9 n), its count, (unused), the dropout's captures left].
        self._size = 8 + 9 * self._n + 3
        self._s = self.DeclareDiscreteState(np.concatenate([rest, np.zeros(self._size - 8)]))
        # At the plant's own step times (others would make the simulator stop between
        # the plant's steps).
        self.DeclarePeriodicDiscreteUpdateEvent(self._step, 0.0, self._Tick)
        self._cycle, self._phases = self._due_phases()
        self._constants = mocap_constants(cfg)
        # the standard normals of the captures of a tick (at most 2 + step / period)
        self._normals = np.zeros((int(step / cfg.period) + 2, 7))
        self._no_pose = np.zeros(7)  # (the pose of a tick without a capture: unused)
        # Load (the first time: compile) the tick's kernel while the diagram is built.
        mocap_tick_kernel(np.zeros(self._size), 0.0, 0, self._step, self._T, self._lat,
                          self._n, np.zeros(7), 0, self._normals, *self._constants)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        # The whole state: Sensors splits the released pose and validity off (C++).
        self.DeclareStateOutputPort("sample", self._s)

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

    def _release_step(self, k: int) -> int:
        """The plant step releasing capture k: the last at or before ``k period +
        latency``, and not before its capture's."""
        release = math.floor((k * self._T + self._lat) / self._step + 1e-9)
        return max(release, self._capture_step(k))

    def _due_phases(self):
        """(cycle, phases): the steps with a capture or a release are the steps ``n``
        with ``n % cycle`` in ``phases`` when ``period / step`` is a fraction p/q of a
        small q (120 Hz at 1 ms: 25/3); (0, None) otherwise (every tick computes)."""
        ratio = Fraction(self._T / self._step).limit_denominator(64)
        if abs(float(ratio) * self._step - self._T) > 1e-12 * self._T \
                or ratio.denominator > 16:
            return 0, None
        cycle = ratio.numerator  # steps; q captures each
        per_cycle = ratio.denominator
        lag = math.floor((self._lat + 2 * self._step) / self._T) + 1
        phases = {self._capture_step(j) % cycle for j in range(per_cycle)}
        phases |= {self._release_step(j) % cycle for j in range(lag, lag + per_cycle)}
        return cycle, frozenset(phases)

    def _Tick(self, context, discrete_state):
        t = context.get_time()
        n_t = round(t / self._step)
        if self._cycle and n_t % self._cycle not in self._phases:
            return _DID_NOTHING  # most ticks: nothing due (no state change)
        # The captures of this step: of k0, k0 + 1, ... while k T <= t.
        T = self._T
        k0 = max(0, math.ceil(n_t * self._step / T - 1e-9) - 1)
        normals, now = self._normals, None
        k = k0
        while k * T <= t + 1e-9:
            if self._capture_step(k) == n_t:
                normals[k - k0] = standard_normals(self._seed, STREAM_MOCAP, k, 7)
                now = self._true_pose(context)
            k += 1
        mocap_tick_kernel(discrete_state.get_mutable_vector(self._s).get_mutable_value(), t,
                          n_t, self._step, T, self._lat, self._n,
                          self._no_pose if now is None else now, k0, normals,
                          *self._constants)
        return None


def _bus_parts(layout, outputs) -> list[tuple[str, int]]:
    """The (name, size) parts of the onboard sensors' bus the ``outputs`` need:
    ``accel``, ``gyro`` (3 each), ``state`` (the plant state), ``torque`` (the joints)."""
    parts = []
    if "accel" in outputs or "gyro" in outputs:
        parts += [("accel", 3), ("gyro", 3)]
    if "joint_q" in outputs or "joint_v" in outputs:
        L = layout
        if not (L.quat.stop == L.p.start and L.p.stop == L.q.start
                and L.q.stop == L.w.start and L.w.stop == L.v.start
                and L.v.stop == L.qd.start and L.qd.stop == L.size):
            raise ValueError("Sensors: the state layout is not [quat, p, q, w, v, qd]")
        parts.append(("state", layout.size))
    if "joint_tau" in outputs:
        parts.append(("torque", layout.q.stop - layout.q.start))
    return parts


def _noise_terms(cfg: SensorsConfig, layout, at: dict):
    """The constant biases, bias walk and white noise of the bus whose parts start at
    ``at``: three lists of (start, values or rows_of(block))."""
    n_joints = layout.q.stop - layout.q.start
    bias, walk, white = [], [], []
    if "accel" in at:
        bias.append((at["accel"], imu_scales(cfg.imu)[1]))
        walk.append((at["accel"], lambda k: imu_noise_rows(cfg.imu, cfg.seed, k)[0]))
        white.append((at["accel"], lambda k: imu_noise_rows(cfg.imu, cfg.seed, k)[1]))
    enc = cfg.encoders
    if "state" in at:
        for block, which in ((layout.q, 0), (layout.qd, 1)):
            white.append((at["state"] + block.start, lambda k, w=which:
                          encoder_noise_rows(enc, cfg.seed, k, n_joints)[w]))
    if "torque" in at:
        bias.append((at["torque"], np.full(n_joints, float(cfg.torque.bias))))
        white.append((at["torque"], lambda k: torque_noise_rows(
            cfg.torque, cfg.seed, k, n_joints)))
    return bias, walk, white


def _AddNoise(b: DiagramBuilder, signal, cfg: SensorsConfig, size: int, bias, walk, white):
    """((true + constant bias) + bias walk) + white noise on the bus ``signal``, the order of
    :mod:`drake_qmpc.core.sensor_noise`' ``*_sample`` functions (a term a sensor lacks is 0
    there), in C++ adders. Returns the noisy signal's port."""
    constant = np.zeros(size)
    for i, value in bias:
        constant[i:i + len(value)] = value
    noisy = b.AddNamedSystem("sensors_noisy", Adder(4, size))
    b.Connect(signal, noisy.get_input_port(0))
    b.Connect(b.AddNamedSystem("sensors_bias", ConstantVectorSource(
        constant)).get_output_port(), noisy.get_input_port(1))
    source = b.AddNamedSystem("sensor_noise", SensorNoiseSource(
        cfg.imu.period, [("walk", size, bus_rows(size, walk)),
                         ("white", size, bus_rows(size, white))]))
    split = b.AddNamedSystem("sensor_noise_split", Demultiplexer([size, size]))
    b.Connect(source.get_output_port(), split.get_input_port())
    b.Connect(split.get_output_port(0), noisy.get_input_port(2))
    b.Connect(split.get_output_port(1), noisy.get_input_port(3))
    return noisy.get_output_port()


def _ExportBus(b: DiagramBuilder, signal, bus_parts, layout, outputs) -> None:
    """Export the segments of the bus ``signal`` named in ``outputs`` (of the state part
    its joint angles and rates, ``joint_q`` and ``joint_v``)."""
    n_joints = layout.q.stop - layout.q.start
    segments = []  # (output name or None, size)
    for name, start, n in bus_parts:
        if name == "state":
            segments += [(None, layout.q.start), ("joint_q", n_joints),
                         (None, layout.qd.start - layout.q.stop),
                         ("joint_v", n_joints)]
        else:
            segments.append(({"torque": "joint_tau"}.get(name, name), n))
    out = b.AddNamedSystem("sensors_split", Demultiplexer([n for _, n in segments]))
    b.Connect(signal, out.get_input_port())
    for i, (name, _) in enumerate(segments):
        if name in outputs:
            b.ExportOutput(out.get_output_port(i), name)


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
        self._delay = None
        self._mocap = None
        self._bus_parts = []  # (name, start, size) of the bus's parts
        self._R_BS = cfg.imu.pose_in_base(model)[0]
        self._g = np.asarray(plant.gravity_field().gravity_vector(), dtype=float)
        self._base = plant.GetBodyByName(model.base_body)
        self._plant = plant
        parts = _bus_parts(model.state_layout, outputs)
        plant_state = None
        if parts:
            plant_state = self._AddOnboard(b, model, cfg, parts, outputs,
                                           n_delay=delay_steps(latency.sensing, step),
                                           step=step)
        if "mocap_pose" in outputs or "mocap_valid" in outputs:
            self._AddMocap(b, model, cfg, step, plant_state, outputs)
        b.BuildInto(self)
        self.set_name("sensors")

    def _AddOnboard(self, b: DiagramBuilder, model: QuadrupedModel, cfg: SensorsConfig,
                    parts, outputs, *, n_delay: int, step: float):
        """The onboard sensors as one bus of true signals [accel, gyro | state | torques]
        (the ``parts`` the outputs need; see the module's docstring). Returns the exported
        ``plant_state`` input (None if no part reads it)."""
        layout = model.state_layout
        starts = np.cumsum([0] + [n for _, n in parts]).tolist()
        at = {name: starts[i] for i, (name, _) in enumerate(parts)}
        self._bus_parts, size = [(name, at[name], n) for name, n in parts], starts[-1]
        true = b.AddNamedSystem("sensors_true", Multiplexer([n for _, n in parts]))
        ports = dict(zip([name for name, _ in parts],
                         (true.get_input_port(i) for i in range(len(parts)))))
        plant_state = None
        if "accel" in at:
            self._AddImu(b, model, cfg, ports)
        if "state" in at:
            plant_state = b.ExportInput(ports["state"], "plant_state")
        if "torque" in at:
            b.ExportInput(ports["torque"], "applied_torques")
        signal = true.get_output_port()
        if n_delay:  # the true signals, latency.sensing ago
            self._delay = b.AddNamedSystem("sensing_delay",
                                           DiscreteTimeDelay(step, n_delay, size))
            b.Connect(signal, self._delay.get_input_port())
            signal = self._delay.get_output_port()
        signal = _AddNoise(b, signal, cfg, size, *_noise_terms(cfg, layout, at))
        if "state" in at and cfg.encoders.counts_per_rev > 0:
            counts_in, counted = quantizer(b, size, cfg.encoders.counts_per_rev,
                                           at["state"] + layout.q.start,
                                           layout.q.stop - layout.q.start)
            b.Connect(signal, counts_in)
            signal = counted
        _ExportBus(b, signal, self._bus_parts, layout, outputs)
        return plant_state

    def _AddImu(self, b: DiagramBuilder, model: QuadrupedModel, cfg: SensorsConfig, ports):
        """Drake's accelerometer and gyroscope at the IMU's pose on the base, into the
        bus's ``accel`` and ``gyro`` ports."""
        R_BS, p_BS = cfg.imu.pose_in_base(model)
        X_BS = RigidTransform(RotationMatrix(R_BS), p_BS)
        acc = b.AddNamedSystem("accelerometer", Accelerometer(self._base, X_BS, self._g))
        gyr = b.AddNamedSystem("gyroscope", Gyroscope(self._base, X_BS))
        poses = b.ExportInput(acc.get_body_poses_input_port(), "body_poses")
        velocities = b.ExportInput(acc.get_body_velocities_input_port(),
                                   "body_spatial_velocities")
        b.ExportInput(acc.get_body_accelerations_input_port(), "body_spatial_accelerations")
        b.ConnectInput(poses, gyr.get_body_poses_input_port())
        b.ConnectInput(velocities, gyr.get_body_velocities_input_port())
        b.Connect(acc.get_measurement_output_port(), ports["accel"])
        b.Connect(gyr.get_measurement_output_port(), ports["gyro"])

    def _AddMocap(self, b: DiagramBuilder, model: QuadrupedModel, cfg: SensorsConfig,
                  step: float, plant_state, outputs) -> None:
        """The motion capture, on the undelayed ``plant_state`` (it has its own latency)."""
        mocap = b.AddNamedSystem("mocap", MotionCapture(model, cfg.mocap, cfg.seed, step))
        self._mocap = mocap
        if plant_state is None:
            b.ExportInput(mocap.GetInputPort("plant_state"), "plant_state")
        else:
            b.ConnectInput(plant_state, mocap.GetInputPort("plant_state"))
        split = b.AddNamedSystem("mocap_split", Demultiplexer(
            [7, 1, mocap.GetOutputPort("sample").size() - 8]))
        b.Connect(mocap.GetOutputPort("sample"), split.get_input_port())
        for i, name in enumerate(("mocap_pose", "mocap_valid")):
            if name in outputs:
                b.ExportOutput(split.get_output_port(i), name)

    def Prime(self, root_context, diagram=None) -> None:
        """Fill the sensing delay line with the initial signals (a robot at rest: the
        accelerometer reads the gravity's specific force ``-R_WB^T g``, the gyroscope 0)
        and the motion capture with the initial pose."""
        if self._mocap is not None:
            self._mocap.Prime(self._mocap.GetMyMutableContextFromRoot(root_context))
        if self._delay is None:
            return
        own = self.GetMyContextFromRoot(root_context)
        value = np.zeros(self._delay.get_input_port().size())
        for name, start, n in self._bus_parts:
            if name == "accel":  # the IMU's frame, at rest
                plant_context = self._plant.GetMyContextFromRoot(root_context)
                R_WB = self._plant.EvalBodyPoseInWorld(
                    plant_context, self._base).rotation().matrix()
                value[start:start + n] = -(R_WB @ self._R_BS).T @ self._g
            elif name != "gyro":
                port = {"state": "plant_state", "torque": "applied_torques"}[name]
                value[start:start + n] = self.GetInputPort(port).Eval(own)
        ctx = self._delay.GetMyMutableContextFromRoot(root_context)
        # (a DiscreteTimeDelay of n steps holds n + 1 samples)
        ctx.SetDiscreteState(np.tile(value, ctx.get_discrete_state_vector().size()
                                     // value.size))


def sensor_inputs_of(system) -> list[str]:
    """The names of ``system``'s input ports that are sensor outputs."""
    return [system.get_input_port(i).get_name() for i in range(system.num_input_ports())
            if system.get_input_port(i).get_name() in SENSOR_PORTS]
