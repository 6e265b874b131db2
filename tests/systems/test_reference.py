import numpy as np

from drake_qmpc.core.experiments import stand, trot_straight
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.leg_kinematics import foot_positions
from drake_qmpc.systems.estimator import StateEstimator
from drake_qmpc.systems.reference import ReferenceGenerator
from tests.systems.conftest import standing_state
from tests.table1 import AddTable1

# The leg reference's blocks (drake_qmpc.core.layout.LEG_REFERENCE).
LEG_REFERENCE_SIZE = LEG_REFERENCE.size
Q_REF, QD_REF, STANCE = LEG_REFERENCE.q_ref, LEG_REFERENCE.qd_ref, LEG_REFERENCE.stance
P_FOOT_REF, V_FOOT_REF = LEG_REFERENCE.p_foot, LEG_REFERENCE.v_foot


def contexts(plant, pctx, system, x, t=0.0):
    est = StateEstimator(AddTable1().model)
    ectx = est.CreateDefaultContext()
    est.GetInputPort("plant_state").FixValue(ectx, x)
    ectx.SetDiscreteState(est.EvalUniquePeriodicDiscreteUpdate(ectx))
    feet = np.array(est.GetOutputPort("foot_positions").Eval(ectx))
    ctx = system.CreateDefaultContext()
    ctx.SetTime(t)
    system.GetInputPort("estimated_state").FixValue(ctx, x)
    system.GetInputPort("foot_positions").FixValue(ctx, feet)
    book = np.concatenate([system.motion.gait.in_stance(t).astype(float), feet])
    ctx.SetDiscreteState(0, book)
    return ctx, feet


def test_standing_command_and_leg_reference(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx)
    gen = ReferenceGenerator(table1_model, stand(duration=2.0), Gait(GaitConfig(name="stand")), horizon=10,
                             dt=0.05)
    ctx, feet = contexts(plant, pctx, gen, x)
    cmd = gen.GetOutputPort("mpc_command").Eval(ctx)
    assert cmd.schedule.shape == (4, 10) and cmd.schedule.all()
    np.testing.assert_allclose(cmd.feet, np.tile(feet.reshape(4, 3), (10, 1, 1)))
    np.testing.assert_allclose(cmd.reference.p, np.tile([0, 0, 0.3], (10, 1)))
    leg = gen.GetOutputPort("leg_reference").Eval(ctx)
    # Feet stay where they are: q_ref reproduces the current joint angles, no motion.
    np.testing.assert_allclose(leg[Q_REF], x[7:19], atol=1e-9)
    np.testing.assert_allclose(leg[QD_REF], 0.0, atol=1e-9)
    assert np.all(leg[STANCE] == 1)


def test_trot_command_reference_is_ahead_in_time(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx, p=(0.5, 0.0, 0.3))
    ref = trot_straight()
    gen = ReferenceGenerator(table1_model, ref, Gait(GaitConfig(name="trot")), horizon=5, dt=0.05)
    t = 2.6  # cruising forward
    ctx, _ = contexts(plant, pctx, gen, x, t=t)
    cmd = gen.GetOutputPort("mpc_command").Eval(ctx)
    expected = ref.eval_many(t + 0.05 * np.arange(1, 6))
    np.testing.assert_allclose(cmd.reference.p, expected.p_WC)
    np.testing.assert_allclose(cmd.reference.v, expected.v_WC)
    np.testing.assert_array_equal(cmd.schedule, gen.motion.gait.contact_schedule(t, 0.05, 5))
    # Exactly two feet in stance at every step of a trot.
    assert np.all(cmd.schedule.sum(axis=0) == 2)
    leg = gen.GetOutputPort("leg_reference").Eval(ctx)
    swing = leg[STANCE] == 0
    assert swing.sum() == 2
    # Swing feet are lifted above the ground in their reference (mid-swing or rising).
    p_B = leg[P_FOOT_REF].reshape(4, 3)
    stance_z = np.array(foot_positions(x[7:19]))[:, 2]
    assert np.all(p_B[swing, 2] >= stance_z[swing] - 1e-9)
    assert np.all(np.isfinite(leg))
