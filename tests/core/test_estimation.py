"""The estimator's math (core/estimation.py)."""

import math

import numpy as np
import pytest

from drake_qmpc.core.estimation import (
    TruthEstimatorNoise,
    filtered_estimate,
    low_pass_gain,
    perturbed_measurement,
)
from drake_qmpc.core.layout import STATE


def state(rng):
    x = rng.normal(size=STATE.size)
    x[STATE.quat] = [1.0, 0.0, 0.0, 0.0]
    return x


def test_low_pass_gain():
    assert low_pass_gain(0.0, 0.002) == 1.0
    alpha = low_pass_gain(60.0, 0.002)
    # Step response: after n samples 1 - (1 - alpha)^n = 1 - exp(-2 pi fc n T).
    assert (1 - alpha) ** 10 == pytest.approx(math.exp(-2 * math.pi * 60 * 0.02))


def test_filter_passes_the_pose_and_filters_the_velocities():
    rng = np.random.default_rng(0)
    prev, meas = state(rng), state(rng)
    x = filtered_estimate(prev, meas, 0.25)
    pose = slice(0, STATE.w.start)
    np.testing.assert_array_equal(x[pose], meas[pose])
    vel = slice(STATE.w.start, STATE.size)
    np.testing.assert_allclose(x[vel], prev[vel] + 0.25 * (meas[vel] - prev[vel]))


def test_a_nonfinite_measurement_keeps_the_previous_estimate():
    rng = np.random.default_rng(1)
    prev, meas = state(rng), state(rng)
    meas[STATE.p.start] = np.nan
    np.testing.assert_array_equal(filtered_estimate(prev, meas, 0.5), prev)
    prev[0] = np.inf  # nothing good to keep: the measurement passes (the system guards)
    assert np.isnan(filtered_estimate(prev, meas, 0.5)[STATE.p.start])


def test_noise_is_seeded_by_sample_and_biases_are_applied():
    rng = np.random.default_rng(2)
    x = state(rng)
    noise = TruthEstimatorNoise(position=0.01, joint_velocity=0.1, position_bias=[0.1, 0.0, 0.0],
                        seed=7)
    a, b = perturbed_measurement(x, noise, 5), perturbed_measurement(x, noise, 5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, perturbed_measurement(x, noise, 6))
    assert abs(np.mean([perturbed_measurement(x, noise, k)[STATE.p.start] - x[STATE.p.start]
                        for k in range(200)]) - 0.1) < 0.005
    np.testing.assert_array_equal(a[STATE.v], x[STATE.v])  # no linear velocity noise asked
    assert np.linalg.norm(a[STATE.quat]) == pytest.approx(1.0)
