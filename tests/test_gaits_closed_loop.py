"""Every gait in closed loop, a gait switch, and the command input ports (short, for CI)."""

import numpy as np
import pytest

from drake_qmpc.core.command import CommandStep, CommandTimelineParams
from drake_qmpc.core.gait import GAIT_NAMES, GAIT_TABLE
from drake_qmpc.core.layout import COMMAND, SOLVE_INFO, STATE
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.run.metrics import velocity_from_logs
from drake_qmpc.scenario import Scenario
from drake_qmpc.simulate import SimulateQuadruped

# The weights of the gait scenarios (diagrams/gait_*.yaml): height over attitude.
DYNAMIC = dict(mu=0.35, w_p=[40.0, 40.0, 1000.0], w_pdot=[2.0, 2.0, 10.0],
               w_theta=[20.0, 20.0, 100.0])
SPEED = {"stand": 0.0, "pronk": 0.0, "walk": 0.2}  # the others: 0.4 m/s


def timeline_scenario(steps, duration, **kw):
    return Scenario(name="gait_test", duration=duration,
                    reference=CommandTimelineParams(duration=duration, steps=steps, **kw),
                    mpc=MpcConfig(**DYNAMIC))


def heading_velocity(res):
    x = res.logs["plant_state"]["x"]
    return res.logs["plant_state"]["t"], x[:, STATE.v]


@pytest.mark.parametrize("gait", GAIT_NAMES)
def test_every_gait_walks_its_pattern_without_falling(gait):
    v = SPEED.get(gait, 0.4)
    sc = timeline_scenario([CommandStep(t=0.0, gait="stand"), CommandStep(t=0.1, gait=gait),
                            CommandStep(t=0.3, v_x=v)], duration=1.6, switch_lead=0.1)
    qd = MakeQuadrupedDiagram(sc)
    res = SimulateQuadruped(qd)
    assert not res.fell, f"{gait} fell at {res.fall_time_s}"
    z = res.logs["plant_state"]["x"][:, STATE.p][:, 2]
    assert z.min() > 0.2
    # The MPC's contact schedule (its step 0) follows the gait once it has started.
    info = res.logs["solve_info"]
    late = info["t"] > 0.9
    stance = info["x"][late][:, SOLVE_INFO.stance] > 0.5
    spec = GAIT_TABLE[gait]
    np.testing.assert_allclose(stance.mean(), spec.duty_factor, atol=0.12)
    if gait != "stand":
        assert (~stance).any(axis=0).all()  # every foot lifts
    if gait == "pronk":
        assert np.all(stance == stance[:, :1])
    t, vel = heading_velocity(res)
    if v > 0:
        assert vel[t > 1.2, 0].mean() > 0.5 * v


def test_gait_switches_keep_the_robot_up_and_forces_bounded():
    steps = [CommandStep(t=0.0, gait="stand"), CommandStep(t=0.1, gait="trot", v_x=0.3),
             CommandStep(t=1.0, gait="bound"), CommandStep(t=2.0, gait="pace"),
             CommandStep(t=2.8, gait="stand", v_x=0.0)]
    sc = timeline_scenario(steps, duration=3.6, switch_lead=0.1)
    qd = MakeQuadrupedDiagram(sc)
    res = SimulateQuadruped(qd)
    assert not res.fell
    info = res.logs["solve_info"]
    stance = info["x"][:, SOLVE_INFO.stance] > 0.5
    t = info["t"]
    # Each gait was in force: the bound's pairs are front and rear, the pace's left and right.
    bound = (t > 1.7) & (t < 2.1)
    np.testing.assert_array_equal(stance[bound, 0], stance[bound, 1])
    pace = (t > 2.6) & (t < 2.9)
    np.testing.assert_array_equal(stance[pace, 0], stance[pace, 2])
    assert stance[t > 3.4].all()  # standing again
    f = res.logs["contact_forces"]["x"].reshape(-1, 4, 3)
    assert f[..., 2].max() <= sc.mpc.f_max + 1e-6
    # No foot is pushed while the schedule has it in the air.
    assert np.all(np.abs(f[~stance]) < 1e-9)
    vel = velocity_from_logs(res.logs, sc)
    assert vel["commanded_mean"][0] > 0.2 and vel["actual_mean"][0] > 0.2


def test_the_command_port_drives_the_robot():
    # qmpc drive's path: the diagram follows its exported command and gait inputs.
    sc = Scenario(name="drive_test", duration=2.0, mpc=MpcConfig(**DYNAMIC))
    qd = MakeQuadrupedDiagram(sc, command_input=True)
    from pydrake.systems.analysis import Simulator

    from drake_qmpc.core.gait import gait_index
    from drake_qmpc.simulate import SetInitialState

    sim = Simulator(qd.diagram)
    ctx = sim.get_mutable_context()
    SetInitialState(qd, ctx)
    u = np.zeros(COMMAND.size)
    u[COMMAND.v_x], u[COMMAND.v_y], u[COMMAND.height] = 0.3, 0.15, 0.28
    qd.diagram.GetInputPort("command").FixValue(ctx, u)
    qd.diagram.GetInputPort("gait").FixValue(ctx, [float(gait_index("trot"))])
    sim.Initialize()
    sim.AdvanceTo(2.0)
    x = qd.plant.GetPositionsAndVelocities(qd.plant.GetMyContextFromRoot(ctx))
    # Plant layout: quaternion, position, joints; then angular, linear velocity, joints.
    v = x[qd.plant.num_positions() + 3:qd.plant.num_positions() + 6]
    p = x[4:7]
    assert v[0] > 0.2 and v[1] > 0.08
    assert p[2] == pytest.approx(0.28, abs=0.02)
