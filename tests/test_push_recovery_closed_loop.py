"""Push recovery in closed loop: a push that tips a standing robot over is survived by
stepping, and the robot stands again."""

import dataclasses

import numpy as np
import pytest

from drake_qmpc.core.disturbances import Push
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import SimulateQuadruped


def _pushed(recover: bool, impulse: float = 20.0):
    sc = load_scenario("stand_push_recovery").with_controller("proposed")
    sc = dataclasses.replace(
        sc, duration=3.5, pushes=[Push(start=1.2, duration=0.1, force=[impulse / 0.1, 0, 0])],
        push_recovery=dataclasses.replace(sc.push_recovery, enabled=recover))
    qd = MakeQuadrupedDiagram(sc, log_measured_forces=False)
    return qd, SimulateQuadruped(qd)


def _feet_in_stance(res):
    cf = res.logs["contact_forces"]
    return cf["t"], np.abs(cf["x"].reshape(len(cf["t"]), 4, 3)[:, :, 2]) > 1e-6


def test_a_push_that_tips_a_standing_robot_is_survived_by_stepping_then_it_stands():
    _, without = _pushed(False)
    assert without.fell  # 20 N s forward tips table1 over its front feet
    qd, res = _pushed(True)
    assert not res.fell, res.fall_reason
    t, stance = _feet_in_stance(res)
    assert stance[t < 1.2].all()  # stood before the push
    assert (~stance[(t > 1.2) & (t < 2.5)]).any()  # stepped after it
    assert stance[t > 3.2].all()  # and stands again, at rest
    L = qd.model.state_layout
    x = res.logs["plant_state"]["x"][-1]
    assert np.abs(x[L.v]).max() < 0.05


def test_push_recovery_needs_a_reference_that_follows_a_command():
    sc = load_scenario("stand")
    sc = dataclasses.replace(sc, push_recovery=dataclasses.replace(sc.push_recovery,
                                                                   enabled=True))
    with pytest.raises(ConfigError, match="push_recovery.enabled needs"):
        MakeQuadrupedDiagram(sc)
