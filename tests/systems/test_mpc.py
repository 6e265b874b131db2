import numpy as np
import pytest

from drake_qmpc.core.friction import friction_violation
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import MpcCommand, MpcReference
from drake_qmpc.systems.mpc import CentroidalMpc
from tests.systems.conftest import standing_state

FEET = np.array([[0.19, 0.15, 0.0], [0.19, -0.15, 0.0], [-0.19, 0.15, 0.0], [-0.19, -0.15, 0.0]])


def command(K=10, schedule=None):
    ref = MpcReference(p=np.tile([0, 0, 0.3], (K, 1)), v=np.zeros((K, 3)),
                       R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))
    schedule = np.ones((4, K), bool) if schedule is None else schedule
    return MpcCommand(0.0, ref, schedule, np.tile(FEET, (K, 1, 1)))


@pytest.mark.parametrize("variant", ["proposed", "convex"])
def test_solve_on_forced_event(plant_and_context, variant):
    plant, pctx = plant_and_context
    cfg = MpcConfig(variant=variant, mass=13.16)
    mpc = CentroidalMpc(cfg)
    ctx = mpc.CreateDefaultContext()
    mpc.GetInputPort("estimated_state").FixValue(ctx, standing_state(plant, pctx))
    mpc.GetInputPort("mpc_command").FixValue(ctx, command())
    mpc.ExecuteForcedEvents(ctx)
    f = np.array(mpc.GetOutputPort("contact_forces").Eval(ctx)).reshape(4, 3)
    assert f[:, 2].sum() == pytest.approx(13.16 * 9.81, rel=0.01)
    plan = mpc.GetOutputPort("plan").Eval(ctx)
    assert plan.status.startswith("solved") and not plan.fallback
    assert friction_violation(plan.forces, np.ones((10, 4), bool), cfg.mu, f_min=cfg.f_min,
                              f_max=cfg.f_max) == 0.0
    info = mpc.GetOutputPort("solve_info").Eval(ctx)
    assert info[0] > 0 and info[1] == 0 and info[4] == 1


def test_nan_state_gives_flagged_finite_fallback(plant_and_context):
    plant, pctx = plant_and_context
    mpc = CentroidalMpc(MpcConfig(mass=13.16))
    ctx = mpc.CreateDefaultContext()
    x = standing_state(plant, pctx)
    x[0:4] = np.nan
    mpc.GetInputPort("estimated_state").FixValue(ctx, x)
    mpc.GetInputPort("mpc_command").FixValue(ctx, command())
    mpc.ExecuteForcedEvents(ctx)
    assert np.all(np.isfinite(mpc.GetOutputPort("contact_forces").Eval(ctx)))
    info = mpc.GetOutputPort("solve_info").Eval(ctx)
    assert info[1] == 1 and info[5] == 1


def test_plan_and_counters_live_in_the_context(plant_and_context):
    """Two contexts of one system: a solve in one changes nothing in the other; the fault
    windows are a parameter of each context."""
    plant, pctx = plant_and_context
    mpc = CentroidalMpc(MpcConfig(mass=13.16), failure_windows=())
    a, b = mpc.CreateDefaultContext(), mpc.CreateDefaultContext()
    for ctx in (a, b):
        mpc.GetInputPort("estimated_state").FixValue(ctx, standing_state(plant, pctx))
        mpc.GetInputPort("mpc_command").FixValue(ctx, command())
    mpc.ExecuteForcedEvents(a)
    mpc.ExecuteForcedEvents(a)
    assert mpc.GetCounters(a) == (2, 0) and mpc.GetCounters(b) == (0, 0)
    assert mpc.GetOutputPort("plan").Eval(b).status == "initial"
    mpc.SetFailureWindows(b, [(0.0, 1.0)])
    mpc.ExecuteForcedEvents(b)
    assert mpc.GetCounters(b) == (1, 1)
    assert "injected_failure" in mpc.GetOutputPort("plan").Eval(b).status
    mpc.ExecuteForcedEvents(a)
    assert mpc.GetCounters(a) == (3, 0)


def test_the_mpc_plans_about_its_com_not_the_base_origin(plant_and_context):
    """With com_B set, one solve equals the core's solve of the CoM's state and reference."""
    from drake_qmpc.core.mpc_qp import com_reference, com_state
    from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
    from drake_qmpc.core.so3 import quat_wxyz_to_rotation

    plant, pctx = plant_and_context
    c_B = [0.004, 0.0, -0.03]
    cfg = MpcConfig(mass=13.16, com_B=c_B)
    mpc = CentroidalMpc(cfg)
    ctx = mpc.CreateDefaultContext()
    x = standing_state(plant, pctx, rpy=(0.05, -0.04, 0.1))
    cmd = command()
    mpc.GetInputPort("estimated_state").FixValue(ctx, x)
    mpc.GetInputPort("mpc_command").FixValue(ctx, cmd)
    mpc.ExecuteForcedEvents(ctx)
    got = mpc.GetOutputPort("plan").Eval(ctx).forces
    R = quat_wxyz_to_rotation(x[0:4])
    p, v = com_state(x[4:7], x[22:25], R, x[19:22], c_B)
    want = CentroidalMpcSolver(cfg).solve(p, v, R, x[19:22], cmd.feet, cmd.schedule,
                                          com_reference(cmd.reference, c_B)).forces
    np.testing.assert_allclose(got, want, atol=1e-9)
    base = CentroidalMpcSolver(cfg).solve(x[4:7], x[22:25], R, x[19:22], cmd.feet,
                                          cmd.schedule, cmd.reference).forces
    assert np.abs(got - base).max() > 0.1  # the offset changes the plan
