import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_qmpc.core import so3


def random_rotations(n, seed=0):
    rng = np.random.default_rng(seed)
    return [so3.exp_so3(rng.normal(size=3)) for _ in range(n)]


def test_hat_vee_cross():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(so3.hat(a) @ b, np.cross(a, b))
    np.testing.assert_allclose(so3.vee(so3.hat(a)), a)


@pytest.mark.parametrize("angle", [0.0, 1e-10, 1e-6, 1e-3, 0.5, 2.0, np.pi - 1e-3,
                                   np.pi - 1e-7, np.pi])
def test_exp_log_roundtrip(angle):
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    theta = angle * axis
    R = so3.exp_so3(theta)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    # Compare against Drake's own axis-angle conversion.
    from pydrake.common.eigen_geometry import AngleAxis
    if angle > 0:
        np.testing.assert_allclose(R, AngleAxis(angle, axis).rotation(), atol=1e-12)
    back = so3.log_so3(R)
    if angle < np.pi - 1e-6:
        np.testing.assert_allclose(back, theta, atol=1e-9)
    else:  # at pi the sign of the axis is ambiguous
        assert np.linalg.norm(back) == pytest.approx(angle, abs=1e-6)
        np.testing.assert_allclose(so3.exp_so3(back), R, atol=1e-6)


def test_rpy_matches_drake():
    rng = np.random.default_rng(2)
    stack = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(20, 3))
    Rs = so3.rpy_to_rotation(stack)
    assert Rs.shape == (20, 3, 3)
    for rpy, R_k in zip(stack, Rs):
        R = so3.rpy_to_rotation(rpy)
        np.testing.assert_array_equal(R, R_k)  # one or a stack: the same numbers
        np.testing.assert_allclose(R, RollPitchYaw(rpy).ToRotationMatrix().matrix(), atol=1e-12)
        np.testing.assert_allclose(so3.rotation_to_rpy(R),
                                   RollPitchYaw(RotationMatrix(R)).vector(), atol=1e-9)
    np.testing.assert_allclose(so3.rpy_to_rotation([0.0, 0.0, 0.7]), so3.rot_z(0.7), atol=1e-15)
    with pytest.raises(ValueError, match="rpy"):
        so3.rpy_to_rotation(np.zeros(4))


def test_rpy_rates_to_angular_velocity_against_finite_difference():
    rpy = np.array([0.2, -0.3, 1.1])
    rates = np.array([0.5, -0.7, 0.9])
    h = 1e-6
    R0 = so3.rpy_to_rotation(rpy)
    R1 = so3.rpy_to_rotation(rpy + h * rates)
    w_fd = so3.log_so3(R1 @ R0.T) / h
    np.testing.assert_allclose(so3.rpy_rates_to_angular_velocity(rpy, rates), w_fd, atol=1e-5)
    # A stack gives the rows one by one.
    stack = np.stack([rpy, 2 * rpy, -rpy])
    w = so3.rpy_rates_to_angular_velocity(stack, np.stack([rates, rates, -rates]))
    assert w.shape == (3, 3)
    np.testing.assert_array_equal(w[2], so3.rpy_rates_to_angular_velocity(-rpy, -rates))


def test_wrap_angle():
    angles = [3 * np.pi / 2, -3 * np.pi / 2, 0.1, np.pi, -np.pi, 7.0]
    expected = [-np.pi / 2, np.pi / 2, 0.1, -np.pi, -np.pi, 7.0 - 2 * np.pi]
    np.testing.assert_allclose(so3.wrap_angle(angles), expected, atol=1e-15)
    # A float stays a float, with the same value as in an array.
    for a, e in zip(angles, so3.wrap_angle(np.array(angles))):
        w = so3.wrap_angle(a)
        assert type(w) is float and w == e


def test_log_of_a_stack_is_the_log_of_each():
    rng = np.random.default_rng(11)
    axes = rng.normal(size=(36, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    # Generic angles, the series branch near zero, and the axis branch near pi.
    angles = np.concatenate([rng.uniform(0, 3.0, 20), [0.0, 1e-9, 5e-5, 2e-4],
                             np.pi - np.array([0.0, 1e-6, 5e-4, 2e-3]),
                             rng.uniform(0, np.pi, 8)])
    R = np.array([so3.exp_so3(a * u) for a, u in zip(angles, axes)])
    stack = so3.log_so3(R)
    assert stack.shape == (36, 3) and so3.log_so3(R.reshape(4, 9, 3, 3)).shape == (4, 9, 3)
    for Rk, theta in zip(R, stack):
        np.testing.assert_array_equal(so3.log_so3(Rk), theta)
        np.testing.assert_allclose(so3.exp_so3(theta), Rk, atol=1e-7)  # ~sqrt(eps) at pi
    safe = angles < np.pi - 1e-6  # at pi the axis' sign is ambiguous
    np.testing.assert_allclose(stack[safe], (angles[:, None] * axes)[safe], atol=1e-9)
