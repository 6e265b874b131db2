"""The modes in closed loop: an e-stop damps within a control period without a torque spike,
and a NaN estimate ends locomotion in damping, not at full torque."""

import numpy as np
import pytest

from drake_qmpc.core.disturbances import Faults, TimeWindow
from drake_qmpc.core.modes import DAMPING, ESTOP, LOCOMOTION, NONFINITE, damping_torques
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import PrepareSimulator, SimulateQuadruped


def _trot(**changes):
    import dataclasses

    sc = load_scenario("trot_in_place").with_controller("proposed")
    return dataclasses.replace(sc, duration=1.6, **changes)


def test_an_e_stop_gives_damping_within_10_ms_without_a_torque_spike():
    qd = MakeQuadrupedDiagram(_trot(), log_measured_forces=False)
    sim = PrepareSimulator(qd, stop_on_fall=False)
    root = sim.get_mutable_context()
    sim.AdvanceTo(1.0)
    tau_before = np.abs(qd.torque.GetOutputPort("joint_torques").Eval(
        qd.torque.GetMyContextFromRoot(root))).max()
    qd.diagram.GetInputPort("e_stop").FixValue(root, [1.0])
    worst = 0.0
    for k in range(1, 26):  # 50 ms after the press, every 2 ms
        sim.AdvanceTo(1.0 + 0.002 * k)
        mode = qd.modes.GetOutputPort("mode").Eval(qd.modes.GetMyContextFromRoot(root))
        tau = qd.torque.GetOutputPort("joint_torques").Eval(qd.torque.GetMyContextFromRoot(root))
        if 0.002 * k >= 0.01 - 1e-9:
            assert mode[0] == DAMPING and mode[1] == ESTOP, k
            x = qd.torque.GetInputPort("estimated_state").Eval(
                qd.torque.GetMyContextFromRoot(root))
            # The held damping torque of the last tick: -kd qdot, within the limits.
            bound = np.abs(damping_torques(x[qd.model.state_layout.qd], 2.0,
                                           qd.torque.effort_limits)).max()
            worst = max(worst, np.abs(tau).max() / max(bound, 1e-9))
    assert mode[2] == pytest.approx(1.002, abs=0.0021)
    assert np.abs(tau).max() < tau_before  # the stance torques are gone
    assert worst < 1.5  # no spike above the damping torque (a tick's rate change aside)


def test_a_nan_estimate_held_for_half_a_second_gives_damping_not_full_torque():
    sc = _trot(faults=Faults(nan_state=[TimeWindow(1.0, 1.5)]))
    qd = MakeQuadrupedDiagram(sc, log_measured_forces=False)
    res = SimulateQuadruped(qd, stop_on_fall=False)
    modes = res.logs["mode"]["x"]
    t = res.logs["mode"]["t"]
    assert modes[0, 0] == LOCOMOTION
    switched = t[np.argmax(modes[:, 0] == DAMPING)]
    # After modes.nonfinite_s (0.1 s; a shorter NaN is ridden out on the held command).
    assert 1.09 < switched <= 1.13 and modes[-1, 1] == NONFINITE
    tau_t, tau = res.logs["joint_torques"]["t"], res.logs["joint_torques"]["x"]
    after = tau[tau_t > switched + 0.01]
    assert np.all(np.isfinite(tau))
    limits = qd.torque.effort_limits
    assert np.abs(after).max() < 0.5 * limits.min()  # damping, not the effort limits
