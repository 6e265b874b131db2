import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.robots.loading import SetStandingState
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
