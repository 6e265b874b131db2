"""OfflineReference (systems/offline_reference.py): the MPC's command and the legs'
references from an offline body reference and a fixed gait."""

import numpy as np
import pytest

from drake_qmpc.core.experiments import stand, trot_straight
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.leg_kinematics import foot_positions
from drake_qmpc.systems.offline_reference import OfflineReference
from tests.systems.conftest import reference_context, standing_state

# The leg reference's blocks (drake_qmpc.core.layout.LEG_REFERENCE).
LEG_REFERENCE_SIZE = LEG_REFERENCE.size
Q_REF, QD_REF, STANCE = LEG_REFERENCE.q_ref, LEG_REFERENCE.qd_ref, LEG_REFERENCE.stance
P_FOOT_REF, V_FOOT_REF = LEG_REFERENCE.p_foot, LEG_REFERENCE.v_foot


def test_standing_command_and_leg_reference(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx)
    gen = OfflineReference(table1_model, stand(duration=2.0), Gait(GaitConfig(name="stand")),
                           horizon=10, dt=0.05)
    ctx, feet = reference_context(table1_model, plant, pctx, gen, x)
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
    gen = OfflineReference(table1_model, ref, Gait(GaitConfig(name="trot")), horizon=5, dt=0.05)
    t = 2.6  # cruising forward
    ctx, _ = reference_context(table1_model, plant, pctx, gen, x, t=t)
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


def test_the_command_and_gait_inputs_are_not_read(table1_model, plant_and_context):
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx)
    gen = OfflineReference(table1_model, trot_straight(), Gait(GaitConfig(name="trot")),
                           horizon=5, dt=0.05)
    ctx, _ = reference_context(table1_model, plant, pctx, gen, x, t=1.0)
    before = gen.GetOutputPort("mpc_command").Eval(ctx)
    legs = np.array(gen.GetOutputPort("leg_reference").Eval(ctx))
    fresh = ctx.Clone()
    gen.GetInputPort("command").FixValue(fresh, [1.0, 0.5, 1.0, 0.2, 0.1, 0.1])
    gen.GetInputPort("gait").FixValue(fresh, [3.0])
    after = gen.GetOutputPort("mpc_command").Eval(fresh)
    np.testing.assert_array_equal(after.reference.p, before.reference.p)
    np.testing.assert_array_equal(after.schedule, before.schedule)
    np.testing.assert_array_equal(gen.GetOutputPort("leg_reference").Eval(fresh), legs)


def test_it_needs_a_body_reference(table1_model):
    with pytest.raises(ValueError, match="body reference"):
        OfflineReference(table1_model, None, Gait(GaitConfig(name="stand")), horizon=5,
                         dt=0.05)
