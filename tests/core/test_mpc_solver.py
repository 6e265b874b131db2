"""The MPC's solver (core/mpc_solver.py): plans that hold the constraints, fallbacks that
never raise, no memory between calls."""

import numpy as np
import pytest

from drake_qmpc.core.centroidal import prediction_matrices
from drake_qmpc.core.friction import friction_pyramid, friction_violation
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import MpcReference
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.core.qp_backends import QpOptions
from drake_qmpc.core.so3 import rpy_to_rotation
from tests.conftest import qp_of_schedule

K = 10


def standing_reference(height=0.3, K=K):
    return MpcReference(p=np.tile([0, 0, height], (K, 1)), v=np.zeros((K, 3)),
                        R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))


def trot_schedule(K=K):
    s = np.zeros((4, K), dtype=bool)
    s[[0, 3], : K // 2] = True
    s[[1, 2], K // 2:] = True
    return s


@pytest.mark.parametrize("variant", ["proposed", "convex"])
def test_standstill_four_feet_carries_weight(robot, variant):
    cfg = MpcConfig(variant=variant, mass=robot["mass"])
    mpc = CentroidalMpcSolver(cfg)
    sol = mpc.solve(np.array([0, 0, 0.3]), np.zeros(3), np.eye(3), np.zeros(3), robot["feet"],
                    np.ones((4, K), bool), standing_reference())
    assert not sol.fallback and sol.status.startswith("solved")
    weight = robot["mass"] * 9.81
    total = sol.forces[0].sum(axis=0)
    assert total[2] == pytest.approx(weight, rel=0.01)
    np.testing.assert_allclose(total[:2], 0.0, atol=0.5)
    # By symmetry each foot carries a quarter.
    np.testing.assert_allclose(sol.forces[0, :, 2], weight / 4, rtol=0.02)
    assert friction_violation(sol.forces, np.ones((K, 4), bool), cfg.mu, f_min=cfg.f_min,
                              f_max=cfg.f_max) == 0.0
    assert sol.solve_time_s > 0 and sol.n_vars == 12 * K
    assert np.all(np.isfinite(sol.states)) and sol.states.shape == (K, 12)


def test_trot_swing_feet_get_exactly_zero_and_faces_hold(robot):
    cfg = MpcConfig(mass=robot["mass"], f_max=100.0)
    mpc = CentroidalMpcSolver(cfg)
    sched = trot_schedule()
    p = np.tile([0.0, 0.0, 0.3], (K, 1))
    p[:, 0] = 0.5 * 0.05 * np.arange(1, K + 1)
    ref = MpcReference(p=p, v=np.tile([0.5, 0.0, 0.0], (K, 1)), R=np.tile(np.eye(3), (K, 1, 1)),
                       w=np.zeros((K, 3)))
    sol = mpc.solve(np.array([0, 0, 0.29]), np.array([0.2, 0, 0]),
                    rpy_to_rotation([0.05, -0.03, 0.1]), np.array([0.1, 0, 0.2]),
                    robot["feet"], sched, ref)
    assert not sol.fallback
    assert np.all(sol.forces[~sched.T] == 0.0)
    assert sol.n_vars == 3 * sched.sum()
    stance = sol.forces[sched.T]
    # Every pyramid face and both bounds, checked row by row.
    assert np.all(np.abs(stance[:, 0]) <= cfg.mu * stance[:, 2] + 1e-6)
    assert np.all(np.abs(stance[:, 1]) <= cfg.mu * stance[:, 2] + 1e-6)
    assert np.all(stance[:, 2] >= cfg.f_min - 1e-9) and np.all(stance[:, 2] <= cfg.f_max + 1e-9)
    # Pushing forward: the plan accelerates the body in +x on average.
    assert sol.forces[:, :, 0].sum() > 0


def test_qp_matches_unconstrained_closed_form_when_constraints_inactive(robot):
    """With loose bounds and an interior optimum, OSQP must find H^-1 g."""
    cfg = MpcConfig(mass=robot["mass"], mu=5.0, f_min=0.0, f_max=1e4,
                    qp=QpOptions(osqp_eps_abs=1e-7, osqp_eps_rel=1e-7))
    mpc = CentroidalMpcSolver(cfg)
    p0, v0, R0, w0 = np.array([0, 0, 0.28]), np.zeros(3), np.eye(3), np.zeros(3)
    sched = np.ones((4, K), bool)
    ref = standing_reference()
    sol = mpc.solve(p0, v0, R0, w0, robot["feet"], sched, ref)
    A, b = prediction_matrices(cfg.mass, np.diag(cfg.inertia), p0, v0, R0, w0, robot["feet"],
                               cfg.dt, K)
    N, bf = friction_pyramid(cfg.mu, (0, 0, 1), cfg.f_min, cfg.f_max)
    qp = qp_of_schedule(A, b, mpc.reference_vector(ref, R0), cfg.state_weights(),
                     np.asarray(cfg.w_f), sched, N, bf)
    x_star = np.linalg.solve(qp.H, -qp.g)
    assert np.all(qp.C @ x_star <= qp.d)  # the closed form is feasible: constraints inactive
    np.testing.assert_allclose(sol.forces.reshape(-1), x_star, atol=0.05)


def test_no_stance_foot_gives_flagged_fallback_not_exception(robot):
    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    sol = mpc.solve(np.array([0, 0, 0.3]), np.zeros(3), np.eye(3), np.zeros(3), robot["feet"],
                    np.zeros((4, K), bool), standing_reference())
    assert sol.fallback and "no_stance_foot" in sol.status
    assert np.all(sol.forces == 0.0) and np.all(np.isfinite(sol.forces))


def test_failed_solve_falls_back_to_shifted_previous_plan(robot):
    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    args = (np.array([0, 0, 0.3]), np.zeros(3), np.eye(3), np.zeros(3), robot["feet"],
            np.ones((4, K), bool), standing_reference())
    good = mpc.solve(*args)
    bad = mpc.solve(*args, previous=good, inject_failure=True)
    assert bad.fallback and "injected_failure" in bad.status and "shifted" in bad.status
    np.testing.assert_allclose(bad.forces[:-1], good.forces[1:])
    # A second failure shifts the fallback plan on; without a previous plan: static.
    worse = mpc.solve(*args, previous=bad, inject_failure=True)
    np.testing.assert_allclose(worse.forces[:-2], good.forces[2:])
    static = mpc.solve(*args, inject_failure=True)
    assert "static" in static.status
    np.testing.assert_allclose(static.forces[..., 2], robot["mass"] * 9.81 / 4)
    assert not mpc.solve(*args, previous=bad).fallback


def test_solver_keeps_no_memory(robot):
    """The same inputs give the same plan, whatever was solved before with this object."""
    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    args = (np.array([0, 0, 0.3]), np.zeros(3), np.eye(3), np.zeros(3), robot["feet"],
            trot_schedule(), standing_reference())
    first = mpc.solve(*args)
    mpc.solve(np.array([0.1, 0, 0.25]), np.ones(3), np.eye(3), np.zeros(3), robot["feet"],
              np.ones((4, K), bool), standing_reference(0.35), inject_failure=True)
    again = mpc.solve(*args)
    np.testing.assert_array_equal(again.forces, first.forces)
    assert again.status == first.status
    with pytest.raises(ValueError, match="read-only"):
        again.forces[0, 0, 0] = 1.0  # a plan is immutable


def test_nonfinite_state_gives_static_fallback(robot):
    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    sched = trot_schedule()
    sol = mpc.solve(np.array([0, np.nan, 0.3]), np.zeros(3), np.eye(3), np.zeros(3),
                    robot["feet"], sched, standing_reference())
    assert sol.fallback and "invalid_input" in sol.status and "p0" in sol.status
    assert np.all(np.isfinite(sol.forces))
    np.testing.assert_allclose(sol.forces[0].sum(0)[2], robot["mass"] * 9.81)
    assert np.all(sol.forces[~sched.T] == 0)


def test_schedule_shape_checked(robot):
    mpc = CentroidalMpcSolver(MpcConfig())
    with pytest.raises(ValueError, match="schedule"):
        mpc.solve(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), robot["feet"],
                  np.ones((4, 3), bool), standing_reference())


def test_plan_states_are_the_prediction_of_its_forces(robot):
    cfg = MpcConfig(mass=robot["mass"])
    mpc = CentroidalMpcSolver(cfg)
    sched = trot_schedule()
    p0, v0, R0, w0 = (np.array([0.01, 0, 0.29]), np.array([0.2, 0, 0]),
                      rpy_to_rotation([0.05, -0.03, 0.1]), np.array([0.1, 0, 0.2]))
    sol = mpc.solve(p0, v0, R0, w0, robot["feet"], sched, standing_reference())
    A, b = prediction_matrices(cfg.mass, np.diag(cfg.inertia), p0, v0, R0, w0, robot["feet"],
                               cfg.dt, K)
    np.testing.assert_allclose(sol.states.reshape(-1), A @ sol.forces.reshape(-1) + b,
                               rtol=1e-12, atol=1e-12)
    assert sol.n_constraints == 6 * sched.sum()


def test_bad_rotation_names_r0(robot):
    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    sol = mpc.solve(np.array([0, 0, 0.3]), np.zeros(3), 2 * np.eye(3), np.zeros(3),
                    robot["feet"], trot_schedule(), standing_reference())
    assert sol.fallback and "R0" in sol.status


def test_warm_start_is_the_previous_plan(robot):
    """The backend is given the previous plan's forces at this QP's stance columns (solves
    at 100 Hz against a 0.05 s step: the plan as it is, not shifted), and none without."""
    args = (np.array([0, 0, 0.3]), np.zeros(3), np.eye(3), np.zeros(3), robot["feet"],
            np.ones((4, K), bool), standing_reference())
    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    guesses = []
    solve = mpc.backend.solve
    mpc.backend.solve = lambda qp, guess=None: guesses.append(guess) or solve(qp, guess)
    plan = mpc.solve(*args)
    mpc.solve(*args, previous=plan)
    assert guesses[0] is None
    np.testing.assert_array_equal(guesses[1], plan.forces.reshape(-1))


def test_a_script_solves_as_fast_as_the_closed_loop(robot):
    """A caller that never limits numpy's BLAS (a script, a notebook) gets the update time
    of the closed loop, where SimulateQuadruped holds BLAS to one thread: the update calls
    no BLAS. Measured as a ratio of medians, alternating, with BLAS at 8 threads on this
    machine's cores (what made one update take 50 ms instead of 0.5 ms on a busy 2-core
    machine before): a timing ratio, not a timing."""
    import time

    from threadpoolctl import threadpool_limits

    mpc = CentroidalMpcSolver(MpcConfig(mass=robot["mass"]))
    args = (np.array([0.01, 0.0, 0.29]), np.array([0.1, 0.0, 0.0]),
            rpy_to_rotation([0.02, -0.01, 0.1]), np.array([0.1, 0.0, 0.0]), robot["feet"],
            np.ones((4, K), bool), standing_reference())  # stand: the largest QP, n = 120
    plan = mpc.solve(*args)

    def median_ms(limit):
        with threadpool_limits(limits=limit):
            times = []
            for _ in range(25):
                start = time.perf_counter()
                mpc.solve(*args, previous=plan)
                times.append(time.perf_counter() - start)
        return 1e3 * float(np.median(times))

    median_ms(1)
    ratios = [median_ms(8) / median_ms(1) for _ in range(5)]
    assert np.median(ratios) < 2.0, ratios
