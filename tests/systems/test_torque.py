import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.torques import TorqueGains
from drake_qmpc.systems.torque import TorqueController
from tests.systems.conftest import standing_state
from tests.table1 import CALF_BODIES, P_CF_C

# The leg reference's blocks (drake_qmpc.core.layout.LEG_REFERENCE).
LEG_REFERENCE_SIZE = LEG_REFERENCE.size
Q_REF, QD_REF, STANCE = LEG_REFERENCE.q_ref, LEG_REFERENCE.qd_ref, LEG_REFERENCE.stance
P_FOOT_REF, V_FOOT_REF = LEG_REFERENCE.p_foot, LEG_REFERENCE.v_foot


def run_update(ctrl, x, leg_ref, forces, ctx=None):
    ctx = ctx or ctrl.CreateDefaultContext()
    ctrl.GetInputPort("estimated_state").FixValue(ctx, x)
    ctrl.GetInputPort("leg_reference").FixValue(ctx, leg_ref)
    ctrl.GetInputPort("contact_forces").FixValue(ctx, forces)
    ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
    return np.array(ctrl.GetOutputPort("joint_torques").Eval(ctx)), ctx


def test_stance_torque_is_pd_minus_jacobian_transpose_force(table1_model, plant_and_context):
    """Eqs. (6)-(8) against an independent computation with the plant's Jacobian."""
    plant, pctx = plant_and_context
    rng = np.random.default_rng(1)
    q = np.tile([0.05, 0.9, -1.7], 4) + rng.normal(scale=0.1, size=12)
    v = np.zeros(18)
    v[6:] = rng.normal(scale=0.5, size=12)
    x = standing_state(plant, pctx, rpy=(0.1, -0.15, 0.4), q=q, v=v)
    gains = TorqueGains(kp_stance=[20.0, 30.0, 40.0], kd_stance=[1.0, 1.5, 2.0])
    leg_ref = np.zeros(LEG_REFERENCE_SIZE)
    leg_ref[Q_REF] = q + rng.normal(scale=0.05, size=12)
    leg_ref[QD_REF] = rng.normal(scale=0.3, size=12)
    leg_ref[STANCE] = 1.0
    forces = np.tile([3.0, -2.0, 30.0], 4) + rng.normal(scale=2.0, size=12)
    tau, _ = run_update(TorqueController(table1_model, gains), x, leg_ref, forces)

    ctx = pctx.Clone()
    plant.SetPositionsAndVelocities(ctx, x)
    vidx = table1_model.v_indices
    expected = np.tile(gains.kp_stance, 4) * (leg_ref[Q_REF] - q) + \
        np.tile(gains.kd_stance, 4) * (leg_ref[QD_REF] - v[6:])
    J_all = np.zeros((12, 12))
    for i, body in enumerate(plant.GetBodyByName(n) for n in CALF_BODIES):
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, body.body_frame(), P_CF_C, plant.world_frame(),
            plant.world_frame())
        J_all[3 * i:3 * i + 3] = J[:, vidx]
    expected -= J_all.T @ forces
    np.testing.assert_allclose(tau, expected, atol=1e-9)
    # Each leg's force only acts on its own joints (the legs are independent chains).
    for i in range(4):
        others = [j for j in range(12) if j // 3 != i]
        assert np.allclose(J_all[3 * i:3 * i + 3, others], 0.0)


def test_swing_leg_ignores_force_and_torques_are_clipped(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx)
    leg_ref = np.zeros(LEG_REFERENCE_SIZE)
    leg_ref[Q_REF] = x[7:19]
    leg_ref[24:36] = np.tile([0.0, 0.0, -0.28], 4)  # not used by stance legs
    leg_ref[STANCE] = [1, 0, 1, 0]
    forces = np.zeros(12)
    forces[3:6] = [0, 0, 500.0]  # a force on a swing foot must be ignored
    gains = TorqueGains(kp_cartesian=[0, 0, 0], kd_cartesian=[0, 0, 0])
    tau, _ = run_update(TorqueController(table1_model, gains), x, leg_ref, forces)
    np.testing.assert_allclose(tau[3:6], 0.0, atol=1e-9)
    forces[:3] = [0, 0, 5000.0]  # huge stance force: clipped at the effort limit
    tau, _ = run_update(TorqueController(table1_model, gains), x, leg_ref, forces)
    assert np.max(np.abs(tau)) == pytest.approx(max(table1_model.effort_limits))


def test_nonfinite_input_holds_last_good_command(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx)
    ctrl = TorqueController(table1_model)
    leg_ref = np.zeros(LEG_REFERENCE_SIZE)
    leg_ref[Q_REF] = x[7:19]
    leg_ref[STANCE] = 1.0
    forces = np.tile([0, 0, 32.0], 4)
    good, ctx = run_update(ctrl, x, leg_ref, forces)
    bad_forces = forces.copy()
    bad_forces[2] = np.nan
    held, ctx = run_update(ctrl, x, leg_ref, bad_forces, ctx)
    np.testing.assert_array_equal(held, good)
    info = ctrl.GetOutputPort("torque_info").Eval(ctx)
    assert info[0] == 1 and info[1] == 1
    # Before any good command: joint damping, finite.
    x_bad = x.copy()
    x_bad[0] = np.inf
    x_bad[25:37] = 1.0
    tau, _ = run_update(TorqueController(table1_model), x_bad, leg_ref, forces)
    np.testing.assert_allclose(tau, -TorqueGains().safe_damping * np.ones(12))


def test_swing_torque_is_pd_plus_foot_impedance(table1_model, plant_and_context):
    """Swing legs: joint PD plus J_B^T (K_p (p_ref - p_BF) + K_d (v_ref - v_BF)), against
    the plant's foot positions and base-frame Jacobians."""
    plant, pctx = plant_and_context
    rng = np.random.default_rng(2)
    q = np.tile([0.05, 0.9, -1.7], 4) + rng.normal(scale=0.1, size=12)
    v = np.zeros(18)
    v[6:] = rng.normal(scale=0.5, size=12)
    x = standing_state(plant, pctx, rpy=(0.1, -0.15, 0.4), q=q, v=v)
    gains = TorqueGains(kp_swing=[5.0, 6.0, 7.0], kd_swing=[0.3, 0.4, 0.5],
                        kp_cartesian=[400.0, 500.0, 600.0], kd_cartesian=[8.0, 9.0, 10.0])
    leg_ref = np.zeros(LEG_REFERENCE_SIZE)
    leg_ref[Q_REF] = q + rng.normal(scale=0.05, size=12)
    leg_ref[QD_REF] = rng.normal(scale=0.3, size=12)
    leg_ref[24:36] = np.tile([0.0, 0.0, -0.28], 4) + rng.normal(scale=0.02, size=12)
    leg_ref[36:48] = rng.normal(scale=0.2, size=12)
    leg_ref[STANCE] = 0.0
    tau, _ = run_update(TorqueController(table1_model, gains), x, leg_ref, np.full(12, 100.0))

    ctx = pctx.Clone()
    plant.SetPositionsAndVelocities(ctx, x)
    base = plant.GetBodyByName("base").body_frame()
    vidx = table1_model.v_indices
    expected = np.tile(gains.kp_swing, 4) * (leg_ref[Q_REF] - q) + \
        np.tile(gains.kd_swing, 4) * (leg_ref[QD_REF] - v[6:])
    for i, body in enumerate(plant.GetBodyByName(n) for n in CALF_BODIES):
        legs = slice(3 * i, 3 * i + 3)
        p_BF = plant.CalcPointsPositions(ctx, body.body_frame(), P_CF_C, base)[:, 0]
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, body.body_frame(), P_CF_C, base, base)[:, vidx[legs]]
        f_imp = np.array(gains.kp_cartesian) * (leg_ref[24:36][legs] - p_BF) + \
            np.array(gains.kd_cartesian) * (leg_ref[36:48][legs] - J @ v[6:][legs])
        expected[legs] += J.T @ f_imp
    np.testing.assert_allclose(tau, np.clip(expected, -33.5, 33.5), atol=1e-9)
