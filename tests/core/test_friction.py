import numpy as np
import pytest

from drake_qmpc.core.friction import friction_pyramid, friction_violation, tangent_basis


def test_pyramid_matches_eq5_for_flat_ground():
    N, b = friction_pyramid(0.5, (0, 0, 1), f_min=2.0, f_max=100.0)
    assert N.shape == (3, 6) and b.shape == (6,)
    # Rows of N^T f <= b spelled out: |f_x| <= mu f_z, |f_y| <= mu f_z, 2 <= f_z <= 100.
    f_ok = np.array([20.0, -20.0, 41.0])
    assert np.all(N.T @ f_ok <= b)
    for f_bad in ([21.0, 0, 41.0], [0, -21.0, 41.0], [0, 0, 1.0], [0, 0, 101.0]):
        assert np.any(N.T @ np.array(f_bad) > b + 1e-12)
    np.testing.assert_allclose(b, [0, 0, 0, 0, -2.0, 100.0])


def test_tangent_basis_orthonormal_for_slanted_normal():
    n, o, t = tangent_basis([0.2, -0.3, 1.0])
    M = np.column_stack([n, o, t])
    np.testing.assert_allclose(M.T @ M, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(np.cross(o, t), n, atol=1e-12)


def test_swing_foot_bounds_force_zero():
    N, b = friction_pyramid(0.5, (0, 0, 1), 0.0, 0.0)
    # With f^L = f^U = 0 the pyramid collapses to the origin.
    for f in ([0, 0, 1e-3], [1e-3, 0, 0], [0, -1e-3, 0]):
        assert np.any(N.T @ np.array(f) > b)
    assert np.all(N.T @ np.zeros(3) <= b)


def test_violation_measure():
    forces = np.array([[[10.0, 0, 30.0], [0, 0, 0]], [[16.0, 0, 30.0], [0, 1.0, 0]]])
    contact = np.array([[True, False], [True, False]])
    assert friction_violation(forces[:1], contact[:1], 0.5) == 0.0
    assert friction_violation(forces, contact, 0.5) == pytest.approx(1.0)


@pytest.mark.parametrize("kwargs", [dict(mu=-0.1), dict(mu=0.5, f_min=-1.0),
                                    dict(mu=0.5, f_min=5.0, f_max=1.0),
                                    dict(mu=0.5, normal=(0, 0, 0))])
def test_bad_arguments(kwargs):
    with pytest.raises(ValueError):
        friction_pyramid(**kwargs)
