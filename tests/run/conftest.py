"""Shared fixtures of the run tests: synthetic logs whose errors are known in closed form."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw

#: Sample times of the synthetic body logs [s].
T = np.linspace(0.0, 1.0, 101)


def _plant_state(p: np.ndarray, rpy: np.ndarray) -> np.ndarray:
    """(N, 37) plant states with base position p and orientation rpy (Drake's quaternion)."""
    x = np.zeros((p.shape[0], 37))
    for k in range(p.shape[0]):
        x[k, 0:4] = RollPitchYaw(rpy[k]).ToQuaternion().wxyz()
    x[:, 4:7] = p
    return x


def make_synthetic_logs() -> dict:
    """Body reference, true state and estimate with known errors, and a solve_info log.

    True state - reference: x +0.02 (constant), y 0.1 t (ramp: max 0.1, time mean 0.05),
    z 0, roll +-0.01 alternating, pitch 0, yaw +0.03 with the reference yaw passing through
    pi (2.5 -> 4.0 rad) and the measured yaws wrapped (a wrapping jump of 2 pi, not an error).
    Estimate - reference: x +0.05, z -0.004, everything else as the true state; so each
    source can be told apart by x.
    """
    n = T.size
    ref = np.zeros((n, 12))
    ref[:, 0] = 0.5 * T
    ref[:, 2] = 0.3
    ref[:, 5] = 2.5 + 1.5 * T  # unwrapped yaw: 2.5 -> 4.0 rad, crossing pi
    true = ref.copy()
    true[:, 0] += 0.02
    true[:, 1] += 0.1 * T
    true[:, 3] += 0.01 * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    true[:, 5] = (ref[:, 5] + 0.03 + np.pi) % (2 * np.pi) - np.pi
    assert true[:, 5].min() < 0  # the measured yaw really wraps
    est = true.copy()
    est[:, 0] = ref[:, 0] + 0.05
    est[:, 2] = ref[:, 2] - 0.004

    # solve_info: a pre-solve row of zeros at t = 0, then 5 solves, one logged twice (the
    # count did not go up: not a new solve), one a fallback.
    times_s = [0.05e-3, 0.2e-3, 0.08e-3, 1.0e-3, 0.5e-3]
    rows = [np.zeros(10)]
    for k, ts in enumerate(times_s):
        row = np.zeros(10)
        row[0], row[1], row[4], row[5] = ts, float(k == 3), k + 1, float(k >= 3)
        row[6:10] = 1.0
        rows.append(row)
        if k == 1:
            rows.append(row.copy())  # sampled again before the next solve
    info = np.array(rows)
    t_info = 0.01 * np.arange(info.shape[0])
    forces = np.zeros((info.shape[0], 12))
    forces[:, 2::3] = 30.0 + np.arange(4)  # f_z of FL, FR, RL, RR: 30, 31, 32, 33 N
    return {
        "plant_state": {"t": T.copy(), "x": _plant_state(true[:, 0:3], true[:, 3:6])},
        "body_state": {"t": T.copy(), "x": est},
        "body_reference": {"t": T.copy(), "x": ref},
        "solve_info": {"t": t_info, "x": info},
        "contact_forces": {"t": t_info, "x": forces},
        "torque_info": {"t": T.copy(), "x": np.column_stack([np.full(n, 3.0), np.zeros(n)])},
    }


@pytest.fixture
def synthetic_logs() -> dict:
    return make_synthetic_logs()
