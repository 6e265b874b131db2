"""The paper's robot, models/table1.yaml and models/quadruped.urdf, as built by
drake_qmpc.robots: the parsed model, the state layout, contact geometry, and a short standing
simulation under explicit joint PD."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_qmpc.core import leg_kinematics as lk
from drake_qmpc.core.layout import JOINT_NAMES, STATE
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.environment import PlantConfig
from drake_qmpc.robots.loading import AddQuadruped, CalcFootPositionsInWorld, SetStandingState
from tests.table1 import AddTable1

LEG_MASS = 0.06 + 0.08 + 0.05  # hip + thigh + calf [kg]
TOTAL_MASS = 12.4 + 4 * LEG_MASS  # [kg]


@pytest.fixture(scope="module")
def built():
    builder = DiagramBuilder()
    plant, scene_graph, model_instance, model = AddTable1(builder)
    diagram = builder.Build()
    root_context = diagram.CreateDefaultContext()
    return plant, scene_graph, model_instance, diagram, root_context, model


def _model(built):
    return built[-1]


# --- The model -----------------------------------------------------------------------------


def test_actuators(built):
    plant = built[0]
    assert plant.num_actuators() == 12
    assert plant.num_actuated_dofs() == 12
    for name, joint_name in zip([f"{j}_motor" for j in JOINT_NAMES], JOINT_NAMES, strict=True):
        actuator = plant.GetJointActuatorByName(name)
        assert actuator.joint().name() == joint_name
        assert actuator.effort_limit() == 33.5
        assert actuator.default_rotor_inertia() == pytest.approx(6e-5)
        assert actuator.default_gear_ratio() == pytest.approx(9.0)
        assert actuator.default_reflected_inertia() == pytest.approx(81 * 6e-5)


def test_reflected_inertia_enters_mass_matrix(built):
    plant, *_ = built
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, _model(built))
    M = plant.CalcMassMatrix(context)
    v_idx = _model(built).v_indices
    # Even the lightest joint (the knee, 0.05 kg calf) sees the 4.86e-3 kg m^2 rotor.
    assert np.all(np.diag(M)[v_idx] > 81 * 6e-5)


def test_mass_and_base_inertia_match_table_I(built):
    plant, *_ = built
    context = plant.CreateDefaultContext()
    assert plant.CalcTotalMass(context) == pytest.approx(TOTAL_MASS, abs=1e-9)
    base = plant.GetBodyByName(_model(built).base_body)
    assert base.default_mass() == pytest.approx(12.4, abs=1e-12)
    np.testing.assert_allclose(base.default_com(), 0.0, atol=1e-15)
    I = base.default_rotational_inertia().CopyToFullMatrix3()
    np.testing.assert_allclose(I, np.diag([0.067, 0.272, 0.324]), atol=1e-12)
    for leg in lk.LEG_NAMES:
        masses = [
            plant.GetBodyByName(f"{leg}_{link}").default_mass() for link in ("hip", "thigh", "calf")
        ]
        np.testing.assert_allclose(masses, [0.06, 0.08, 0.05], atol=1e-12)
        for link in ("hip", "thigh", "calf"):
            spatial = plant.GetBodyByName(f"{leg}_{link}").default_spatial_inertia()
            assert spatial.IsPhysicallyValid()
            moments = np.linalg.eigvalsh(spatial.CalcRotationalInertia().CopyToFullMatrix3())
            assert np.all(moments > 0.0)


def test_joint_limits(built):
    plant, *_ = built
    limits = {"hip_abad": (-0.8, 0.8), "hip_pitch": (-1.5, 3.0), "knee": (-2.7, -0.5)}
    for name in JOINT_NAMES:
        joint = plant.GetJointByName(name)
        lo, hi = limits[name.split("_", 1)[1]]
        assert joint.position_lower_limits()[0] == lo
        assert joint.position_upper_limits()[0] == hi
        assert joint.velocity_upper_limits()[0] == pytest.approx(30.0)
        assert joint.velocity_lower_limits()[0] == pytest.approx(-30.0)


def test_joint_axes_and_offsets(built):
    plant, *_ = built
    for leg in lk.LEG_NAMES:
        sx = 1.0 if leg[0] == "F" else -1.0
        sy = 1.0 if leg[1] == "L" else -1.0
        abad = plant.GetJointByName(f"{leg}_hip_abad")
        np.testing.assert_allclose(abad.revolute_axis(), [1, 0, 0])
        np.testing.assert_allclose(
            abad.frame_on_parent().GetFixedPoseInBodyFrame().translation(),
            [sx * 0.19, sy * 0.07, 0.0],
        )
        pitch = plant.GetJointByName(f"{leg}_hip_pitch")
        np.testing.assert_allclose(pitch.revolute_axis(), [0, 1, 0])
        np.testing.assert_allclose(
            pitch.frame_on_parent().GetFixedPoseInBodyFrame().translation(), [0, sy * 0.08, 0]
        )
        knee = plant.GetJointByName(f"{leg}_knee")
        np.testing.assert_allclose(knee.revolute_axis(), [0, 1, 0])
        np.testing.assert_allclose(
            knee.frame_on_parent().GetFixedPoseInBodyFrame().translation(), [0, 0, -0.22]
        )


# --- State layout --------------------------------------------------------------------------


def test_state_layout_names(built):
    plant, *_ = built
    assert (plant.num_positions(), plant.num_velocities()) == (19, 18)
    strip = len("quadruped_")
    q_names = [n[strip:] for n in plant.GetPositionNames()]
    v_names = [n[strip:] for n in plant.GetVelocityNames()]
    assert q_names[:7] == ["base_qw", "base_qx", "base_qy", "base_qz", "base_x", "base_y", "base_z"]
    assert q_names[7:] == [f"{j}_q" for j in JOINT_NAMES]
    assert v_names[:6] == ["base_wx", "base_wy", "base_wz", "base_vx", "base_vy", "base_vz"]
    assert v_names[6:] == [f"{j}_w" for j in JOINT_NAMES]
    np.testing.assert_array_equal(_model(built).q_indices, np.arange(7, 19))
    np.testing.assert_array_equal(_model(built).v_indices, np.arange(6, 18))
    np.testing.assert_array_equal(_model(built).u_indices, np.arange(12))


def test_base_velocities_are_expressed_in_world(built):
    plant, *_ = built
    context = plant.CreateDefaultContext()
    base = plant.GetBodyByName(_model(built).base_body)
    R = RollPitchYaw(0.3, -0.4, 1.2)
    X_WB = RigidTransform(R, [0.1, -0.2, 0.5])
    plant.SetFreeBodyPose(context, base, X_WB)
    q = plant.GetPositions(context)
    np.testing.assert_allclose(q[STATE.quat], R.ToQuaternion().wxyz(), atol=1e-15)
    np.testing.assert_allclose(q[STATE.p], [0.1, -0.2, 0.5], atol=1e-15)

    v = np.zeros(18)
    v[slice(0, 3)] = [0.7, -0.2, 0.4]
    v[slice(3, 6)] = [1.0, 2.0, -0.5]
    plant.SetVelocities(context, v)
    V_WB = plant.EvalBodySpatialVelocityInWorld(context, base)
    np.testing.assert_allclose(V_WB.rotational(), [0.7, -0.2, 0.4], atol=1e-14)
    np.testing.assert_allclose(V_WB.translational(), [1.0, 2.0, -0.5], atol=1e-14)
    # Not the base frame: with this rotation the base-frame components differ.
    w_B = X_WB.rotation().inverse().multiply(np.array([0.7, -0.2, 0.4]))
    assert np.linalg.norm(w_B - [0.7, -0.2, 0.4]) > 0.1


def test_actuation_matrix_maps_inputs_to_joints_in_order(built):
    plant, *_ = built
    B = plant.MakeActuationMatrix()
    expected = np.zeros((18, 12))
    expected[_model(built).v_indices, np.arange(12)] = 1.0
    np.testing.assert_array_equal(B, expected)


# --- Standing state and contact geometry --------------------------------------------------


def test_set_standing_state_puts_feet_on_the_ground(built):
    plant, *_ = built
    context = plant.CreateDefaultContext()
    plant.SetVelocities(context, np.ones(18))
    SetStandingState(plant, context, _model(built))
    q = plant.GetPositions(context)
    np.testing.assert_allclose(q[:7], [1, 0, 0, 0, 0, 0, _model(built).nominal_base_height])
    np.testing.assert_allclose(q[STATE.q], np.array(_model(built).q_nominal))
    np.testing.assert_array_equal(plant.GetVelocities(context), 0.0)
    p_WF = CalcFootPositionsInWorld(plant, context, _model(built))
    np.testing.assert_allclose(p_WF[:, 2], _model(built).foot_radius, atol=1e-12)
    np.testing.assert_allclose(p_WF[:, :2], lk.nominal_foot_positions_base()[:, :2], atol=1e-12)

    q_legs = np.tile([0.1, 0.5, -1.0], 4)
    SetStandingState(plant, context, _model(built), base_height=0.4, q_legs=q_legs)
    assert plant.GetPositions(context)[6] == 0.4
    np.testing.assert_allclose(plant.GetPositions(context)[STATE.q], q_legs)
    with pytest.raises(ValueError, match="q_legs"):
        SetStandingState(plant, context, _model(built), q_legs=np.zeros(11))


def test_only_robot_ground_pairs_can_collide(built):
    _, scene_graph, *_ = built
    inspector = scene_graph.model_inspector()
    pairs = {
        tuple(sorted((inspector.GetName(a), inspector.GetName(b))))
        for a, b in inspector.GetCollisionCandidates()
    }
    robot_geoms = ["quadruped::base_collision"] + [
        f"quadruped::{leg}_foot_collision" for leg in lk.LEG_NAMES
    ]
    assert pairs == {tuple(sorted((g, "ground"))) for g in robot_geoms}


def test_contact_properties(built):
    _, scene_graph, *_ = built
    inspector = scene_graph.model_inspector()
    for gid in inspector.GetAllGeometryIds(Role.kProximity):
        props = inspector.GetProperties(gid, Role.kProximity)
        friction = props.GetProperty("material", "coulomb_friction")
        assert friction.static_friction() == 0.5 and friction.dynamic_friction() == 0.5
        assert props.GetProperty("material", "point_contact_stiffness") == pytest.approx(1e6)
        assert props.GetProperty("material", "relaxation_time") > 0.0


def test_body_touching_ground_is_reported(built):
    """The body box is what a fall detector sees: lowered to the ground it makes contact."""
    plant, scene_graph, _, _, root_context, _ = built
    context = root_context.Clone()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    folded = np.tile([0.0, 2.5, -2.0], 4)  # feet tucked above the box's bottom face
    SetStandingState(plant, plant_context, _model(built), base_height=0.049, q_legs=folded)
    query = scene_graph.get_query_output_port().Eval(scene_graph.GetMyContextFromRoot(context))
    names = {query.inspector().GetName(p.id_A) for p in query.ComputePointPairPenetration()}
    names |= {query.inspector().GetName(p.id_B) for p in query.ComputePointPairPenetration()}
    assert "quadruped::base_collision" in names
    assert not any("foot" in n for n in names)


def _PlantConfig(**multibody) -> PlantConfig:
    """The default PlantConfig with some fields of its MultibodyPlantConfig replaced."""
    config = PlantConfig()
    for name, value in multibody.items():
        setattr(config.multibody, name, value)
    return config


def test_bad_config_and_missing_models_raise(tmp_path):
    with pytest.raises(ValueError, match="multibody.discrete_contact_approximation"):
        _PlantConfig(discrete_contact_approximation="tamsi").validate()
    with pytest.raises(ValueError, match="multibody.time_step"):
        AddTable1(config=_PlantConfig(time_step=0.0))
    with pytest.raises(ConfigError, match="table1.yaml"):
        AddQuadruped(DiagramBuilder(), str(tmp_path / "table1.yaml"))


# --- Standing under explicit joint PD ------------------------------------------------------


class _JointPd(LeafSystem):
    """tau = Kp (q_nom - q) - Kd qdot + tau_ff, with tau_ff = -J^T f, f = m g / 4 per foot."""

    def __init__(self, plant, model, kp: float, kd: float, feed_forward: bool = True):
        super().__init__()
        self._q_idx = model.q_indices
        self._v_idx = plant.num_positions() + model.v_indices
        self._u_idx = model.u_indices
        self._q_nom = np.array(model.q_nominal)
        self._kp, self._kd = kp, kd
        weight = plant.CalcTotalMass(plant.CreateDefaultContext()) * 9.81
        f_foot = np.array([0.0, 0.0, weight / 4.0])  # ground on foot, base level
        J = np.array(lk.foot_positions_and_jacobians(self._q_nom)[1]).reshape(4, 3, 3)
        self._tau_ff = np.concatenate([-J[i].T @ f_foot for i in range(4)])
        if not feed_forward:
            self._tau_ff[:] = 0.0
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("actuation", 12, self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        x = self._state_port.Eval(context)
        tau = self._kp * (self._q_nom - x[self._q_idx]) - self._kd * x[self._v_idx]
        u = np.empty(12)
        u[self._u_idx] = tau + self._tau_ff
        output.SetFromVector(u)


def _MakePdSimulation(config: PlantConfig, *, feed_forward: bool, log_period: float):
    builder = DiagramBuilder()
    plant, _, _, model = AddTable1(builder, config)
    pd = builder.AddSystem(_JointPd(plant, model, kp=60.0, kd=2.0, feed_forward=feed_forward))
    builder.Connect(plant.get_state_output_port(), pd.get_input_port())
    builder.Connect(pd.get_output_port(), plant.get_actuation_input_port())
    logger = LogVectorOutput(plant.get_state_output_port(), builder, publish_period=log_period)
    simulator = Simulator(builder.Build())
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    return simulator, plant, plant_context, logger, model


@pytest.mark.parametrize("time_step", [0.001, 0.002])
def test_joint_pd_in_the_air_is_stable(time_step):
    """Explicit PD (Kp 60, Kd 2) on swinging legs: the 0.05 kg calf alone (~8e-4 kg m^2 about
    the knee) would make Kd dt / I > 2, unstable; the 4.86e-3 kg m^2 reflected rotor inertia
    makes it converge. Without drake:rotor_inertia this test fails (|qdot| ~ 25-60 rad/s)."""
    simulator, plant, plant_context, logger, model = _MakePdSimulation(
        _PlantConfig(time_step=time_step), feed_forward=False, log_period=time_step
    )
    q_nom = np.array(model.q_nominal)
    SetStandingState(plant, plant_context, model, base_height=2.0, q_legs=q_nom + 0.1)
    simulator.AdvanceTo(0.3)  # free fall, legs never touch the ground
    x = logger.FindLog(simulator.get_context()).data()
    late = x[:, -int(0.05 / time_step) :]
    assert np.all(np.isfinite(x))
    assert np.max(np.abs(late[19 + 6 :])) < 0.1  # joint rates [rad/s]
    assert np.max(np.abs(late[7:19] - q_nom[:, None])) < 1e-3  # joint angles [rad]


@pytest.mark.parametrize("approximation", ["lagged", "sap"])
def test_stands_for_one_second_under_joint_pd(approximation):
    simulator, plant, plant_context, logger, model = _MakePdSimulation(
        _PlantConfig(discrete_contact_approximation=approximation),
        feed_forward=True,
        log_period=0.005,
    )
    context = simulator.get_mutable_context()
    SetStandingState(plant, plant_context, model)
    p_WF0 = CalcFootPositionsInWorld(plant, plant_context, model)
    simulator.Initialize()

    simulator.AdvanceTo(1.0)

    x = logger.FindLog(context).data()
    assert np.all(np.isfinite(x))
    z = x[6]
    # The PD alone sags ~19 mm (Kp = 60 against ~5 N m of knee load); the feed-forward
    # removes that, leaving the contact compliance (~0.07 mm).
    assert np.max(np.abs(z - model.nominal_base_height)) < 0.02
    assert np.max(np.abs(x[4:6])) < 0.005  # no xy drift [m]
    rpy = RollPitchYaw(
        plant.EvalBodyPoseInWorld(plant_context, plant.GetBodyByName("base")).rotation()
    ).vector()
    assert np.max(np.abs(rpy)) < 0.01  # stays level [rad]
    p_WF = CalcFootPositionsInWorld(plant, plant_context, model)
    assert np.max(np.linalg.norm(p_WF[:, :2] - p_WF0[:, :2], axis=1)) < 0.005  # no slipping
    penetration = model.foot_radius - p_WF[:, 2]
    assert np.all(penetration > 0.0) and np.all(penetration < 0.5e-3)  # firm contact [m]
    v_end = plant.GetVelocities(plant_context)
    assert np.linalg.norm(v_end) < 0.05  # at rest
