"""The joint torques' leg gravity compensation (drake_qmpc.core.torques.leg_gravity_torques,
from the model's LegInertia) against Drake: for every robot of models/, at random joint
configurations and base attitudes, it equals minus the leg entries of the plant's
CalcGravityGeneralizedForces (the real robots are skipped without the robots extra)."""

import dataclasses

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.model import LegInertia
from drake_qmpc.core.torques import TorqueGains, joint_torques, leg_gravity_torques
from drake_qmpc.robots.loading import AddQuadruped
from tests.robots.test_loading import ROBOTS, _param


@pytest.fixture(scope="module", params=[_param(r) for r in ROBOTS])
def built(request):
    return request.param, AddQuadruped(DiagramBuilder(), request.param)


def _random_states(model, n, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(model.q_lower), np.array(model.q_upper)
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    for _ in range(n):
        quat = rng.normal(size=4)
        yield quat / np.linalg.norm(quat), rng.uniform(lo, hi)


def _drake_compensation(plant, context, model, quat, q):
    """Minus the leg joints' entries of the plant's gravity generalized forces, and R_WB."""
    base = plant.GetBodyByName(model.base_body)
    R = RotationMatrix(Quaternion(quat))
    plant.SetFreeBodyPose(context, base, RigidTransform(R, [0.3, -0.2, 0.5]))
    for name, angle in zip(model.joint_names, q):
        plant.GetJointByName(name).set_angle(context, float(angle))
    tau_g = plant.CalcGravityGeneralizedForces(context)
    return -tau_g[model.v_indices], R.matrix()


def test_leg_inertia_holds_the_legs_mass(built):
    name, (plant, _, instance, model) = built
    inertia = model.leg_inertia
    assert isinstance(inertia, LegInertia)
    np.testing.assert_array_equal(inertia.gravity_W, plant.gravity_field().gravity_vector())
    base = plant.GetBodyByName(model.base_body)
    welded = {b.index() for b in plant.GetBodiesWeldedTo(base)}
    leg_mass = sum(plant.get_body(i).default_mass() for i in plant.GetBodyIndices(instance)
                   if i not in welded)
    assert sum(inertia.leg_masses) == pytest.approx(leg_mass, rel=1e-12)
    assert all(m > 0 for m in np.array(inertia.masses).ravel())
    # The four legs are alike (mirror images) on these robots.
    assert np.ptp(inertia.leg_masses) < 1e-9


def test_compensation_is_minus_drakes_gravity_forces(built):
    name, (plant, _, _, model) = built
    context = plant.CreateDefaultContext()
    worst, scale = 0.0, 0.0
    for quat, q in _random_states(model, 20):
        expected, R = _drake_compensation(plant, context, model, quat, q)
        g_B = R.T @ np.array(model.leg_inertia.gravity_W)
        got = np.array(leg_gravity_torques(q, g_B, model.leg_inertia, model.geometry))
        worst = max(worst, float(np.max(np.abs(got - expected))))
        scale = max(scale, float(np.max(np.abs(expected))))
    assert scale > 1e-3  # the legs have weight: the comparison means something
    assert worst < 1e-9, f"{name}: off by {worst:.3g} N m (torques up to {scale:.3g})"


def test_joint_torques_add_it_to_stance_and_swing_legs(built):
    """With zero PD and impedance gains and zero MPC forces, the joint torques are the
    compensation (at the estimated attitude) when it is on, and zero when off."""
    name, (plant, _, _, model) = built
    context = plant.CreateDefaultContext()
    layout = model.state_layout
    zero = [0.0, 0.0, 0.0]
    gains = TorqueGains(kp_stance=zero, kd_stance=zero, kp_swing=zero, kd_swing=zero,
                        kp_cartesian=zero, kd_cartesian=zero, gravity_compensation=True)
    gains.validate()
    leg_ref = np.zeros(LEG_REFERENCE.size)
    leg_ref[LEG_REFERENCE.stance.start:LEG_REFERENCE.stance.start + 2] = 1.0  # FL, FR
    for quat, q in _random_states(model, 3, seed=1):
        expected, _ = _drake_compensation(plant, context, model, quat, q)
        x = np.zeros(layout.size)
        x[layout.quat], x[layout.q] = quat, q
        x[layout.qd] = np.linspace(-1, 1, 12)
        tau = joint_torques(x, leg_ref, np.zeros(12), gains, model.geometry, layout,
                            model.leg_inertia)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-9)
        off = joint_torques(x, leg_ref, np.zeros(12),
                            dataclasses.replace(gains, gravity_compensation=False),
                            model.geometry, layout, model.leg_inertia)
        np.testing.assert_array_equal(off, 0.0)


def test_compensation_needs_the_inertia(table1_model):
    gains = TorqueGains(gravity_compensation=True)
    x = np.zeros(table1_model.state_layout.size)
    x[table1_model.state_layout.quat] = [1, 0, 0, 0]
    with pytest.raises(ValueError, match="leg_inertia"):
        joint_torques(x, np.zeros(LEG_REFERENCE.size), np.zeros(12), gains,
                      table1_model.geometry, table1_model.state_layout)
    with pytest.raises(ValueError, match="gravity_compensation"):
        TorqueGains(gravity_compensation="yes").validate()
