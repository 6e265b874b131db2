"""The Sensors diagram's outputs are the noise models' samples of the true signals (so the
recorded samples of tests/core/test_sensor_noise.py pin them), and its sensing delay lines
start primed."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Integrator,
    MatrixGain,
)

from drake_qmpc.core.sensor_noise import encoder_sample, imu_sample, quantize, torque_sample
from drake_qmpc.core.sensors import MocapConfig
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import Scenario
from drake_qmpc.simulate import SetInitialState
from drake_qmpc.systems.sensors import MotionCapture, quantizer

PORTS = ("accel", "gyro", "joint_q", "joint_v", "joint_tau")


def _diagram(sensing=0.0):
    sc = Scenario(duration=1.0)
    sc.estimator.kind = "kinematic_inertial"
    sc.sensors.seed = 5
    sc.sensors.torque.bias = 0.03
    sc.latency.sensing = sensing
    qd = MakeQuadrupedDiagram(sc)
    context = qd.diagram.CreateDefaultContext()
    SetInitialState(qd, context)
    return qd, context


def _expected(qd, context, truth):
    """The noise models' sample of the true signals ``truth`` (accel, gyro, state, tau)."""
    cfg = qd.scenario.sensors
    k = math.floor(context.get_time() / cfg.imu.period + 1e-6)
    accel, gyro, x, tau = truth
    L = qd.model.state_layout
    a, g = imu_sample(accel, gyro, cfg.imu, cfg.seed, k)
    q, v = encoder_sample(x[L.q], x[L.qd], cfg.encoders, cfg.seed, k)
    return dict(zip(PORTS, (a, g, q, v, torque_sample(tau, cfg.torque, cfg.seed, k))))


def _outputs(qd, context):
    sensors = qd.sensors.GetMyContextFromRoot(context)
    return {name: qd.sensors.GetOutputPort(name).Eval(sensors) for name in PORTS}


def test_sensor_outputs_are_the_noise_models_samples_of_the_true_signals():
    qd, context = _diagram()
    s = qd.sensors
    sensors = s.GetMyContextFromRoot(context)
    seen = set()
    # samples in two blocks of the noise memo (256 samples), mid-sample times included
    for t in (0.0, 0.001, 0.002 * 255, 0.002 * 256, 0.002 * 256 + 0.0013, 2.0):
        context.SetTime(t)
        truth = [s.GetSubsystemByName(name).get_measurement_output_port().Eval(
            s.GetSubsystemByName(name).GetMyContextFromRoot(context))
            for name in ("accelerometer", "gyroscope")]
        truth += [s.GetInputPort(name).Eval(sensors)
                  for name in ("plant_state", "applied_torques")]
        expected = _expected(qd, context, truth)
        out = _outputs(qd, context)
        for name in PORTS:
            np.testing.assert_allclose(out[name], expected[name], rtol=0, atol=1e-12,
                                       err_msg=f"{name} at t = {t}")
        seen.add(out["accel"].tobytes())
    assert len(seen) == 4  # samples 0 (t = 0 and 0.001), 255, 256 (twice), 1000


def test_sensing_latency_starts_from_primed_delay_lines():
    qd, context = _diagram(sensing=0.003)
    s = qd.sensors
    # the robot at rest: the accelerometer's delay line holds -R_WB^T g, the others the
    # initial state and torques
    plant_context = qd.plant.GetMyContextFromRoot(context)
    base = qd.plant.GetBodyByName(qd.model.base_body)
    R = qd.plant.EvalBodyPoseInWorld(plant_context, base).rotation().matrix()
    g = qd.plant.gravity_field().gravity_vector()
    delay = s.GetSubsystemByName("sensing_delay")
    bus = delay.get_output_port().Eval(delay.GetMyContextFromRoot(context))
    L = qd.model.state_layout
    delayed = dict(zip(("accel", "gyro", "state", "torque"),
                       np.split(bus, np.cumsum([3, 3, L.size]))))
    np.testing.assert_allclose(delayed["accel"], -R.T @ g, atol=1e-12)
    np.testing.assert_array_equal(delayed["gyro"], np.zeros(3))
    x = qd.model.plant_to_state() @ qd.plant.GetPositionsAndVelocities(plant_context)
    np.testing.assert_allclose(delayed["state"], x, atol=1e-15)
    expected = _expected(qd, context, [delayed[k] for k in ("accel", "gyro", "state",
                                                             "torque")])
    out = _outputs(qd, context)
    for name in PORTS:
        np.testing.assert_allclose(out[name], expected[name], rtol=0, atol=1e-12)
    assert out["accel"][2] == pytest.approx(9.81, abs=0.3)


@pytest.mark.parametrize("rate, latency", [(120.0, 0.005), (120.0, 0.0), (117.0, 0.003),
                                           (100.0, 0.02)])
def test_motion_capture_captures_on_the_step_grid_and_releases_after_its_latency(
        rate, latency):
    # A base moving at 1 m/s along x (p_x = t); noise-free captures.
    sc = Scenario(duration=1.0)
    sc.estimator.kind = "mocap_imu"
    model = MakeQuadrupedDiagram(sc).model
    L = model.state_layout
    step, cfg = 0.001, MocapConfig(rate_hz=rate, latency_s=latency, position_noise=0.0,
                                   orientation_noise=0.0, dropout_probability=0.0)
    b = DiagramBuilder()
    # p_x(t) = t: an integrator of 1 in the state's x entry.
    one = b.AddSystem(ConstantVectorSource([1.0]))
    integ = b.AddSystem(Integrator(1))
    b.Connect(one.get_output_port(), integ.get_input_port())
    rest = np.zeros(L.size)
    rest[L.quat.start], rest[L.p.start + 2] = 1.0, 0.3
    base = b.AddSystem(ConstantVectorSource(rest))
    select = np.zeros((L.size, 1))
    select[L.p.start, 0] = 1.0
    gain = b.AddSystem(MatrixGain(select))
    b.Connect(integ.get_output_port(), gain.get_input_port())
    add = b.AddSystem(Adder(2, L.size))
    b.Connect(base.get_output_port(), add.get_input_port(0))
    b.Connect(gain.get_output_port(), add.get_input_port(1))
    mocap = b.AddSystem(MotionCapture(model, cfg, seed=0, step=step))
    b.Connect(add.get_output_port(), mocap.GetInputPort("plant_state"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    mocap.Prime(mocap.GetMyMutableContextFromRoot(ctx))
    sim.Initialize()
    T = 1.0 / rate
    for i in range(1, 60):
        t = 0.002 * i  # a 500 Hz reader
        sim.AdvanceTo(t)
        got = mocap.GetOutputPort("sample").Eval(mocap.GetMyContextFromRoot(ctx))[0:7]
        # The last capture released before t: capture k at the step at or after k T,
        # released at the step at or before k T + latency (not before its capture's:
        # a latency under one step releases at the capture's step).
        released = [k for k in range(40)
                    if max(math.floor((k * T + cfg.latency_s) / step + 1e-9),
                           math.ceil(k * T / step - 1e-9)) * step < t - 1e-12]
        want = math.ceil(released[-1] * T / step - 1e-9) * step if released else 0.0
        assert got[0] == pytest.approx(want, abs=1e-9), (t, got[0], want)
        assert got[3] == 1.0 and got[2] == pytest.approx(0.3)
    assert mocap.GetOutputPort("sample").Eval(mocap.GetMyContextFromRoot(ctx))[7] == 1.0


def test_encoder_count_in_cpp_is_the_noise_models_quantize_bit_for_bit_at_near_ties():
    # Angles whose count u / lsb falls within a few ulps of a half count: where a fused
    # multiply-add (one rounding instead of two) or another order would round the other way.
    counts, size, start, n = 65536, 20, 4, 12
    lsb = 2.0 * math.pi / counts
    b = DiagramBuilder()
    u_in, y_out = quantizer(b, size, counts, start, n)
    b.ExportInput(u_in, "u")
    b.ExportOutput(y_out, "y")
    diagram = b.Build()
    context = diagram.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for _ in range(300):
        half = (rng.integers(-40000, 40000, size) + 0.5) * lsb
        u = half + rng.integers(-3, 4, size) * np.spacing(half)
        diagram.get_input_port().FixValue(context, u)
        y = diagram.get_output_port().Eval(context)
        np.testing.assert_array_equal(y[start:start + n], quantize(u[start:start + n], counts))
        np.testing.assert_array_equal(y[:start], u[:start])  # the other entries pass
        np.testing.assert_array_equal(y[start + n:], u[start + n:])
