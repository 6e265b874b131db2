"""Tests of the stored body reference: interpolation, holding, unwrapping, the grid sampler."""

from __future__ import annotations

import numpy as np
import pytest

from drake_qmpc.core import so3
from drake_qmpc.core.body_reference import BodyReference, GridSampler
from drake_qmpc.core.experiments import stand_attitude, trot_circle_attitude

H0 = 0.30


def test_eval_matches_eval_many_and_so3():
    ref = stand_attitude()
    times = np.array([0.0, 3.2117, 12.5, 20.0004, 30.1, ref.duration])
    many = ref.eval_many(times)
    assert many.p_WC.shape == (6, 3) and many.R_WB.shape == (6, 3, 3)
    for k, tk in enumerate(times):
        one = ref.eval(tk)
        assert one.p_WC.shape == (3,) and one.R_WB.shape == (3, 3)
        np.testing.assert_allclose(one.rpy, many.rpy[k], atol=1e-15)
        np.testing.assert_allclose(one.R_WB, so3.rpy_to_rotation(one.rpy), atol=1e-14)
        np.testing.assert_allclose(
            one.w_WB_W, so3.rpy_rates_to_angular_velocity(one.rpy, one.rpy_dot), atol=1e-14
        )


def test_linear_interpolation_between_grid_points():
    t = np.linspace(0.0, 1.0, 11)
    p = np.column_stack([t**2, np.zeros_like(t), np.ones_like(t)])
    ref = BodyReference(t, p, np.zeros((11, 3)), np.zeros((11, 3)), np.zeros((11, 3)))
    # Halfway between 0.3 and 0.4: the mean of 0.09 and 0.16, not 0.35^2.
    assert ref.eval(0.35).p_WC[0] == pytest.approx(0.125, abs=1e-12)


def test_holds_final_and_initial_pose_with_zero_velocity():
    ref = trot_circle_attitude()
    last = ref.eval(ref.duration)
    probe = ref.eval_many(np.array([-1.0, ref.duration + 0.5, ref.duration + 100.0]))
    np.testing.assert_allclose(probe.p_WC[1:], np.tile(last.p_WC, (2, 1)), atol=1e-15)
    np.testing.assert_allclose(probe.rpy[1:], np.tile(last.rpy, (2, 1)), atol=1e-15)
    for field in (probe.v_WC, probe.rpy_dot, probe.w_WB_W):
        assert np.all(field == 0.0)
    np.testing.assert_allclose(probe.p_WC[0], [0.0, 0.0, H0])


def test_velocity_is_zeroed_outside_even_if_the_samples_move():
    t = np.linspace(0.0, 1.0, 11)
    ones = np.ones((11, 3))
    ref = BodyReference(t, ones * t[:, None], ones, ones * t[:, None], ones)
    s = ref.eval_many(np.array([1.0, -0.1, 1.2]))  # at the end, before, after
    assert np.all(s.v_WC[0] == 1.0) and np.all(s.rpy_dot[0] == 1.0)
    assert np.all(s.v_WC[1:] == 0.0) and np.all(s.rpy_dot[1:] == 0.0)
    assert np.all(s.w_WB_W[1:] == 0.0)
    np.testing.assert_allclose(s.p_WC[1:], [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    np.testing.assert_allclose(s.rpy[1:], [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])


def test_yaw_is_unwrapped_at_construction():
    t = np.linspace(0.0, 1.0, 101)
    yaw = 4.0 * t  # goes past pi
    rpy = np.column_stack([np.zeros_like(t), np.zeros_like(t), so3.wrap_angle(yaw)])
    z = np.zeros((101, 3))
    ref = BodyReference(t, z, z, rpy, z)
    np.testing.assert_allclose(ref.eval_many(t).rpy[:, 2], yaw, atol=1e-12)
    # Interpolating across the former wrap point stays near 3.9, not near 0.
    assert ref.eval(0.975).rpy[2] == pytest.approx(3.9, abs=1e-12)


def test_constructor_rejects_bad_grids():
    z = np.zeros((5, 3))
    with pytest.raises(ValueError, match="uniformly"):
        BodyReference(np.array([0.0, 0.1, 0.3, 0.4, 0.5]), z, z, z, z)
    with pytest.raises(ValueError, match="shape"):
        BodyReference(np.linspace(0, 1, 5), np.zeros((4, 3)), z, z, z)


def test_grid_sampler_reads_the_reference_on_and_off_its_grid():
    ref = trot_circle_attitude()
    grid = GridSampler(ref, 0.002, window=50)
    cols = GridSampler.COLUMNS

    def rows_of(times):
        s = ref.eval_many(np.asarray(times, dtype=float))
        return np.hstack([s.p_WC, s.v_WC, s.rpy, s.rpy_dot, s.w_WB_W, s.R_WB.reshape(-1, 9)])

    # Horizons longer than the window, past the end; ticks of a clock that accumulates
    # rounding (0.01 * n is not exactly n * 0.002 * 5); uneven, decreasing and off-grid times.
    for times in (1.3 + 0.05 * np.arange(11), 0.01 * np.arange(0, 200, 7),
                  ref.duration - 0.1 + 0.05 * np.arange(6), [0.0, 0.004, 0.01],
                  [0.4, 0.2], [0.0013, 2.7771, -0.5]):
        np.testing.assert_allclose(grid.rows(times), rows_of(times), rtol=1e-12, atol=1e-12)
        for t in np.atleast_1d(times):
            np.testing.assert_allclose(grid.row(float(t)), rows_of([t])[0], rtol=1e-12,
                                       atol=1e-12)
    R = grid.row(3.0)[cols["R_WB"]].reshape(3, 3)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    # A controller's reads (ticks, then a horizon from each 10 ms) resample rarely.
    grid = GridSampler(ref, 0.002, window=500)
    for k in range(1000):
        t = 0.002 * k
        grid.row(t)
        if k % 5 == 0:
            grid.rows(t + 0.05 * np.arange(11))
    assert grid.windows_sampled <= 5
