"""The sensor noise models (core/sensor_noise.py, seeded): mean and spread of each error
term, quantization, motion-capture dropouts."""

import math

import numpy as np
import pytest

from drake_qmpc.core.jit import COMPILED
from drake_qmpc.core.sensor_noise import (
    SAMPLES_PER_BLOCK,
    STREAM_MOCAP,
    encoder_noise_rows,
    encoder_sample,
    imu_bias,
    imu_noise_rows,
    imu_sample,
    mocap_capture,
    mocap_constants,
    mocap_tick_kernel,
    quantize,
    standard_normals,
    torque_noise_rows,
    torque_sample,
)
from drake_qmpc.core.sensors import (
    EncoderConfig,
    ImuConfig,
    MocapConfig,
    SensorsConfig,
    TorqueSensorConfig,
)

N = 4000


def _imu_run(cfg, seed=3, n=N):
    a, g, biases = [], [], []
    for k in range(n):
        acc, gyr = imu_sample(np.zeros(3), np.zeros(3), cfg, seed, k)
        a.append(acc)
        g.append(gyr)
        biases.append(imu_bias(cfg, seed, k))
    return np.array(a), np.array(g), np.array(biases)


def test_imu_white_noise_has_the_datasheet_spread_and_the_constant_bias_as_mean():
    cfg = ImuConfig(accel_bias_random_walk=0.0, gyro_bias_random_walk=0.0)
    a, g, _ = _imu_run(cfg)
    # sigma = N sqrt(rate): BMI088 at 500 Hz, ~0.038 m/s^2 and ~0.0055 rad/s.
    sa = cfg.accel_noise_density * math.sqrt(cfg.rate_hz)
    sg = cfg.gyro_noise_density * math.sqrt(cfg.rate_hz)
    assert sa == pytest.approx(0.0384, rel=0.01)
    np.testing.assert_allclose(a.std(axis=0), sa, rtol=0.05)
    np.testing.assert_allclose(g.std(axis=0), sg, rtol=0.05)
    # the mean is the constant bias, within 4 standard errors
    np.testing.assert_allclose(a.mean(axis=0), cfg.accel_bias, atol=4 * sa / math.sqrt(N))
    np.testing.assert_allclose(g.mean(axis=0), cfg.gyro_bias, atol=4 * sg / math.sqrt(N))


def test_imu_bias_random_walk_grows_as_sqrt_time():
    cfg = ImuConfig(accel_noise_density=0.0, gyro_noise_density=0.0,
                    accel_bias_random_walk=0.01, gyro_bias_random_walk=0.001)
    ends = []
    for seed in range(40):  # 40 walks of 1 s: Var b(T) = K^2 T
        _, _, b = _imu_run(cfg, seed=seed, n=500)
        ends.append(b[-1])
    ends = np.array(ends) - np.concatenate([cfg.accel_bias, cfg.gyro_bias])
    T = 500 / cfg.rate_hz
    assert np.std(ends[:, :3]) == pytest.approx(0.01 * math.sqrt(T), rel=0.25)
    assert np.std(ends[:, 3:]) == pytest.approx(0.001 * math.sqrt(T), rel=0.25)
    # the walk is continuous across the memo's blocks of 256 samples: steps stay small
    _, _, b = _imu_run(cfg, seed=0, n=600)
    assert np.max(np.abs(np.diff(b[:, 0]))) < 6 * 0.01 * math.sqrt(cfg.period)


def test_imu_noise_is_reproducible_and_differs_between_seeds():
    cfg = ImuConfig()
    a1, _, _ = _imu_run(cfg, seed=1, n=10)
    a2, _, _ = _imu_run(cfg, seed=1, n=10)
    a3, _, _ = _imu_run(cfg, seed=2, n=10)
    assert np.array_equal(a1, a2) and not np.allclose(a1, a3)


def test_encoders_quantize_to_the_count_and_add_noise():
    lsb = 2 * math.pi / 16384
    q = np.linspace(-1.0, 1.0, 12)
    qq = quantize(q, 16384)
    assert np.all(np.abs(qq - q) <= lsb / 2 + 1e-15)
    assert np.allclose(np.round(qq / lsb), qq / lsb)
    assert np.array_equal(quantize(q, 0), q)
    cfg = EncoderConfig(counts_per_rev=0, position_noise=0.001, velocity_noise=0.05)
    samples = np.array([np.concatenate(encoder_sample(q, np.ones(12), cfg, 0, k))
                        for k in range(N // 4)])
    np.testing.assert_allclose(samples[:, :12].std(axis=0).mean(), 0.001, rtol=0.05)
    np.testing.assert_allclose(samples[:, 12:].mean(), 1.0, atol=0.005)
    np.testing.assert_allclose(samples[:, 12:].std(axis=0).mean(), 0.05, rtol=0.05)


def test_torque_noise_mean_and_spread():
    cfg = TorqueSensorConfig(noise=0.2, bias=0.05)
    tau = np.array([torque_sample(np.full(12, 3.0), cfg, 5, k) for k in range(N // 4)])
    assert tau.mean() == pytest.approx(3.05, abs=0.01)
    assert tau.std(axis=0).mean() == pytest.approx(0.2, rel=0.05)


def test_mocap_noise_and_dropouts():
    cfg = MocapConfig(dropout_probability=0.02, dropout_duration_s=0.05)  # 6 captures
    left, valid, poses = 0, [], []
    for k in range(N):
        pose, ok, left = mocap_capture([1.0, 2.0, 0.3], [1, 0, 0, 0], cfg, 0, k, left)
        valid.append(ok)
        poses.append(pose)
    valid, poses = np.array(valid), np.array(poses)
    # outside a dropout, a capture starts one of 6 captures with p = 0.02
    expected = 0.98 / (0.98 + 0.02 * 6)
    assert valid.mean() == pytest.approx(expected, abs=0.02)
    runs = np.diff(np.flatnonzero(np.diff(np.r_[1, valid.astype(int), 1]) != 0))[::2]
    assert len(runs) > 10 and np.all(runs % 6 == 0)  # dropouts of 6 (back to back: 12)
    np.testing.assert_allclose(poses[:, :3].mean(axis=0), [1, 2, 0.3], atol=5e-5)
    assert poses[:, :3].std(axis=0).mean() == pytest.approx(cfg.position_noise, rel=0.05)
    # orientation noise: 2 |vec(q)| ~ the rotation angle, per axis std ~ orientation_noise
    assert (2 * poses[:, 4:7]).std(axis=0).mean() == pytest.approx(cfg.orientation_noise,
                                                                    rel=0.05)


def test_motion_capture_tick_kernel_compiled_is_its_python_source():
    # 120 Hz captures at 1 ms steps, 5 ms latency, frequent dropouts: the
    # compiled kernel and its plain-Python source give the same states bit for bit.
    cfg = MocapConfig(dropout_probability=0.05, dropout_duration_s=0.02)
    step, T, lat, n = 0.001, cfg.period, cfg.latency_s, 4
    states = []
    for kernel in (mocap_tick_kernel, getattr(mocap_tick_kernel, "py_func", None)):
        if kernel is None:
            continue
        s = np.zeros(8 + 9 * n + 3)
        rng = np.random.default_rng(1)
        history = []
        for n_t in range(2000):
            t = n_t * step
            k0 = max(0, math.ceil(n_t * step / T - 1e-9) - 1)
            normals = np.array([standard_normals(0, STREAM_MOCAP, k, 7)
                                for k in range(k0, k0 + 3)])
            kernel(s, t, n_t, step, T, lat, n, rng.normal(size=7), k0, normals,
                   *mocap_constants(cfg))
            history.append(s.copy())
        states.append(np.array(history))
    if COMPILED:
        np.testing.assert_array_equal(states[0], states[1])
    released = states[0][:, 7]
    assert 0.5 < released.mean() < 1.0  # dropouts happened, most captures are valid


# Samples recorded at main ecb4d56 (seed 3, the default sensors, a torque bias of 0.05):
# k -> accel, gyro, joint_q[4], joint_v[7], joint_tau[10] for the true signals below. A
# change of the noise (its streams, its order of operations) fails here.
RECORDED = {
    0: ([0.09778815301552164, -0.25209587888975515, 9.840562771290134],
        [0.0031363707607605686, 0.020029658777785266, -0.04094511426383482],
        -0.2726650850466727, 0.5507551431969189, 4.199013640534168),
    1: ([0.16389026906479315, -0.26847821241743497, 9.79785845938158],
        [0.0022023860306980766, 0.024017325981250073, -0.0362236422634241],
        -0.2726650850466727, 0.5253610772850453, 4.031910589098423),
    255: ([0.12429648321391991, -0.24742843821558694, 9.868284982376105],
          [0.011930008223631043, 0.020439129914287684, -0.02655687244416652],
          -0.2722815898497013, 0.5263727702689431, 4.189923051433231),
    256: ([0.1496097517400929, -0.2513485130578347, 9.849857844399216],
          [0.010804341657808024, 0.015785968698636584, -0.0363149710488476],
          -0.2726650850466727, 0.5845352570970737, 4.011355440457302),
    1000: ([0.11060625140962958, -0.27959153190105634, 9.854481589326005],
           [0.006634191636574518, 0.01631005567834098, -0.03698951046052899],
           -0.2726650850466727, 0.5663317849346188, 4.008994333487826),
}


@pytest.mark.parametrize("k", sorted(RECORDED))
def test_sensor_samples_match_the_recorded_values(k):
    cfg = SensorsConfig(seed=3)
    cfg.torque.bias = 0.05
    q, v, tau = np.linspace(-1, 1, 12), np.linspace(-2, 2, 12), np.linspace(-5, 5, 12)
    accel, gyro = imu_sample(np.array([0.1, -0.2, 9.8]), np.array([0.01, 0.02, -0.03]),
                             cfg.imu, 3, k)
    qq, vv = encoder_sample(q, v, cfg.encoders, 3, k)
    tt = torque_sample(tau, cfg.torque, 3, k)
    a, g, q4, v7, t10 = RECORDED[k]
    np.testing.assert_allclose(accel, a, rtol=0, atol=1e-12)
    np.testing.assert_allclose(gyro, g, rtol=0, atol=1e-12)
    np.testing.assert_allclose([qq[4], vv[7], tt[10]], [q4, v7, t10], rtol=0, atol=1e-12)


@pytest.mark.parametrize("block", [0, 3])
def test_noise_rows_of_a_block_are_the_samples_noise(block):
    """The blocks of noise rows the sensor systems add (in C++) give the samples of
    imu_sample / encoder_sample / torque_sample bit for bit."""
    cfg = SensorsConfig(seed=4)
    cfg.torque.bias = -0.02
    walk, white = imu_noise_rows(cfg.imu, 4, block)
    enc_q, enc_v = encoder_noise_rows(cfg.encoders, 4, block, 12)
    tau_n = torque_noise_rows(cfg.torque, 4, block, 12)
    constant = np.concatenate([cfg.imu.accel_bias, cfg.imu.gyro_bias])
    rng = np.random.default_rng(1)
    for i in (0, 1, 100, SAMPLES_PER_BLOCK - 1):
        k = block * SAMPLES_PER_BLOCK + i
        u, q, v, tau = rng.normal(size=6), rng.normal(size=12), rng.normal(size=12), \
            rng.normal(size=12)
        accel, gyro = imu_sample(u[:3], u[3:], cfg.imu, 4, k)
        assert np.array_equal(np.concatenate([accel, gyro]),
                              ((u + constant) + walk[i]) + white[i])
        qq, vv = encoder_sample(q, v, cfg.encoders, 4, k)
        assert np.array_equal(qq, quantize(q + enc_q[i], cfg.encoders.counts_per_rev))
        assert np.array_equal(vv, v + enc_v[i])
        assert np.array_equal(torque_sample(tau, cfg.torque, 4, k),
                              (tau + cfg.torque.bias) + tau_n[i])
