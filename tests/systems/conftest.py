import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.robots.loading import SetStandingState
from drake_qmpc.systems.truth import TruthEstimator
from tests.table1 import AddTable1


@pytest.fixture(scope="module")
def plant_and_context():
    plant, _, _, model = AddTable1(DiagramBuilder())
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, model)
    return plant, context


def standing_state(plant, context, *, rpy=(0.0, 0.0, 0.0), p=(0.0, 0.0, 0.30), q=None,
                   v=None):
    """A plant-layout state x = [q; v] (37,) for a given base pose and joint angles."""
    ctx = context.Clone()
    base = plant.GetBodyByName("base")
    plant.SetFreeBodyPose(ctx, base, RigidTransform(RollPitchYaw(rpy), np.asarray(p, float)))
    x = np.array(plant.GetPositionsAndVelocities(ctx))
    if q is None:
        q = np.array(AddTable1().model.q_nominal)
    x[7:19] = q
    if v is not None:
        x[19:] = v
    return x


def reference_context(model, plant, context, system, x, t=0.0):
    """A context of the reference generator ``system`` at time t, its inputs the truth
    estimator's estimate of the plant state x (and its feet), its bookkeeping that of its
    gait at t. Returns the context and the feet's contact points (12,)."""
    est = TruthEstimator(model)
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
