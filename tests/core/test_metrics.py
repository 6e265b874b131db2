"""Tests of the run metrics on synthetic logs whose answers are known in closed form."""

from __future__ import annotations

import json

import numpy as np
import pytest

from drake_qmpc.core.metrics import (
    TRACKED_COORDINATES,
    new_solve_rows,
    resample,
    rpy_of_quaternions,
    solve_time_stats,
    tracking_errors,
)


def _log(n: int = 2001, duration: float = 4.0):
    t = np.linspace(0.0, duration, n)
    ref_p = np.column_stack([0.5 * t, np.sin(t), np.full(n, 0.3)])
    ref_rpy = np.column_stack([0.1 * np.sin(t), 0.2 * np.cos(t), 0.7 * t])
    return t, ref_p, ref_rpy


# -------------------------------------------------------------------- tracking_errors


def test_constant_offset_in_x():
    t, p_ref, rpy_ref = _log()
    p = p_ref + [0.1, 0.0, 0.0]
    e = tracking_errors(t, p, rpy_ref.copy(), p_ref, rpy_ref)
    assert list(e) == list(TRACKED_COORDINATES)
    assert e["x"]["max"] == pytest.approx(0.1, abs=1e-12)
    assert e["x"]["mean"] == pytest.approx(0.1, abs=1e-12)
    for key in ("y", "z", "roll", "pitch", "yaw"):
        assert e[key] == {"max": 0.0, "mean": 0.0}


def test_sine_error_mean_is_two_over_pi_amplitude():
    # Two whole periods of a 2 s sine: mean |A sin| = 2 A / pi, max = A.
    t, p_ref, rpy_ref = _log(n=4001, duration=4.0)
    amp_y, amp_pitch = 0.05, 0.2
    p = p_ref.copy()
    p[:, 1] += amp_y * np.sin(np.pi * t)
    rpy = rpy_ref.copy()
    rpy[:, 1] -= amp_pitch * np.sin(np.pi * t)
    e = tracking_errors(t, p, rpy, p_ref, rpy_ref)
    assert e["y"]["mean"] == pytest.approx(2 * amp_y / np.pi, rel=1e-5)
    assert e["y"]["max"] == pytest.approx(amp_y, rel=1e-9)
    assert e["pitch"]["mean"] == pytest.approx(2 * amp_pitch / np.pi, rel=1e-5)
    assert e["x"]["max"] == 0.0


def test_mean_is_time_weighted():
    # Error 1 for 1 s sampled densely, then 0 for 9 s sampled sparsely: mean ~ 0.1, not ~ 0.9.
    t = np.concatenate([np.linspace(0.0, 1.0, 101), np.linspace(2.0, 10.0, 5)])
    err = np.where(t <= 1.0, 1.0, 0.0)
    z = np.zeros((t.size, 3))
    p = np.column_stack([err, np.zeros_like(t), np.zeros_like(t)])
    e = tracking_errors(t, p, z, z, z)
    # Trapezoid: 1 s at 1, a 1 s ramp 1 -> 0 (area 0.5), then 0: (1 + 0.5) / 10.
    assert e["x"]["mean"] == pytest.approx(0.15, abs=1e-12)


def test_angle_errors_are_wrapped():
    n = 11
    t = np.linspace(0.0, 1.0, n)
    z = np.zeros((n, 3))
    rpy_ref = np.tile([0.0, 0.0, 3.1], (n, 1))
    rpy = np.tile([2 * np.pi + 0.01, -0.02, -3.1], (n, 1))
    e = tracking_errors(t, z, rpy, z, rpy_ref)
    assert e["yaw"]["max"] == pytest.approx(2 * np.pi - 6.2, abs=1e-12)  # 0.0832, not 6.2
    assert e["yaw"]["mean"] == pytest.approx(2 * np.pi - 6.2, abs=1e-12)
    assert e["roll"]["max"] == pytest.approx(0.01, abs=1e-12)
    assert e["pitch"]["max"] == pytest.approx(0.02, abs=1e-12)


def test_tracking_errors_single_sample_and_bad_input():
    z = np.zeros((1, 3))
    e = tracking_errors(np.array([0.0]), z + [0.0, 0.0, 0.2], z, z, z)
    assert e["z"] == {"max": pytest.approx(0.2), "mean": pytest.approx(0.2)}
    with pytest.raises(ValueError, match="empty"):
        tracking_errors(
            np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
        )
    with pytest.raises(ValueError, match="p_ref"):
        tracking_errors(
            np.zeros(2), np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((2, 3))
        )
    with pytest.raises(ValueError, match="nondecreasing"):
        tracking_errors(np.array([1.0, 0.0]), *(np.zeros((2, 3)),) * 4)


def test_tracking_errors_are_json_plain_floats():
    t, p_ref, rpy_ref = _log(n=101)
    e = tracking_errors(t, p_ref + 0.01, rpy_ref - 0.02, p_ref, rpy_ref)
    assert all(type(v) is float for d in e.values() for v in d.values())
    assert json.loads(json.dumps(e)) == e


# -------------------------------------------------------------------- rpy, resample


def _quat_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions [w, x, y, z]."""
    aw, av, bw, bv = a[0], a[1:], b[0], b[1:]
    return np.concatenate([[aw * bw - av @ bv], aw * bv + bw * av + np.cross(av, bv)])


def _axis_quat(axis: int, angle: float) -> np.ndarray:
    q = np.zeros(4)
    q[0], q[1 + axis] = np.cos(angle / 2), np.sin(angle / 2)
    return q


def test_rpy_of_quaternions_inverts_z_y_x_rotations():
    # R = Rz(yaw) Ry(pitch) Rx(roll), composed as quaternion products (an independent path).
    rng = np.random.default_rng(4)
    rpy = np.column_stack([rng.uniform(-3.0, 3.0, 50), rng.uniform(-1.5, 1.5, 50),
                           rng.uniform(-3.1, 3.1, 50)])
    quats = np.array([
        _quat_product(_quat_product(_axis_quat(2, y), _axis_quat(1, p)), _axis_quat(0, r))
        for r, p, y in rpy
    ])
    quats[::2] *= -1.0  # q and -q are one rotation
    quats[1::3] *= 2.5  # not unit
    np.testing.assert_allclose(rpy_of_quaternions(quats), rpy, atol=1e-10)
    assert rpy_of_quaternions(np.zeros((0, 4))).shape == (0, 3)
    with pytest.raises(ValueError, match="quat_wxyz"):
        rpy_of_quaternions(np.zeros((3, 3)))


def test_resample_interpolates_and_holds_the_ends():
    t_src = np.array([0.0, 1.0, 2.0])
    x_src = np.array([[0.0, 10.0], [1.0, 20.0], [4.0, 0.0]])
    assert resample(t_src, t_src, x_src) is x_src  # same times: no interpolation
    out = resample(np.array([-1.0, 0.5, 1.5, 3.0]), t_src, x_src)
    np.testing.assert_allclose(out, [[0.0, 10.0], [0.5, 15.0], [2.5, 10.0], [4.0, 0.0]])
    with pytest.raises(ValueError, match="x_src"):
        resample(t_src, t_src, x_src[:2])


def test_new_solve_rows_counts_each_solve_once():
    # Before the first solve, one solve, sampled again, two more, a count that stays.
    n_solves = np.array([0, 1, 1, 2, 3, 3])
    np.testing.assert_array_equal(new_solve_rows(n_solves),
                                  [False, True, False, True, True, False])
    assert new_solve_rows(np.zeros(0)).shape == (0,)


# ------------------------------------------------------------------- solve_time_stats


def test_solve_time_stats_known_set():
    # 1, 2, ..., 100 microseconds: numpy's linear percentiles are 50.5 us and 99.01 us.
    times = np.arange(1, 101) / 1e6  # the last one is exactly the double 1e-4
    stats = solve_time_stats(np.random.default_rng(0).permutation(times), fallbacks=3)
    assert set(stats) == {
        "solves",
        "mean_ms",
        "p50_ms",
        "p99_ms",
        "max_ms",
        "frac_under_0_1ms",
        "fallbacks",
    }
    assert stats["solves"] == 100 and stats["fallbacks"] == 3
    assert stats["mean_ms"] == pytest.approx(0.0505, abs=1e-12)
    assert stats["p50_ms"] == pytest.approx(0.0505, abs=1e-12)
    assert stats["p99_ms"] == pytest.approx(0.09901, abs=1e-12)
    assert stats["max_ms"] == pytest.approx(0.1, abs=1e-12)
    # Strictly below 0.1 ms: 99 of 100 (the 100 us solve is not "less than 0.1 ms").
    assert stats["frac_under_0_1ms"] == pytest.approx(0.99, abs=1e-12)
    assert type(stats["mean_ms"]) is float and type(stats["solves"]) is int
    assert json.loads(json.dumps(stats)) == stats


def test_solve_time_stats_paper_like_fraction():
    # The paper's 1859 of 2225 solves below 0.1 ms: 83.5 %.
    times = np.concatenate([np.full(1859, 0.08e-3), np.full(2225 - 1859, 0.15e-3)])
    stats = solve_time_stats(times, fallbacks=0)
    assert stats["frac_under_0_1ms"] == pytest.approx(1859 / 2225)
    assert stats["max_ms"] == pytest.approx(0.15)


def test_solve_time_stats_empty_and_invalid():
    stats = solve_time_stats(np.array([]), fallbacks=0)
    assert stats == {
        "solves": 0,
        "mean_ms": None,
        "p50_ms": None,
        "p99_ms": None,
        "max_ms": None,
        "frac_under_0_1ms": None,
        "fallbacks": 0,
    }
    assert solve_time_stats([], fallbacks=2)["fallbacks"] == 2
    json.dumps(stats)
    with pytest.raises(ValueError):
        solve_time_stats(np.array([1e-4, -1e-5]), fallbacks=0)
    with pytest.raises(ValueError):
        solve_time_stats(np.array([np.nan]), fallbacks=0)
    with pytest.raises(ValueError, match="fallbacks"):
        solve_time_stats(np.array([1e-4]), fallbacks=-1)
