"""The linearizations against the rigid body: where the paper says its model must be the
more accurate one (Sec. III-A-2: I_0 = R_0 I_B R_0^T, and the CoM's lever m g^ dp_k)."""

import numpy as np
import pytest

from drake_qmpc.core.accuracy import (
    Body,
    Condition,
    errors,
    initial_state,
    predict,
    random_case_errors,
    random_forces,
    truth,
)
from drake_qmpc.core.leg_kinematics import DEFAULT_GEOMETRY, foothold_centers_base

TABLE1 = Body(mass=12.4, inertia=(0.067, 0.272, 0.324), mu=0.5, f_min=1.0, f_max=160.0,
              feet_B=tuple(map(tuple, foothold_centers_base(DEFAULT_GEOMETRY).tolist())),
              height=0.3)


def _mean_final(cond, n=12):
    rng = np.random.default_rng(3)
    cases = [random_case_errors(TABLE1, cond, rng) for _ in range(n)]
    return {v: {m: np.mean([c[v][m][-1] for c in cases]) for m in ("attitude", "omega")}
            for v in cases[0]}


@pytest.mark.parametrize("cond", [Condition(roll=30.0, accel=0.0),
                                  Condition(pitch=30.0, accel=0.0),
                                  Condition(accel=0.3)],
                         ids=["roll 30 deg", "pitch 30 deg", "CoM moving"])
def test_the_proposed_model_predicts_attitude_better_than_the_convex_one(cond):
    e = _mean_final(cond)
    assert e["proposed"]["attitude"] < 0.8 * e["convex"]["attitude"]
    assert e["proposed"]["omega"] < e["convex"]["omega"]


def test_level_and_at_rest_the_two_are_close_and_both_small():
    e = _mean_final(Condition(accel=0.0))
    assert e["proposed"]["attitude"] < 0.02 and e["convex"]["attitude"] < 0.03


def test_the_random_plans_are_feasible_and_the_prediction_is_exact_without_forces_moment():
    cond = Condition(roll=20.0)
    p0, v0, R0, w0, feet = initial_state(TABLE1, cond)
    feet_k = np.broadcast_to(feet, (10, 4, 3))
    stance = np.ones((10, 4), bool)
    stance[:, 1] = False
    f = random_forces(np.random.default_rng(0), TABLE1, stance, feet_k, p0, v0, R0, 0.05,
                      0.3, 2.0)
    assert np.all(f[:, 1] == 0.0)
    fz = f[:, [0, 2, 3], 2]
    assert np.all(fz >= TABLE1.f_min) and np.all(fz <= TABLE1.f_max)
    assert np.all(np.abs(f[..., :2]) <= TABLE1.mu * f[..., 2:3] + 1e-12)
    # The linear motion, Eqs. (9)-(11), is exact in every variant.
    true = truth(TABLE1.mass, TABLE1.inertia_body, p0, v0, R0, w0, feet_k, f, 0.05)
    for v in ("proposed", "convex", "mit"):
        e = errors(predict(v, TABLE1.mass, TABLE1.inertia_body, p0, v0, R0, w0, feet_k, f,
                           0.05), true)
        assert e["position"].max() < 1e-9 and e["velocity"].max() < 1e-9


def test_the_rigid_body_rollout_has_converged_at_50_substeps():
    cond = Condition(roll=30.0, spin=2.0)
    p0, v0, R0, w0, feet = initial_state(TABLE1, cond)
    feet_k = np.broadcast_to(feet, (10, 4, 3))
    f = random_forces(np.random.default_rng(1), TABLE1, np.ones((10, 4), bool), feet_k, p0,
                      v0, R0, 0.05, 0.3, 2.0)
    a = truth(TABLE1.mass, TABLE1.inertia_body, p0, v0, R0, w0, feet_k, f, 0.05, substeps=50)
    b = truth(TABLE1.mass, TABLE1.inertia_body, p0, v0, R0, w0, feet_k, f, 0.05, substeps=400)
    # 1e-6, three orders below the smallest error the study reports.
    assert np.abs(a["R"] - b["R"]).max() < 1e-6 and np.abs(a["w"] - b["w"]).max() < 1e-6
