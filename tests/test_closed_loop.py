"""The closed loop in simulation: stand, trot in place, trot forward (short, for CI)."""

import numpy as np
import pytest

from drake_qmpc.core.experiments import StandParams, TrotStraightParams
from drake_qmpc.core.gait import GaitConfig
from drake_qmpc.core.layout import SOLVE_INFO, STATE
from drake_qmpc.core.leg_kinematics import NOMINAL_BASE_HEIGHT
from drake_qmpc.core.so3 import (
    quat_wxyz_to_rotation,
    rotation_to_rpy,
    rpy_to_rotation,  # noqa: F401
)
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import Scenario
from drake_qmpc.simulate import SimulateQuadruped


def run(kind, variant):
    """Simulate one of the three short closed loops with one controller."""
    if kind == "stand":
        sc = Scenario(duration=3.0)
    elif kind == "trot_in_place":
        sc = Scenario(duration=4.0, reference=StandParams(),
                      gait=GaitConfig(name="trot", start_time=0.5))
    else:  # trot forward: 0.5 m/s^2 up to 0.5 m/s after 0.5 s of standing
        sc = Scenario(duration=4.0,
                      reference=TrotStraightParams(settle_time=0.5),
                      gait=GaitConfig(name="trot", start_time=0.5))
    qd = MakeQuadrupedDiagram(sc.with_controller(variant))
    return qd, SimulateQuadruped(qd)


def true_pose(res):
    x = res.logs["plant_state"]["x"]
    rpy = np.array([rotation_to_rpy(quat_wxyz_to_rotation(q)) for q in x[:, STATE.quat]])
    return res.logs["plant_state"]["t"], x[:, STATE.p], rpy


def check_forces(qd, res):
    """The commanded forces satisfy the pyramid and bounds at every MPC call."""
    cfg = qd.mpc.config
    f = res.logs["contact_forces"]["x"].reshape(-1, 4, 3)
    stance = res.logs["solve_info"]["x"][:, SOLVE_INFO.stance] > 0.5
    assert len(f) >= int(res.sim_time_s / 0.01) - 1
    fz = f[..., 2]
    tol = 1e-9
    assert np.all(np.abs(f[..., 0]) <= cfg.mu * fz + tol)
    assert np.all(np.abs(f[..., 1]) <= cfg.mu * fz + tol)
    assert np.all(fz[stance] >= cfg.f_min - tol) and np.all(fz[stance] <= cfg.f_max + tol)
    assert np.all(f[~stance] == 0.0)
    assert np.all(res.logs["solve_info"]["x"][:, SOLVE_INFO.fallback] == 0), "no fallback"


@pytest.mark.parametrize("variant", ["proposed", "convex"])
def test_stand_holds_height_and_attitude(variant):
    qd, res = run("stand", variant)
    assert not res.fell and res.sim_time_s == pytest.approx(3.0)
    t, p, rpy = true_pose(res)
    assert np.max(np.abs(p[:, 2] - NOMINAL_BASE_HEIGHT)) < 0.01
    assert np.max(np.abs(rpy)) < 0.02
    assert np.max(np.abs(p[:, :2])) < 0.01
    check_forces(qd, res)


@pytest.mark.parametrize("variant", ["proposed", "convex", "mit"])
def test_trot_in_place_stays_up(variant):
    qd, res = run("trot_in_place", variant)
    assert not res.fell
    t, p, rpy = true_pose(res)
    assert np.min(p[:, 2]) > 0.6 * NOMINAL_BASE_HEIGHT
    assert np.all(res.logs["body_contact"]["x"] == 0)
    assert np.max(np.abs(p[:, :2])) < 0.05
    assert np.max(np.abs(rpy)) < 0.1
    check_forces(qd, res)
    # It really trots: two feet in stance for most MPC calls after the start.
    stance = res.logs["solve_info"]["x"][:, 6:10]
    ts = res.logs["solve_info"]["t"]
    assert np.mean(stance[ts > 0.6].sum(axis=1) == 2) > 0.9


@pytest.mark.parametrize("variant", ["proposed", "convex"])
def test_trot_forward(variant):
    qd, res = run("trot_forward", variant)
    assert not res.fell
    t, p, rpy = true_pose(res)
    ref = res.logs["body_reference"]["x"]
    assert np.min(p[:, 2]) > 0.6 * NOMINAL_BASE_HEIGHT
    assert np.all(res.logs["body_contact"]["x"] == 0)
    assert ref[-1, 0] > 1.0  # the reference really moved forward (0.5 m/s cruise)
    assert abs(p[-1, 0] - ref[-1, 0]) < 0.1
    assert np.max(np.abs(p[:, 1])) < 0.1
    check_forces(qd, res)
