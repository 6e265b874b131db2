"""Tests of drake_qmpc.core.leg_formulas: one leg's formulas, in Python and compiled."""

import math

import numpy as np

from drake_qmpc.core.jit import njit
from drake_qmpc.core.leg_formulas import damped_least_squares, foot_and_jacobian
from drake_qmpc.core.leg_kinematics import LegGeometry


def test_the_compiled_leg_formulas_equal_the_python_ones():
    # The estimator's kernels compile foot_and_jacobian (jitable) from its one source.
    def fk_py(q0, q1, q2, c, jacobian):
        return foot_and_jacobian(q0, q1, q2, c, jacobian)

    fk = njit(fk_py)
    rng = np.random.default_rng(0)
    geom = LegGeometry(hip_offsets=((0.01, 0.08, 0.02),) * 4,
                      knee_offsets=((0.02, 0.01, -0.2),) * 4, axis_signs=((1, -1, 1),) * 4)
    for _ in range(50):
        q = rng.uniform(-2, 2, 3)
        for i in range(4):
            p, J = fk(q[0], q[1], q[2], geom._fk[i], True)
            np.testing.assert_allclose(p, foot_and_jacobian(*q, geom._fk[i], True)[0], atol=1e-15)
            np.testing.assert_allclose(J, foot_and_jacobian(*q, geom._fk[i], True)[1], atol=1e-15)
    p, J = fk(math.inf, 0.1, 0.2, geom._fk[0], True)
    assert np.all(np.isnan(p)) and np.all(np.isnan(J[1:]))  # J[0] is 0 by construction
    assert np.all(np.isnan(foot_and_jacobian(math.inf, 0.1, 0.2, geom._fk[0], True)[0]))


def test_damped_least_squares_is_the_regularized_normal_equations():
    rng = np.random.default_rng(1)
    for damping in (1e-4, 0.3):
        J, v = rng.normal(size=(3, 3)), rng.normal(size=3)
        expected = np.linalg.solve(J.T @ J + damping * np.eye(3), J.T @ v)
        np.testing.assert_allclose(damped_least_squares(J.reshape(-1).tolist(), v, damping),
                                   expected, rtol=1e-10)
    assert all(math.isnan(x) for x in damped_least_squares([math.nan] * 9, v, 1e-4))
