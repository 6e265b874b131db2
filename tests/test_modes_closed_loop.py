"""The modes in closed loop: an e-stop damps within a control period without a torque spike;
a NaN estimate ends locomotion in damping and a lie-down, not a fall at full torque; a robot
lies down, stands up and trots again in one run."""

import dataclasses

import numpy as np
import pytest

from drake_qmpc.core.disturbances import Faults, TimeWindow
from drake_qmpc.core.modes import (
    AFTER_FAULT,
    DAMPING,
    ESTOP,
    LIE_DOWN,
    LOCOMOTION,
    NONFINITE,
    REQUEST,
    STAND_UP,
    STOOD_UP,
    ModeConfig,
    ModeRequest,
    damping_torques,
)
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import PrepareSimulator, SimulateQuadruped


def _trot(**changes):
    sc = load_scenario("trot_in_place").with_controller("proposed")
    return dataclasses.replace(sc, **{"duration": 1.6, **changes})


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


def _changes(res):
    """[(time, mode, reason)] of each mode change in the mode log."""
    t, x = res.logs["mode"]["t"], res.logs["mode"]["x"]
    at = np.flatnonzero(np.diff(x[:, 0]) != 0) + 1
    return [(float(t[i]), int(x[i, 0]), int(x[i, 1])) for i in at]


@pytest.mark.parametrize("fault", ["nan_state", "nan_base"])
def test_a_nan_estimate_held_for_half_a_second_gives_damping_and_a_lie_down_not_a_fall(fault):
    # nan_state: the whole estimate NaN (joints too: damping has no rates, no torque);
    # nan_base: the base's (a diverged estimator), the joints' encoders fine.
    sc = _trot(faults=Faults(**{fault: [TimeWindow(1.0, 1.5)]}), duration=3.5)
    qd = MakeQuadrupedDiagram(sc, log_measured_forces=False)
    res = SimulateQuadruped(qd)  # a fall would end the run
    assert not res.fell, res.fall_reason
    assert res.logs["mode"]["x"][0, 0] == LOCOMOTION
    (t_damp, m1, r1), (t_lie, m2, r2) = _changes(res)
    # After modes.nonfinite_s (0.1 s; a shorter NaN is ridden out on the held command),
    # then modes.lie_down_after_s (0.3 s) of damping.
    assert (m1, r1, m2, r2) == (DAMPING, NONFINITE, LIE_DOWN, AFTER_FAULT)
    assert 1.09 < t_damp <= 1.13 and t_lie == pytest.approx(t_damp + 0.3, abs=0.005)
    tau_t, tau = res.logs["joint_torques"]["t"], res.logs["joint_torques"]["x"]
    assert np.all(np.isfinite(tau))
    limits = qd.torque.effort_limits
    during = tau[(tau_t > t_damp + 0.01) & (tau_t < t_lie)]
    assert np.abs(during).max() < 0.5 * limits.min()  # damping, not the effort limits
    # Lying at the end: the base low, level, the robot at rest.
    L = qd.model.state_layout
    x = res.logs["plant_state"]["x"][-1]
    assert x[L.p][2] < 0.6 * qd.model.nominal_base_height
    assert np.abs(x[L.v]).max() < 0.05 and np.abs(x[L.qd]).max() < 0.5


def test_lying_down_then_standing_up_then_trotting_again_in_one_run():
    modes = ModeConfig(requests=[ModeRequest(0.5, "lie_down"), ModeRequest(2.2, "stand_up")])
    sc = _trot(modes=modes, duration=5.0)
    qd = MakeQuadrupedDiagram(sc, log_measured_forces=False)
    res = SimulateQuadruped(qd)  # a fall would end the run
    assert not res.fell, res.fall_reason
    changes = _changes(res)
    assert [(m, r) for _, m, r in changes] == [(LIE_DOWN, REQUEST), (STAND_UP, REQUEST),
                                              (LOCOMOTION, STOOD_UP)]
    # stand_up_s + settle_s after the request.
    assert changes[2][0] == pytest.approx(changes[1][0] + 1.8, abs=0.005)
    L, h = qd.model.state_layout, qd.model.nominal_base_height
    t, x = res.logs["plant_state"]["t"], res.logs["plant_state"]["x"]
    z = x[:, L.p][:, 2]
    lying = (t > 2.0) & (t < 2.2)
    assert z[lying].max() < 0.6 * h  # lay down
    trotting = t > changes[2][0] + 0.5
    assert np.abs(z[trotting] - h).max() < 0.1 * h  # up again, at the stance height
    # Trotting: the feet lift in turn (the contact schedule of the trot, not a stand).
    forces = res.logs["contact_forces"]["x"][res.logs["contact_forces"]["t"] > 4.0]
    in_contact = np.abs(forces.reshape(len(forces), 4, 3)[:, :, 2]) > 1e-6
    assert in_contact.sum(axis=1).min() <= 2


def test_a_robot_that_starts_lying_stands_up_and_trots():
    sc = _trot(modes=ModeConfig(initial="stand_up"), duration=3.0)
    qd = MakeQuadrupedDiagram(sc, log_measured_forces=False)
    res = SimulateQuadruped(qd)  # a fall would end the run
    assert not res.fell, res.fall_reason
    assert [(m, r) for _, m, r in _changes(res)] == [(LOCOMOTION, STOOD_UP)]
    L, h = qd.model.state_layout, qd.model.nominal_base_height
    z = res.logs["plant_state"]["x"][:, L.p][:, 2]
    assert z[0] < 0.6 * h and abs(z[-1] - h) < 0.1 * h
