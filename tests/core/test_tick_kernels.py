"""The compiled 500 Hz and 100 Hz tick kernels against their plain-Python source.

Each kernel of the control loop's ticks (the torques of Eqs. (6)-(8), the leg reference,
the truth estimator's filter and feet, the lift-off bookkeeping, the footholds over the
horizon) is one source that numba compiles (drake_qmpc.core.jit). Here the compiled
kernel and its ``py_func`` run on the same random inputs, stance and swing, finite and
not: their outputs agree to rounding (bit for bit on this machine, where the closed
loops' logs are unchanged by the compilation). Without numba both are the same function.
"""

import numpy as np
import pytest

from drake_qmpc.core import estimation, foothold, leg_reference, motion, torques
from drake_qmpc.core.layout import LEG_REFERENCE
from drake_qmpc.core.torques import TorqueGains, TorqueLaw
from drake_qmpc.robots.loading import LoadQuadrupedModel
from drake_qmpc.robots.spec import load_robot_spec


def both(module, name):
    """(compiled, plain) of the kernel ``name`` of ``module``."""
    kernel = getattr(module, name)
    return kernel, getattr(kernel, "py_func", kernel)


@pytest.fixture(scope="module")
def model():
    return LoadQuadrupedModel(load_robot_spec("table1"))


def random_state(model, rng):
    L = model.state_layout
    x = np.zeros(L.size)
    q = rng.normal(size=4)
    x[L.quat] = q / np.linalg.norm(q) * rng.uniform(0.9, 1.1)
    x[L.p] = [rng.normal(), rng.normal(), rng.uniform(0.2, 0.4)]
    x[L.q] = np.tile([0.0, 0.8, -1.6], 4) + 0.3 * rng.normal(size=12)
    x[L.w], x[L.v], x[L.qd] = rng.normal(size=3), rng.normal(size=3), rng.normal(size=12)
    return x


def assert_same(a, b):
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("gravity_compensation", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_torque_tick(model, seed, gravity_compensation):
    rng = np.random.default_rng(seed)
    gains = TorqueGains(kp_stance=[5.0, 5.0, 5.0], kp_swing=[20.0, 20.0, 20.0],
                        gravity_compensation=gravity_compensation)
    law = TorqueLaw(gains, model.geometry, model.state_layout, model.effort_limits,
                    model.leg_inertia)
    x = random_state(model, rng)
    ref = rng.normal(size=LEG_REFERENCE.size)
    ref[LEG_REFERENCE.stance] = rng.integers(0, 2, size=4)
    forces = 50.0 * rng.normal(size=12)
    if seed == 3:  # a non-finite input: the held command, or damping before one
        forces[4] = np.nan
    compiled, plain = both(torques, "_torque_tick")
    args = (x, ref, forces, law._quat, law._q, law._qd, law._gains, law._fk, law._grav,
            law._g_W, law._limits, rng.normal(size=12), seed % 2 == 0, law._damping)
    out_c, out_p = np.empty(12), np.empty(12)
    assert compiled(*args, out_c) == plain(*args, out_p)
    assert_same(out_c, out_p)
    assert np.all(np.abs(out_c) <= law._limits)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # py_func on inf, seed 3
def test_leg_reference_kernel(model, seed):
    rng = np.random.default_rng(seed)
    L, g = model.state_layout, model.geometry
    x = random_state(model, rng)
    feet = rng.normal(size=(4, 3))
    lift = rng.normal(size=(4, 3))
    stance = np.array([1.0, 0.0, 0.0, 1.0]) if seed % 2 else np.ones(4)
    if seed == 3:
        x[L.p.start] = np.inf  # non-finite: the kernel says so, the planner holds the legs
    args = (x, L.quat.start, L.p.start, L.v.start, L.w.start, feet, lift, rng.normal(size=3),
            0.3, stance, rng.uniform(0.0, 0.3, 4), np.full(4, 0.25), rng.uniform(0, 1, 4),
            0.25, 0.08, np.array([0.0, 0.03, 0.0, 9.81, 0.25]),
            rng.normal(scale=0.2, size=(4, 3)), g.foot_radius, g._fk_array, g._ik_array, 1e-3)
    compiled, plain = both(leg_reference, "_leg_reference_kernel")
    out_c, out_p = np.empty(LEG_REFERENCE.size), np.empty(LEG_REFERENCE.size)
    finite = compiled(*args, out_c)
    assert finite == plain(*args, out_p) == (seed != 3)
    assert_same(out_c, out_p)


@pytest.mark.parametrize("seed", range(3))
def test_truth_tick(model, seed):
    rng = np.random.default_rng(seed)
    L, g = model.state_layout, model.geometry
    prev, meas = random_state(model, rng), random_state(model, rng)
    if seed == 2:
        meas[L.v.start] = np.nan  # kept out of the filter: the previous estimate stays
    args = (prev, meas, 0.3, L.w.start, L.quat.start, L.p.start, L.q.start, g._fk_array,
            g.foot_radius, 0.2)
    outs = []
    for kernel in both(estimation, "truth_tick"):
        x, feet, contact = np.empty(L.size), np.empty(12), np.empty(4)
        kernel(*args, x, feet, contact)
        outs.append((x, feet, contact))
    for a, b in zip(*outs):
        assert_same(a, b)
    if seed == 2:
        np.testing.assert_array_equal(outs[0][0], prev)


def test_liftoff_into():
    rng = np.random.default_rng(0)
    book, feet = rng.normal(size=16), rng.normal(size=12)
    feet[3] = np.nan  # a stance foot with no contact point keeps its lift-off point
    stance = np.array([1.0, 1.0, 0.0, 1.0])
    outs = []
    for kernel in both(motion, "_liftoff_into"):
        out = np.empty(16)
        kernel(book, stance, feet, out)
        outs.append(out)
    assert_same(*outs)
    np.testing.assert_array_equal(outs[0][4:7], feet[0:3])
    np.testing.assert_array_equal(outs[0][7:10], book[7:10])


@pytest.mark.parametrize("seed", range(3))
def test_horizon_footholds_kernel(seed):
    rng = np.random.default_rng(seed)
    K = 10
    stance = (rng.uniform(size=(K, 4)) < 0.6).astype(float)
    times = 1.0 + 0.05 * np.arange(K)
    args = (1.0, 0.05, rng.normal(size=(4, 3)), rng.normal(size=(K, 3)),
            rng.normal(size=(K, 9)), stance, rng.uniform(0.0, 0.6, (K, 4)), times,
            rng.normal(size=3), rng.normal(size=3), 0.5, 0.25,
            np.array([0.0, 0.03, 0.1, 9.81, 0.25]), rng.normal(scale=0.2, size=(4, 3)))
    outs = []
    for kernel in both(foothold, "_horizon_footholds_kernel"):
        feet = np.empty((K, 4, 3))
        kernel(*args, feet)
        outs.append(feet)
    assert_same(*outs)


def test_perturbed_measurement_is_the_rotation_dR_R_and_the_seeded_draws(model):
    """The compiled perturbation against its definition in numpy: the stream (seed, step)
    drawn in order (orientation, position, joints, angular and linear velocity, joint
    rates), the orientation error exp(bias + sigma z) applied in world."""
    from drake_qmpc.core.estimation import TruthEstimatorNoise, perturbed_measurement
    from drake_qmpc.core.so3 import exp_so3, quat_wxyz_to_rotation, rotation_to_quat_wxyz

    L = model.state_layout
    rng = np.random.default_rng(5)
    noise = TruthEstimatorNoise(position=0.01, orientation=0.05, angular_velocity=0.1,
                                linear_velocity=0.2, joint_position=0.01, joint_velocity=0.3,
                                position_bias=[0.01, 0.0, -0.02],
                                orientation_bias=[0.0, 0.03, 0.0],
                                angular_velocity_bias=[0.1, 0.0, 0.0], seed=7)
    for step in (0, 1, 250):
        x = random_state(model, rng)
        draws = np.random.default_rng([7, step])
        want = x.copy()
        dR = exp_so3(np.array(noise.orientation_bias) + 0.05 * draws.normal(size=3))
        want[L.quat] = rotation_to_quat_wxyz(dR @ quat_wxyz_to_rotation(x[L.quat]))
        want[L.p] += np.array(noise.position_bias) + 0.01 * draws.normal(size=3)
        want[L.q] += 0.01 * draws.normal(size=12)
        want[L.w] += np.array(noise.angular_velocity_bias) + 0.1 * draws.normal(size=3)
        want[L.v] += 0.2 * draws.normal(size=3)
        want[L.qd] += 0.3 * draws.normal(size=12)
        got = perturbed_measurement(x, noise, step, L)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13)
        z = np.random.default_rng([7, step]).standard_normal(36)
        outs = []
        for kernel in both(estimation, "_perturb_into"):
            y = x.copy()
            kernel(y, z, estimation._noise_arrays(noise), L.quat.start, L.p.start, L.q.start,
                   L.w.start, L.v.start, L.qd.start, 12)
            outs.append(y)
        assert_same(*outs)
