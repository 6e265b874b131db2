"""The estimator contract (systems/estimators.py): every estimator declares its outputs in
their layouts, reads only inputs the diagram can wire, and its ``body_state`` is the
estimate's pose and twist."""

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from drake_qmpc.core.estimation import ESTIMATOR_KINDS, EstimatorConfig, contact_points_world
from drake_qmpc.core.layout import BODY_STATE, CONTACT_ESTIMATE, FOOT_POSITIONS
from drake_qmpc.core.so3 import rotation_to_quat_wxyz, rpy_to_rotation
from drake_qmpc.systems.estimators import EstimatorOutputs
from drake_qmpc.systems.kinematic_inertial import KinematicInertialEstimator
from drake_qmpc.systems.mocap_imu import MocapImuEstimator
from drake_qmpc.systems.sensors import SENSOR_PORTS
from drake_qmpc.systems.truth import TruthEstimator

OUTPUTS = ("estimated_state", "foot_positions", "body_state", "contact_estimate")


@pytest.fixture(scope="module")
def estimators(table1_model):
    return {
        "truth": TruthEstimator(table1_model),
        "mocap_imu": MocapImuEstimator(table1_model, EstimatorConfig(), gravity_z=-9.81,
                                       capture_period=1 / 120, latency=0.0),
        "kinematic_inertial": KinematicInertialEstimator(table1_model),
    }


def with_estimate(est, x):
    """A default context of ``est`` whose estimate (a discrete state group) is ``x``."""
    ctx = est.CreateDefaultContext()
    for i in range(ctx.num_discrete_state_groups()):
        if ctx.get_discrete_state(i).size() == x.size:
            trial = ctx.Clone()
            trial.SetDiscreteState(i, x)
            if np.array_equal(est.GetOutputPort("estimated_state").Eval(trial), x):
                return trial
    raise AssertionError("no discrete state group is the estimate")


@pytest.mark.parametrize("kind", ESTIMATOR_KINDS)
def test_every_estimator_declares_the_contracts_ports(estimators, table1_model, kind):
    est = estimators[kind]
    names = tuple(est.get_output_port(i).get_name() for i in range(est.num_output_ports()))
    assert names == OUTPUTS
    assert [est.GetOutputPort(n).size() for n in OUTPUTS] == [
        table1_model.state_layout.size, FOOT_POSITIONS.size, BODY_STATE.size,
        CONTACT_ESTIMATE.size]
    inputs = {est.get_input_port(i).get_name() for i in range(est.num_input_ports())}
    assert inputs and inputs <= {*SENSOR_PORTS, "plant_state", "leg_reference"}


@pytest.mark.parametrize("kind", ESTIMATOR_KINDS)
def test_the_default_estimate_is_the_identity_pose_and_its_feet(estimators, table1_model,
                                                                kind):
    est = estimators[kind]
    ctx = est.CreateDefaultContext()
    L = table1_model.state_layout
    x = np.array(est.GetOutputPort("estimated_state").Eval(ctx))
    expected = np.zeros(L.size)
    expected[L.quat.start] = 1.0
    np.testing.assert_array_equal(x, expected)
    np.testing.assert_array_equal(
        est.GetOutputPort("foot_positions").Eval(ctx),
        contact_points_world(expected, table1_model.geometry, L).reshape(-1))


@pytest.mark.parametrize("kind", ESTIMATOR_KINDS)
def test_body_state_is_the_estimates_pose_and_twist(estimators, table1_model, kind):
    est = estimators[kind]
    L = table1_model.state_layout
    rpy = np.array([0.1, -0.2, 0.7])
    x = np.zeros(L.size)
    x[L.quat] = rotation_to_quat_wxyz(rpy_to_rotation(rpy))
    x[L.p], x[L.w], x[L.v] = [0.3, -0.1, 0.29], [0.01, 0.02, 0.03], [0.4, 0.5, 0.6]
    body = est.GetOutputPort("body_state").Eval(with_estimate(est, x))
    B = BODY_STATE
    np.testing.assert_allclose(body[B.p], x[L.p], atol=1e-15)
    np.testing.assert_allclose(body[B.rpy], rpy, atol=1e-12)
    np.testing.assert_allclose(body[B.v], x[L.v], atol=1e-15)
    np.testing.assert_allclose(body[B.w], x[L.w], atol=1e-15)


def test_the_contact_estimate_is_given_once(table1_model):
    class Bare(EstimatorOutputs, LeafSystem):
        def __init__(self, **contact):
            super().__init__()
            estimate, feet = self.DeclareEstimateState(table1_model)
            self.DeclareEstimatorOutputs(table1_model.state_layout, estimate, feet, **contact)

    with pytest.raises(ValueError, match="one of contact_state and contact_calc"):
        Bare()
    with pytest.raises(ValueError, match="one of contact_state and contact_calc"):
        Bare(contact_state=0, contact_calc=lambda context, output: None)
    system = Bare(contact_calc=lambda context, output: output.SetFromVector(np.ones(4)),
                  contact_prerequisites={LeafSystem.nothing_ticket()})
    np.testing.assert_array_equal(
        system.GetOutputPort("contact_estimate").Eval(system.CreateDefaultContext()), 1.0)
