"""The QP backends against a high-accuracy Clarabel solve, and the active-set refinement."""

import numpy as np
import pytest

from drake_qmpc.core import qp_backends
from drake_qmpc.core.centroidal import prediction_matrices
from drake_qmpc.core.friction import friction_pyramid
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import MpcReference
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.core.qp_backends import (
    BACKENDS,
    QpData,
    QpOptions,
    backend_available,
    make_backend,
    refine_on_active_set,
)
from drake_qmpc.core.so3 import rpy_to_rotation
from tests.conftest import qp_of_schedule

K = 10
BACKEND_PARAMS = [
    pytest.param(name, marks=pytest.mark.skipif(not backend_available(name),
                                                reason=f"{name} is not installed"))
    for name in BACKENDS
]


def mpc_qp(robot, schedule, *, seed=0, mu=0.5, f_min=1.0, f_max=160.0, variant="proposed"):
    """A QP (30) of a perturbed, moving robot; the reference asks for a forward step."""
    rng = np.random.default_rng(seed)
    cfg = MpcConfig(variant=variant, mass=robot["mass"], mu=mu, f_min=f_min, f_max=f_max)
    p0 = np.array([0.0, 0.0, 0.29]) + 0.01 * rng.normal(size=3)
    v0 = np.array([0.3, 0.0, 0.0]) + 0.1 * rng.normal(size=3)
    R0 = rpy_to_rotation(0.05 * rng.normal(size=3))
    w0 = 0.3 * rng.normal(size=3)
    A, b = prediction_matrices(cfg.mass, np.diag(cfg.inertia), p0, v0, R0, w0, robot["feet"],
                               cfg.dt, K, variant)
    steps = np.arange(1, K + 1)[:, None]
    ref = MpcReference(p=np.array([0.0, 0.0, 0.3]) + steps * [0.5 * cfg.dt, 0.0, 0.0],
                       v=np.tile([0.5, 0.0, 0.0], (K, 1)), R=np.tile(np.eye(3), (K, 1, 1)),
                       w=np.zeros((K, 3)))
    x_ref = CentroidalMpcSolver(cfg).reference_vector(ref, R0)
    N, b_face = friction_pyramid(cfg.mu, (0, 0, 1), cfg.f_min, cfg.f_max)
    return qp_of_schedule(A, b, x_ref, cfg.state_weights(), np.asarray(cfg.w_f), schedule, N,
                       b_face)


def reference_solution(qp: QpData) -> np.ndarray:
    result = make_backend("clarabel", QpOptions(clarabel_tol=1e-10, refine=False)).solve(qp)
    assert result.x is not None, result.status
    return result.x


def kkt_residual(qp: QpData, x: np.ndarray) -> float:
    """Stationarity error of x with the best nonnegative multipliers of its (nearly)
    active rows."""
    active = np.flatnonzero(qp.C @ x - qp.d > -1e-4)
    grad = qp.H @ x + qp.g
    if active.size == 0:
        return float(np.abs(grad).max())
    lam = np.linalg.lstsq(qp.C[active].T, -grad, rcond=None)[0]
    assert np.all(lam >= -1e-6), lam
    return float(np.abs(grad + qp.C[active].T @ lam).max())


TROT = Gait(GaitConfig(name="trot")).contact_schedule(0.13, 0.05, K)
STAND = np.ones((4, K), dtype=bool)


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
@pytest.mark.parametrize("schedule", [TROT, STAND], ids=["trot", "stand"])
def test_backend_matches_clarabel_reference(robot, backend, schedule):
    solver = make_backend(backend)
    for seed in range(3):
        qp = mpc_qp(robot, schedule, seed=seed)
        x_ref = reference_solution(qp)
        result = solver.solve(qp, None)
        assert result.x is not None, result.status
        assert result.status == "solved"
        assert np.max(np.abs(result.x - x_ref)) < 1.0  # the bench's accuracy check [N]
        assert np.max(qp.C @ result.x - qp.d) < 1e-6


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
def test_backend_with_active_constraints(robot, backend):
    # A tight friction cone and a low force bound: the optimum lies on both.
    qp = mpc_qp(robot, TROT, seed=4, mu=0.05, f_max=80.0)
    x_ref = reference_solution(qp)
    assert np.count_nonzero(qp.C @ x_ref - qp.d > -1e-5) >= 4  # really constrained
    x = make_backend(backend).solve(qp).x
    assert np.max(np.abs(x - x_ref)) < 1.0
    assert kkt_residual(qp, x) < 0.05  # |g| ~ 100: an interior point stops ~1e-4 inside
    assert np.max(qp.C @ x - qp.d) < 1e-6


@pytest.mark.parametrize("backend", BACKEND_PARAMS)
def test_mpc_solver_runs_on_every_backend(robot, backend):
    cfg = MpcConfig(mass=robot["mass"], backend=backend)
    mpc = CentroidalMpcSolver(cfg)
    ref = MpcReference(p=np.tile([0.0, 0.0, 0.3], (K, 1)), v=np.zeros((K, 3)),
                       R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))
    for _ in range(3):  # the later solves are warm-started
        sol = mpc.solve(np.array([0.0, 0.0, 0.3]), np.zeros(3), np.eye(3), np.zeros(3),
                        robot["feet"], STAND, ref)
        assert not sol.fallback, sol.status
        assert sol.forces[0].sum(axis=0)[2] == pytest.approx(robot["mass"] * 9.81, rel=0.01)
        assert sol.n_constraints == 6 * 4 * K and sol.n_vars == 12 * K
        assert 0 < sol.build_time_s and 0 < sol.qp_time_s
        assert sol.build_time_s + sol.qp_time_s <= sol.solve_time_s


def test_refinement_is_exact_on_the_right_active_set(robot):
    qp = mpc_qp(robot, TROT, seed=4, mu=0.05, f_max=80.0)
    x_ref = reference_solution(qp)
    active = qp.C @ x_ref - qp.d > -1e-6
    x = refine_on_active_set(qp, active)
    np.testing.assert_allclose(x, x_ref, atol=1e-3)
    assert kkt_residual(qp, x) < 1e-8
    # Unconstrained optimum when nothing is active and nothing is violated.
    qp_free = mpc_qp(robot, STAND, seed=1, mu=5.0, f_min=0.0, f_max=1e4)
    x_free = np.linalg.solve(qp_free.H, -qp_free.g)
    assert np.all(qp_free.C @ x_free < qp_free.d)
    np.testing.assert_allclose(refine_on_active_set(qp_free, np.zeros(len(qp_free.d), bool)),
                               x_free, rtol=1e-9, atol=1e-9)


def test_refinement_corrects_a_wrong_guess_or_gives_up(robot):
    qp = mpc_qp(robot, TROT, seed=4, mu=0.05, f_max=80.0)
    x_ref = reference_solution(qp)
    truth = qp.C @ x_ref - qp.d > -1e-6
    # A guess with two active rows missing and an inactive one added (what a first-order
    # solver stopped early hands over): violated rows are added, negative multipliers
    # dropped, until the KKT conditions hold.
    guess = truth.copy()
    guess[np.flatnonzero(truth)[[0, 5]]] = False
    guess[np.flatnonzero(~truth)[3]] = True
    x = refine_on_active_set(qp, guess)
    np.testing.assert_allclose(x, x_ref, atol=1e-3)
    # One pass only, from an empty guess: not a KKT point, so no answer.
    assert refine_on_active_set(qp, np.zeros_like(truth), max_passes=1) is None


def test_osqp_uses_the_initial_guess(robot):
    """Drake 1.51's OsqpSolver warm-starts from the initial guess (the issue asked)."""
    qp = mpc_qp(robot, TROT, seed=2)
    x_ref = reference_solution(qp)
    backend = make_backend("osqp", QpOptions(osqp_check_termination=1, refine=False))
    cold = backend.solve(qp, None).iterations
    warm = backend.solve(qp, x_ref).iterations
    assert warm < cold / 4, (warm, cold)


def test_unknown_or_missing_backend_is_a_clear_value_error(monkeypatch):
    with pytest.raises(ValueError, match="backend must be one of"):
        make_backend("gurobi")
    with pytest.raises(ValueError, match="backend"):
        MpcConfig(backend="gurobi").validate()
    monkeypatch.setitem(qp_backends._REQUIRES, "daqp", "no_such_package_xyz")
    assert not backend_available("daqp")
    assert "daqp" not in qp_backends.available_backends()
    with pytest.raises(ValueError, match=r"pip install 'drake_qmpc\[fast\]'"):
        make_backend("daqp")
    with pytest.raises(ValueError, match="daqp"):
        CentroidalMpcSolver(MpcConfig(backend="daqp"))


def test_default_backend_is_drake_osqp():
    assert MpcConfig().backend == "osqp"
    backend = CentroidalMpcSolver(MpcConfig()).backend
    assert isinstance(backend, qp_backends.DrakeOsqpBackend) and backend.warm_starts


def test_osqp_carries_on_to_tight_tolerances_when_the_refinement_fails(robot, monkeypatch):
    """If no KKT point is found near OSQP's active set, the answer is not OSQP's loose
    iterate (tens of newtons off along the internal forces) but a tight, polished solve."""
    qp = mpc_qp(robot, TROT, seed=4, mu=0.05, f_max=80.0)
    x_ref = reference_solution(qp)
    loose = make_backend("osqp", QpOptions(refine=False)).solve(qp)
    assert np.max(np.abs(loose.x - x_ref)) > 1.0  # what the escalation is for
    calls = []
    real = qp_backends.refine_on_active_set

    def first_fails(qp_, active, **kw):
        calls.append(1)
        return None if len(calls) == 1 else real(qp_, active, **kw)

    monkeypatch.setattr(qp_backends, "refine_on_active_set", first_fails)
    result = make_backend("osqp").solve(qp)
    assert len(calls) == 2 and result.refined
    assert result.iterations > loose.iterations
    assert np.max(np.abs(result.x - x_ref)) < 1e-3


def test_osqp_hot_start_from_the_previous_active_set(robot):
    """A warm start whose tight rows are the optimum's active set is answered by one KKT
    solve (no OSQP iteration); one whose active set is wrong still goes to OSQP, and both
    end at the optimum."""
    qp = mpc_qp(robot, TROT, seed=4, mu=0.05, f_max=80.0)  # several active rows
    x_ref = reference_solution(qp)
    backend = make_backend("osqp")
    hot = backend.solve(qp, x_ref + 1e-9)
    assert hot.iterations == 0 and hot.refined and hot.status == "solved"
    np.testing.assert_allclose(hot.x, x_ref, atol=1e-3)  # the reference is an interior point
    # The unconstrained optimum as the guess: no row tight, the wrong active set.
    free = np.linalg.solve(qp.H, -qp.g)
    assert np.max(qp.C @ free - qp.d) > 1.0
    cold = backend.solve(qp, free)
    assert cold.iterations > 0
    np.testing.assert_allclose(cold.x, x_ref, atol=1e-3)
    off = make_backend("osqp", QpOptions(active_set_hot_start=False)).solve(qp, x_ref)
    assert off.iterations > 0
