import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.robot import AddQuadruped, NominalJointPositions, PlantConfig, SetStandingState


@pytest.fixture(scope="module")
def plant_and_context():
    builder = DiagramBuilder()
    plant, _, _ = AddQuadruped(builder, PlantConfig())
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context)
    return plant, context


def standing_state(plant, context, *, rpy=(0.0, 0.0, 0.0), p=(0.0, 0.0, 0.30), q=None,
                   v=None):
    """A plant-layout state x = [q; v] (37,) for a given base pose and joint angles."""
    from pydrake.math import RigidTransform, RollPitchYaw

    ctx = context.Clone()
    base = plant.GetBodyByName("base")
    plant.SetFreeBodyPose(ctx, base, RigidTransform(RollPitchYaw(rpy), np.asarray(p, float)))
    x = np.array(plant.GetPositionsAndVelocities(ctx))
    if q is None:
        q = NominalJointPositions()
    x[7:19] = q
    if v is not None:
        x[19:] = v
    return x
