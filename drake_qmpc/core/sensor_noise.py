"""The simulated sensors' noise (pure numpy): the samples each sensor of
:mod:`drake_qmpc.core.sensors` outputs, with the error terms of its configuration (that
module's docstring gives the models: the IMU's is Kalibr's discrete one), and the blocks
of them the sensor systems (:mod:`drake_qmpc.systems.sensors`) add.

Every random draw of sample ``k`` is a pure function of ``(seed, stream, k)``
(:func:`standard_normals`), so a run is reproducible, and two runs of one seed agree
whatever else ran before.
"""


import functools
import math
from statistics import NormalDist

import numpy as np

from drake_qmpc.core.jit import jitable, njit
from drake_qmpc.core.sensors import EncoderConfig, ImuConfig, MocapConfig, TorqueSensorConfig
from drake_qmpc.core.so3 import quat_exp, quat_mul

#: Random streams of the sensors (the second entry of a sample's seed).
STREAM_IMU, STREAM_ENCODER, STREAM_TORQUE, STREAM_MOCAP, STREAM_IMU_BIAS = 1, 2, 3, 4, 5


#: Samples per block of :func:`standard_normals`.
_BLOCK = SAMPLES_PER_BLOCK = 256


@functools.lru_cache(maxsize=64)
def _normal_block(seed: int, stream: int, block: int, width: int) -> np.ndarray:
    out = np.random.default_rng([seed, stream, block, width]).standard_normal((_BLOCK, width))
    out.setflags(write=False)
    return out


@functools.lru_cache(maxsize=64)
def _walk_block(seed: int, stream: int, block: int, width: int) -> np.ndarray:
    """Partial sums of the block's draws: row i is the sum of its rows 0..i-1."""
    n = _normal_block(seed, stream, block, width)
    out = np.vstack([np.zeros((1, width)), np.cumsum(n, axis=0)])
    out.setflags(write=False)
    return out


#: (seed, stream, width) -> the random walks' values at the start of each block.
_WALK_STARTS: dict[tuple[int, int, int], list[np.ndarray]] = {}


def _walk_start(seed: int, stream: int, block: int, width: int) -> np.ndarray:
    """The unit random walk at the first sample of ``block``."""
    key = (int(seed), int(stream), int(width))
    starts = _WALK_STARTS.setdefault(key, [np.zeros(width)])
    while len(starts) <= block:
        j = len(starts) - 1
        starts.append(starts[j] + _walk_block(*key[:2], j, width)[_BLOCK])
    return starts[block]


def random_walk(seed: int, stream: int, k: int, width: int) -> np.ndarray:
    """``sum_{i < k} n_i`` of standard normal draws (``width`` each): a unit random walk
    at step ``k`` (0 at k = 0), a pure function of its arguments (memoized by blocks)."""
    block, i = divmod(int(k), _BLOCK)
    return (_walk_start(seed, stream, block, width)
            + _walk_block(int(seed), int(stream), block, int(width))[i])


def standard_normals(seed: int, stream: int, k: int, width: int) -> np.ndarray:
    """``width`` standard normal draws of sample ``k`` of sensor ``stream``: a pure
    function of its arguments (drawn a block of samples at a time and memoized, since a
    generator per sample costs ~30 us at 500 Hz)."""
    block, i = divmod(int(k), _BLOCK)
    return _normal_block(int(seed), int(stream), block, int(width))[i]




def white_noise_std(noise_density: float, period: float) -> float:
    """Standard deviation of one sample of white noise of density ``noise_density``
    [unit/sqrt(Hz)] sampled at ``period`` [s]: ``N / sqrt(dt)``."""
    return noise_density / math.sqrt(period)


def bias_step_std(random_walk: float, period: float) -> float:
    """Standard deviation of one step of a bias random walk of density ``random_walk``
    [unit/s/sqrt(Hz)] over ``period`` [s]: ``K sqrt(dt)``."""
    return random_walk * math.sqrt(period)


def imu_sample(accel_true, gyro_true, cfg: ImuConfig, seed: int, k: int,
               scales=None) -> tuple[np.ndarray, np.ndarray]:
    """The IMU's sample ``k``: the true values, the constant bias, the bias random walk
    at step k (:func:`random_walk`: a pure function of the seed and k, so the sensor
    holds no state), the white noise.

    Args:
        accel_true: the true specific force in the IMU frame (3,) [m/s^2].
        gyro_true: the true angular velocity in the IMU frame (3,) [rad/s].
        cfg: the IMU; seed, k: the sample's stream.
        scales: ``imu_scales(cfg)``, if the caller keeps it (computed otherwise).

    Returns:
        accel (3,), gyro (3,) as measured.
    """
    white, constant, step = imu_scales(cfg) if scales is None else scales
    y = (np.concatenate([accel_true, gyro_true]) + constant
         + step * random_walk(seed, STREAM_IMU_BIAS, k, 6)
         + white * standard_normals(seed, STREAM_IMU, k, 6))
    return y[:3], y[3:]


def imu_bias(cfg: ImuConfig, seed: int, k: int) -> np.ndarray:
    """The IMU's total bias at sample ``k`` [accel (3), gyro (3)]."""
    _, constant, step = imu_scales(cfg)
    return constant + step * random_walk(seed, STREAM_IMU_BIAS, k, 6)


def imu_scales(cfg: ImuConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(6,) white-noise sigmas, constant biases and random-walk step sigmas [accel, gyro]."""
    dt = cfg.period
    white = np.repeat([white_noise_std(cfg.accel_noise_density, dt),
                       white_noise_std(cfg.gyro_noise_density, dt)], 3)
    step = np.repeat([bias_step_std(cfg.accel_bias_random_walk, dt),
                      bias_step_std(cfg.gyro_bias_random_walk, dt)], 3)
    return white, np.concatenate([cfg.accel_bias, cfg.gyro_bias]).astype(float), step


def imu_noise_rows(cfg: ImuConfig, seed: int, block: int) -> tuple[np.ndarray, np.ndarray]:
    """The IMU's bias-walk and white-noise terms of the samples ``k`` of ``block`` (rows
    ``k - block * SAMPLES_PER_BLOCK``), (SAMPLES_PER_BLOCK, 6) each [accel, gyro]: row by
    row the values :func:`imu_sample` adds, so ``((u + constant) + walk) + white`` is its
    sample bit for bit (the sensor systems add them in C++, a row per sample)."""
    white, _, step = imu_scales(cfg)
    walk = step * (_walk_start(seed, STREAM_IMU_BIAS, block, 6)
                   + _walk_block(int(seed), STREAM_IMU_BIAS, block, 6)[:_BLOCK])
    return walk, white * _normal_block(int(seed), STREAM_IMU, block, 6)


def encoder_noise_rows(cfg: EncoderConfig, seed: int, block: int, n: int
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The encoders' angle and rate noise of the samples of ``block``
    (SAMPLES_PER_BLOCK, n) each, as :func:`encoder_sample` adds them (zeros without
    noise)."""
    normals = _normal_block(int(seed), STREAM_ENCODER, block, 2 * n)
    return cfg.position_noise * normals[:, :n], cfg.velocity_noise * normals[:, n:]


def torque_noise_rows(cfg: TorqueSensorConfig, seed: int, block: int, n: int) -> np.ndarray:
    """The torque measurement's white noise of the samples of ``block``
    (SAMPLES_PER_BLOCK, n), as :func:`torque_sample` adds it after the bias."""
    return cfg.noise * _normal_block(int(seed), STREAM_TORQUE, block, n)


def quantize(q: np.ndarray, counts_per_rev: int) -> np.ndarray:
    """Angles rounded to the nearest of ``counts_per_rev`` counts per revolution (none for
    0)."""
    if counts_per_rev <= 0:
        return np.asarray(q, dtype=float)
    lsb = 2.0 * math.pi / counts_per_rev
    return np.rint(np.asarray(q, dtype=float) * (1.0 / lsb)) * lsb


def encoder_sample(q_true, v_true, cfg: EncoderConfig, seed: int, k: int
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (noise, then quantization: the count the encoder reads) and rates of
    sample ``k``."""
    q = np.asarray(q_true, dtype=float)
    v = np.asarray(v_true, dtype=float)
    if cfg.position_noise > 0 or cfg.velocity_noise > 0:
        n = standard_normals(seed, STREAM_ENCODER, k, 2 * q.size)
        q = q + cfg.position_noise * n[:q.size]
        v = v + cfg.velocity_noise * n[q.size:]
    return quantize(q, cfg.counts_per_rev), v


def torque_sample(tau_true, cfg: TorqueSensorConfig, seed: int, k: int) -> np.ndarray:
    """Measured joint torques of sample ``k``."""
    tau = np.asarray(tau_true, dtype=float) + cfg.bias
    if cfg.noise > 0:
        tau = tau + cfg.noise * standard_normals(seed, STREAM_TORQUE, k, tau.size)
    return tau


@functools.lru_cache(maxsize=16)
def _normal_quantile(p: float) -> float:
    """The standard normal's quantile of probability p (-inf for 0)."""
    if p <= 0:
        return -math.inf
    return NormalDist().inv_cdf(p)


def mocap_capture(p_true, quat_true, cfg: MocapConfig, seed: int, k: int,
                  dropout_left: int) -> tuple[np.ndarray, bool, int]:
    """Capture ``k`` of the motion capture.

    Args:
        p_true: the base position (3,) [m]; quat_true: its orientation (w, x, y, z).
        dropout_left: captures left in the current dropout (0: none).

    Returns:
        The pose (7,) [x, y, z, qw, qx, qy, qz] (the noise applied; the previous one is
        kept by the caller when invalid), whether the capture is valid, the captures left
        in the dropout after this one.
    """
    n = standard_normals(seed, STREAM_MOCAP, k, 7)
    out = np.zeros(7)
    valid, left = mocap_noisy_capture(np.asarray(p_true, dtype=float),
                                      np.asarray(quat_true, dtype=float), n,
                                      *mocap_constants(cfg), int(dropout_left), out, 0)
    return out, valid, left


def mocap_constants(cfg: MocapConfig) -> tuple[float, float, float, int]:
    """(position noise, orientation noise, dropout threshold, dropout length):
    :func:`mocap_noisy_capture`'s constants of ``cfg`` (the threshold: a standard normal
    below it has the dropout probability; the length in captures)."""
    return (float(cfg.position_noise), float(cfg.orientation_noise),
            _normal_quantile(cfg.dropout_probability),
            max(1, int(round(cfg.dropout_duration_s * cfg.rate_hz))))


@jitable
def mocap_noisy_capture(p, quat, n, position_noise, orientation_noise, threshold,
                        length, dropout_left, out, at):
    """The capture of true pose ``p`` (3), ``quat`` (w, x, y, z) with the standard
    normals ``n`` (7: position, orientation, dropout) into ``out[at:at + 7]``; returns
    (valid, the dropout's captures left after it). The position gets white noise, the
    orientation a rotation in world ``q_noise (x) q``; a dropout starts with a normal
    below ``threshold`` and lasts ``length`` captures."""
    if dropout_left > 0:
        valid, left = False, dropout_left - 1
    elif n[6] < threshold:
        valid, left = False, length - 1
    else:
        valid, left = True, 0
    for i in range(3):
        out[at + i] = p[i] + position_noise * n[i]
    qw, qx, qy, qz = quat[0], quat[1], quat[2], quat[3]
    if orientation_noise > 0:
        r = orientation_noise
        qw, qx, qy, qz = quat_mul(quat_exp(r * n[3], r * n[4], r * n[5]), (qw, qx, qy, qz))
    out[at + 3], out[at + 4], out[at + 5], out[at + 6] = qw, qx, qy, qz
    return valid, left


def _mocap_tick_kernel(s, t, n_t, step, period, latency, n, now, k0, normals,
                       position_noise, orientation_noise, threshold, length):
    """One step of :class:`~drake_qmpc.systems.sensors.MotionCapture` on its state ``s``
    (in place; its layout there): the captures of k0, k0 + 1, ... due at step ``n_t`` (the
    first at or after k period; ``now``: the true pose [p, quat]; ``normals[i]``: capture
    k0 + i's standard normals), queued; then the captures due for release at ``n_t`` (the
    last step at or before k period + latency, not before the capture's), released (an
    invalid one keeps the last pose, validity 0)."""
    Q = 8
    count = int(s[Q + 9 * n])
    k = k0
    while k * period <= t + 1e-9:
        if math.ceil(k * period / step - 1e-9) == n_t:
            if count == n:  # (cannot happen: n exceeds the captures within a latency)
                raise RuntimeError("MotionCapture: release queue full")
            j = Q + 9 * count
            valid, left = mocap_noisy_capture(now[0:3], now[3:7], normals[k - k0],
                                              position_noise, orientation_noise, threshold,
                                              length, int(s[Q + 9 * n + 2]), s, j)
            s[j + 7] = 1.0 if valid else 0.0
            s[j + 8] = float(k)
            count += 1
            s[Q + 9 * n + 2] = left
        k += 1
    while count > 0:
        kq = s[Q + 8]  # the oldest capture
        release = max(math.floor((kq * period + latency) / step + 1e-9),
                      math.ceil(int(kq) * period / step - 1e-9))
        if release > n_t:
            break
        if s[Q + 7] > 0.5:
            for i in range(8):
                s[i] = s[Q + i]
        else:
            s[7] = 0.0
        for i in range(Q, Q + 9 * (n - 1)):
            s[i] = s[i + 9]
        count -= 1
    s[Q + 9 * n] = count


mocap_tick_kernel = njit(_mocap_tick_kernel)
