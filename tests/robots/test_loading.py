"""Every robot of models/ loads, and its QuadrupedModel is consistent with its plant; each
stands 1 s under both controllers. The real robots need the robots extra
(example-robot-data): without it their tests are skipped with that reason."""


import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.leg_kinematics import LEG_NAMES, foot_positions
from drake_qmpc.robots.loading import AddQuadruped, CalcFootPositionsInWorld, SetStandingState
from drake_qmpc.robots.spec import list_robots, load_robot_spec
from tests.conftest import requires_robots_extra

ROBOTS = sorted(list_robots())
REAL = [r for r in ROBOTS if load_robot_spec(r).is_example_robot_data]


def _param(robot: str):
    marks = [requires_robots_extra] if robot in REAL else []
    return pytest.param(robot, marks=marks, id=robot)


@pytest.fixture(scope="module", params=[_param(r) for r in ROBOTS])
def built(request):
    builder = DiagramBuilder()
    added = AddQuadruped(builder, request.param)
    return request.param, added


def test_the_real_robots_are_there():
    assert {"table1", "go1", "a1", "go2", "solo12", "anymal_c"} <= set(ROBOTS)


def test_indices_name_the_robots_joints(built):
    name, (plant, _, instance, model) = built
    assert model.name == name and model.leg_names == LEG_NAMES
    spec = load_robot_spec(name)
    for leg in model.legs:
        assert leg.joints == tuple(spec.legs[leg.name].joints)
        for k, joint_name in enumerate(leg.joints):
            joint = plant.GetJointByName(joint_name, instance)
            assert leg.q_index[k] == joint.position_start()
            assert leg.v_index[k] == joint.velocity_start()
            actuator = next(plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()
                            if plant.get_joint_actuator(i).joint().index() == joint.index())
            assert leg.u_index[k] == actuator.input_start()
    # The permutations: every plant entry lands once, and joints land by name.
    P, B = model.plant_to_state(), model.torques_to_actuation()
    assert P.shape == (37, plant.num_multibody_states()) and B.shape == (12, 12)
    np.testing.assert_array_equal(P.sum(axis=1), 1.0)
    np.testing.assert_array_equal(B.sum(axis=0), 1.0)
    context = plant.CreateDefaultContext()
    q = np.linspace(-0.3, 0.3, 12)
    for joint_name, angle in zip(model.joint_names, q):
        plant.GetJointByName(joint_name).set_angle(context, angle)
    x = P @ plant.GetPositionsAndVelocities(context)
    np.testing.assert_array_equal(x[model.state_layout.q], q)
    canonical = np.array_equal(model.q_indices, 7 + np.arange(12)) and \
        np.array_equal(model.u_indices, np.arange(12))
    assert model.plant_order_is_canonical == canonical
    if name in ("go1", "a1"):  # their URDFs order the legs FR, FL, RR, RL
        assert not canonical and model.legs[0].q_index == (10, 11, 12)


def test_mass_inertia_and_limits(built):
    name, (plant, _, instance, model) = built
    context = plant.CreateDefaultContext()
    assert model.mass == pytest.approx(plant.CalcTotalMass(context, [instance]))
    expected_mass = {"table1": 13.16, "go1": 13.1, "a1": 13.74, "go2": 16.1, "solo12": 2.5,
                     "anymal_c": 52.1}
    if name in expected_mass:
        assert model.mass == pytest.approx(expected_mass[name], rel=0.01)
    for inertia in (model.composite_inertia, model.base_inertia):
        I = np.array(inertia)
        np.testing.assert_allclose(I, I.T, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(I) > 0)
    # The composite inertia holds the legs: larger than the base's about every axis.
    assert np.all(np.diag(model.composite_inertia) > np.diag(model.base_inertia))
    assert np.all(np.array(model.q_lower) < np.array(model.q_upper))
    assert np.all(np.array(model.effort_limits) > 0) and np.all(np.isfinite(model.effort_limits))
    assert np.all(np.array(model.velocity_limits) > 0)
    q0 = np.array(model.q_nominal)
    assert np.all((np.array(model.q_lower) <= q0) & (q0 <= np.array(model.q_upper)))


def test_nominal_stance_stands_on_the_ground(built):
    """FK of the nominal stance at the nominal height puts every foot sphere on z = 0, and the
    robot's defaults ask the references for that height."""
    name, (plant, _, _, model) = built
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, model)
    p_WF = CalcFootPositionsInWorld(plant, context, model)
    np.testing.assert_allclose(p_WF[:, 2] - model.foot_radius, 0.0, atol=1e-3)
    # The model's kinematics agrees with the plant's.
    p_B = np.array(foot_positions(np.array(model.q_nominal), model.geometry))
    np.testing.assert_allclose(p_B + [0, 0, model.nominal_base_height], p_WF, atol=1e-9)
    # Feet under the body, left legs left.
    assert np.all(p_WF[[0, 1], 0] > p_WF[[2, 3], 0]) and np.all(p_WF[[0, 2], 1] > p_WF[[1, 3], 1])
    refs = load_robot_spec(name).defaults["references"]["all"]
    assert refs["base_height"] == pytest.approx(model.nominal_base_height, abs=1e-3)
    # Standing, only the feet touch the ground: the base box is clear of it.
    assert model.nominal_base_height > 0


@pytest.mark.parametrize("controller", ["proposed", "convex"])
def test_stands_one_second(built, controller):
    from drake_qmpc.diagram import MakeQuadrupedDiagram
    from drake_qmpc.scenario import load_scenario
    from drake_qmpc.simulate import SimulateQuadruped

    name, _ = built
    scenario = load_scenario("stand", robot=name).with_controller(controller)
    qd = MakeQuadrupedDiagram(scenario)
    result = SimulateQuadruped(qd, duration=1.0)
    assert not result.fell and result.mpc_fallbacks == 0
    L = qd.model.state_layout
    z = result.logs["plant_state"]["x"][:, L.p][:, 2]
    assert np.max(np.abs(z - qd.model.nominal_base_height)) < 0.03
    # The logged true state is canonical: the joints stay near the nominal stance (the
    # heavy-legged robots stand up to 2 cm high: the torques do not compensate the legs'
    # own weight, see docs/robots.md).
    q = result.logs["plant_state"]["x"][-1, L.q]
    np.testing.assert_allclose(q, qd.model.q_nominal, atol=0.2)


def test_the_imu_sits_at_the_urdfs_imu_link(built):
    # A robot YAML's imu_frame: the model carries that frame's pose in the base frame,
    # read from the plant (here against the frame's own pose in world, standing).
    robot, (plant, _, _, model) = built
    spec = load_robot_spec(robot)
    R_BI = np.array(model.imu_rotation_B).reshape(3, 3)
    p_BI = np.array(model.imu_position_B)
    if not spec.imu_frame:
        np.testing.assert_array_equal(R_BI, np.eye(3))
        np.testing.assert_array_equal(p_BI, 0.0)
        return
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, model)
    X_WB = plant.GetBodyByName(model.base_body).body_frame().CalcPoseInWorld(context)
    X_WI = plant.GetFrameByName(spec.imu_frame).CalcPoseInWorld(context)
    np.testing.assert_allclose(X_WB.rotation().matrix() @ R_BI, X_WI.rotation().matrix(),
                               atol=1e-12)
    np.testing.assert_allclose(X_WB.translation() + X_WB.rotation().matrix() @ p_BI,
                               X_WI.translation(), atol=1e-12)
    if robot == "go1":  # go1.urdf: imu_joint, xyz="-0.01592 -0.06659 -0.00617"
        np.testing.assert_allclose(p_BI, [-0.01592, -0.06659, -0.00617], atol=1e-9)
