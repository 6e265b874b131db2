"""CommandReference (systems/command_reference.py): the body reference from a velocity
command, the gait from the ``gait`` input, both integrated in its Context."""

import logging

import numpy as np
import pytest

from drake_qmpc.core.body_reference import GridSampler
from drake_qmpc.core.command import (
    COMMAND_FILTER,
    CommandLimits,
    CommandMode,
    CommandTimelineParams,
    horizon_reference,
    initial_filter,
)
from drake_qmpc.core.gait import gait_index
from drake_qmpc.core.gait_switch import switch_index
from drake_qmpc.core.layout import COMMAND, LEG_REFERENCE
from drake_qmpc.systems.command_reference import CommandReference
from tests.systems.conftest import reference_context, standing_state

STAND = [0.0, 0.0, 0.0, 0.3, 0.0, 0.0]
_C = GridSampler.COLUMNS


@pytest.fixture
def system(table1_model):
    mode = CommandMode(limits=CommandLimits(), gaits=CommandTimelineParams().gait_configs(),
                       default=np.array(STAND), initial_gait=gait_index("stand"))
    return CommandReference(table1_model, mode, horizon=5, dt=0.05)


@pytest.fixture
def started(system, table1_model, plant_and_context):
    """A context of ``system`` at the standing state at (0.5, 0.2, 0.3), after its
    initialization event."""
    plant, pctx = plant_and_context
    x = standing_state(plant, pctx, p=(0.5, 0.2, 0.3))
    ctx, _ = reference_context(table1_model, plant, pctx, system, x)
    system.GetInputPort("command").FixValue(ctx, STAND)
    system.GetInputPort("gait").FixValue(ctx, [gait_index("stand")])
    system.ExecuteInitializationEvents(ctx)
    return ctx


def filter_state(ctx):
    return np.array(ctx.get_discrete_state(1).get_value())


def test_it_starts_standing_at_the_measured_pose(system, started):
    np.testing.assert_allclose(filter_state(started), initial_filter(STAND, 0.5, 0.2, 0.0),
                               atol=1e-12)
    cmd = system.GetOutputPort("mpc_command").Eval(started)
    np.testing.assert_allclose(cmd.reference.p, np.tile([0.5, 0.2, 0.3], (5, 1)), atol=1e-12)
    assert cmd.schedule.all()  # standing
    body = system.GetOutputPort("body_reference").Eval(started)
    np.testing.assert_allclose(body[:3], [0.5, 0.2, 0.3], atol=1e-12)
    assert np.all(system.GetOutputPort("leg_reference").Eval(started)[LEG_REFERENCE.stance]
                  == 1.0)


def test_the_horizon_follows_the_command_within_the_limits(system, started):
    forward = np.array(STAND)
    forward[COMMAND.index("v_x")] = 0.5
    system.GetInputPort("command").FixValue(started, forward)
    cmd = system.GetOutputPort("mpc_command").Eval(started)
    rows = horizon_reference(filter_state(started), forward, 0.05, 6,
                             system.command_mode.limits)
    np.testing.assert_allclose(cmd.reference.p, rows[1:, _C["p_WC"]])
    np.testing.assert_allclose(cmd.reference.v, rows[1:, _C["v_WC"]])
    assert np.all(np.diff(cmd.reference.p[:, 0]) > 0)  # moving forward, ramping up
    # One tick later the anchor has moved forward.
    started.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(started))
    assert filter_state(started)[COMMAND_FILTER.index("x")] > 0.5


def test_a_gait_request_switches_the_gait_after_the_lead(system, started):
    system.GetInputPort("gait").FixValue(started, [gait_index("trot")])
    started.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(started))
    switch = started.get_discrete_state(2).get_value()
    assert switch_index(switch) == gait_index("trot")
    lead = system.command_mode.switch_lead
    assert system.GetGait(started).in_stance(lead - 0.01).all()  # standing until the switch
    assert not system.GetGait(started).in_stance(lead + 0.1).all()  # trotting after it
    # A gait index out of range is ignored.
    system.GetInputPort("gait").FixValue(started, [99.0])
    started.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(started))
    assert switch_index(started.get_discrete_state(2).get_value()) == gait_index("trot")


def test_a_command_beyond_the_limits_is_clamped_and_reported_once(system, started, caplog):
    fast = np.array(STAND)
    fast[COMMAND.index("v_x")] = 10.0
    system.GetInputPort("command").FixValue(started, fast)
    with caplog.at_level(logging.WARNING, logger="drake_qmpc"):
        for _ in range(3):
            started.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(started))
    warnings = [r.getMessage() for r in caplog.records if "beyond the robot's limits" in r.message]
    assert len(warnings) == 1 and "v_x=1.5" in warnings[0]
    assert started.get_discrete_state(3).get_value()[0] == 1.0
