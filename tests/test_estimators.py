"""The sensors in the diagram and a short closed-loop stand with each estimator
(estimator.kind), with latency; bad estimator, sensor and latency values exit 2."""

import numpy as np
import pytest

from drake_qmpc.cli import main
from drake_qmpc.core.estimation import ESTIMATOR_KINDS
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.run.metrics import estimation_from_logs
from drake_qmpc.scenario import Scenario
from drake_qmpc.simulate import PrepareSimulator, ReadResult, SetInitialState, SimulateQuadruped


def _stand(kind, **latency):
    sc = Scenario(duration=1.0)
    sc.estimator.kind = kind
    for name, value in latency.items():
        setattr(sc.latency, name, value)
    return sc


def test_imu_at_rest_reads_gravity_and_the_encoders_the_joints():
    qd = MakeQuadrupedDiagram(_stand("mocap_imu"))
    assert qd.sensors is not None
    context = qd.diagram.CreateDefaultContext()
    SetInitialState(qd, context)
    sensors = qd.sensors.GetMyContextFromRoot(context)
    imu = qd.scenario.sensors.imu
    accel = qd.sensors.GetOutputPort("accel").Eval(sensors)
    gyro = qd.sensors.GetOutputPort("gyro").Eval(sensors)
    sa = imu.accel_noise_density * np.sqrt(imu.rate_hz)
    sg = imu.gyro_noise_density * np.sqrt(imu.rate_hz)
    # the specific force R_WB^T (a_WB - g) (at t = 0 the torques are still zero, so not
    # +g: the plant's acceleration), plus the bias, within the noise
    plant_context = qd.plant.GetMyContextFromRoot(context)
    base = qd.plant.GetBodyByName(qd.model.base_body)
    R = qd.plant.EvalBodyPoseInWorld(plant_context, base).rotation().matrix()
    a = qd.plant.get_body_spatial_accelerations_output_port().Eval(plant_context)[
        base.index()].translational()
    f = R.T @ (a - qd.plant.gravity_field().gravity_vector())
    np.testing.assert_allclose(accel, f + imu.accel_bias, atol=5 * sa)
    np.testing.assert_allclose(gyro, imu.gyro_bias, atol=5 * sg)
    x = qd.plant.GetPositionsAndVelocities(qd.plant.GetMyContextFromRoot(context))
    q_true = (qd.model.plant_to_state() @ x)[qd.model.state_layout.q]
    q = qd.sensors.GetOutputPort("joint_q").Eval(sensors)
    assert np.max(np.abs(q - q_true)) < 1e-3
    pose = qd.sensors.GetOutputPort("mocap_pose").Eval(sensors)
    np.testing.assert_allclose(pose[:3], (qd.model.plant_to_state() @ x)[
        qd.model.state_layout.p], atol=1e-12)


@pytest.mark.parametrize("kind", ESTIMATOR_KINDS)
def test_short_closed_loop_stand_with_each_estimator(kind):
    qd = MakeQuadrupedDiagram(_stand(kind))
    res = SimulateQuadruped(qd)
    assert not res.fell and res.sim_time_s == pytest.approx(1.0)
    err = estimation_from_logs(res.logs)["errors"]
    assert set(err) == {"x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw"}
    if kind == "truth":  # the true state (logged one 2 ms tick late): ~no pose error
        assert err["x"]["max"] < 1e-4 and err["roll"]["max"] < 1e-3
    assert err["roll"]["max"] < 0.03 and err["pitch"]["max"] < 0.03
    for v in ("vx", "vy", "vz"):
        assert err[v]["mean"] < 0.05
    contact = res.logs["contact_estimate"]["x"]
    assert contact.shape[1] == 4 and np.all(contact[-10:] > 0.5)  # standing on four feet


def test_latency_delays_the_loop_and_the_stand_holds():
    sc = _stand("truth", sensing=0.003, actuation=0.002)
    qd = MakeQuadrupedDiagram(sc)
    names = {qd.diagram.GetSubsystemByName(n).get_name() for n in
             ("sensing_delay", "actuation_delay")}
    assert names == {"sensing_delay", "actuation_delay"}
    res = SimulateQuadruped(qd)
    assert not res.fell
    # the estimate lags the truth by 3 ms: a nonzero (small) error, unlike without latency
    err = estimation_from_logs(res.logs)["errors"]
    assert 1e-7 < err["z"]["max"] < 0.005


@pytest.mark.parametrize(("yaml", "expected"), [
    ("estimator:\n  kind: kalman\n", "estimator.kind must be one of truth, mocap_imu"),
    ("sensors:\n  imu:\n    gyro_noise_density: -0.1\n",
     "sensors.imu.gyro_noise_density must be >= 0"),
    ("latency:\n  actuation: -0.002\n", "latency.actuation must be >= 0"),
    ("estimator:\n  kinematic_inertial:\n    accel_noise: -1\n",
     "estimator.kinematic_inertial.accel_noise must be >= 0"),
    ("estimator:\n  kinematic_inertial:\n    contact_on: 2\n",
     "estimator.kinematic_inertial.contact_on must be in (0, 1)"),
    ("sensors:\n  mocap:\n    latency_s: -1\n", "sensors.mocap.latency_s must be >= 0"),
    ("sensors:\n  imu:\n    position: [0.1, 0.0]\n", "sensors.imu.position must have 3"),
])
def test_bad_estimator_sensor_latency_values_exit_2(tmp_path, capsys, yaml, expected):
    path = tmp_path / "bad.yaml"
    path.write_text("name: bad\n" + yaml)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-replay"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err


def test_unknown_estimator_option_exits_2(tmp_path, capsys):
    assert main(["run", "stand", "--estimator", "oracle", "--out", str(tmp_path / "o"),
                 "--no-replay"]) == 2
    err = capsys.readouterr().err.strip()
    assert "--estimator" in err and "oracle" in err and not (tmp_path / "o").exists()


@pytest.mark.parametrize("kind", ["mocap_imu", "kinematic_inertial"])
def test_an_imu_off_the_base_origin_and_turned(kind):
    # As on a real board: 6 cm forward, 2 cm left, 3 cm up, turned a quarter about z and
    # tilted. Its reading at rest is gravity's in its own frame; the estimators, told
    # where it is, stand the robot as well as with the IMU on the base axes.
    sc = _stand(kind)
    sc.sensors.imu.position = [0.06, 0.02, 0.03]
    sc.sensors.imu.rpy = [0.05, -0.1, float(np.pi / 2)]
    qd = MakeQuadrupedDiagram(sc)
    simulator = PrepareSimulator(qd)
    simulator.AdvanceTo(1.0)
    context = simulator.get_context()
    # Standing still: the reading is gravity's specific force in the IMU's frame.
    accel = qd.sensors.GetOutputPort("accel").Eval(qd.sensors.GetMyContextFromRoot(context))
    plant_context = qd.plant.GetMyContextFromRoot(context)
    R_WB = qd.plant.EvalBodyPoseInWorld(plant_context, qd.plant.GetBodyByName(
        qd.model.base_body)).rotation().matrix()
    R_WS = R_WB @ sc.sensors.imu.pose_in_base(qd.model)[0]
    # (within the noise and the settling stance's sway; a wrong frame is off by 1-9 m/s^2)
    np.testing.assert_allclose(accel, R_WS.T @ [0.0, 0.0, 9.81] + sc.sensors.imu.accel_bias,
                               atol=0.3)
    res = ReadResult(qd, context)
    assert not res.fell
    err = estimation_from_logs(res.logs)["errors"]
    assert err["roll"]["max"] < 0.03 and err["pitch"]["max"] < 0.03
    assert max(err[v]["mean"] for v in ("vx", "vy", "vz")) < 0.05
