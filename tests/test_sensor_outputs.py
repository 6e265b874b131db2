"""The Sensors diagram's outputs are the noise models' samples of the true signals (so the
recorded samples of tests/core/test_sensors.py pin them), and its sensing delay lines
start primed."""

import math

import numpy as np
import pytest

from drake_qmpc.core.sensors import encoder_sample, imu_sample, torque_sample
from drake_qmpc.diagram import MakeQuadrupedDiagram, SetInitialState
from drake_qmpc.scenario import Scenario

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
    delayed = {kind: s.GetSubsystemByName(f"sensing_delay_{kind}").get_output_port().Eval(
        s.GetSubsystemByName(f"sensing_delay_{kind}").GetMyContextFromRoot(context))
        for kind in ("accel", "gyro", "state", "torque")}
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
