"""The ``kinematic_inertial`` estimator (pure numpy): the base state from an IMU, the joint
encoders and the joint torques, with no external sensing (the paper's Fig. 2).

Three parts, run in this order every tick (500 Hz):

* **Attitude.** A Mahony complementary filter on SO(3) (Mahony, Hamel, Pflimlin 2008):
  the gyro, less its estimated bias, is integrated, and the accelerometer's direction
  pulls the estimated specific force toward it, ``omega = gyro - b + kp w e`` and
  ``b' = -ki w e`` with ``e = a/|a| x f/|f|``, ``f = R^T (a_W + g e_z)`` the specific force
  expected from the attitude and the base's acceleration ``a_W`` (the derivative of the
  KF's velocity, which the legs hold, low-passed: so a sustained acceleration does not
  tilt the estimate), and a weight ``w`` that falls as the reading's norm leaves the
  expected one and as the base accelerates (a wide gate by default: a narrow one,
  opening and closing within a trot cycle, biases the average correction). The
  accelerometer tells roll and pitch, not yaw: yaw is the integrated gyro and drifts with
  the gyro's bias about the vertical.
* **Contacts.** Each foot's ground force from the measured joint torques,
  ``f = -J^-T (tau - tau_g)`` (``tau_g`` the torques that hold the leg's own links,
  :func:`~drake_qmpc.core.torques.leg_gravity_torques`), its vertical component in world
  through a logistic to a probability, fused with the gait schedule's prior (the
  scheduled stance or swing) by Bayes' rule; a hysteresis on the fused probability gives
  the contact flags. Never the simulator's contacts.
* **Position and velocity.** A linear Kalman filter as MIT Cheetah's
  (``LinearKFPositionVelocityEstimator``; Bledt et al., IROS 2018): the state is the
  base position and velocity and the four foot centers in world, the input is the IMU's
  acceleration rotated to world with gravity removed, and the measurements are, for each
  foot, its position relative to the base from the leg kinematics (``p - p_F = -R p_BF``),
  for the feet in contact the base velocity that a still foot implies
  (``v = -R (omega x p_BF + J qdot) + r w_shank x e_z``: the foot sphere of radius r
  rolls, its lowest point still, its center not) and their height on flat ground (dropped
  beyond ``height_gate`` standard deviations: a foot on a step). A foot's trust
  (0 to 1) is its contact flag, ramped in over ``trust_ramp`` after touchdown: it scales
  the velocity and height measurements' information and moves the foot's process noise
  from the stance value to the swing one (a swinging foot is free). In world the model
  splits exactly into three filters of 6 states, one per axis (x, y, z); x and y share
  one covariance (the same model, noises and variances). The still-foot velocities of the
  four feet are one fused measurement (the same information as four). The measurements'
  noises are independent, so they are taken one scalar at a time (the batch update's
  posterior, without a matrix inverse). Position in x and y and yaw are not observable
  and drift.

The filter's whole state is one vector (:data:`FILTER_STATE`), kept in the system's
Context; :class:`KinematicInertialFilter` is its (stateless) step function. The step is
one compiled kernel (:mod:`drake_qmpc.core.jit`: numba over this module's plain-Python
``_step_kernel``; ~9 us a tick, against ~110 us as Python on floats and numpy); the leg
kinematics, the rotation and the legs' gravity torques it calls are compiled from their
one source (``leg_formulas.foot_and_jacobian``, ``so3.quat_to_rotation_floats``,
``torques._leg_gravity``).
"""

import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.constants import GRAVITY
from drake_qmpc.core.estimation import low_pass_gain
from drake_qmpc.core.jit import jitable, njit, writable
from drake_qmpc.core.kinematic_inertial_config import KinematicInertialConfig
from drake_qmpc.core.layout import STATE, VectorLayout, state_block_starts
from drake_qmpc.core.leg_formulas import foot_and_jacobian
from drake_qmpc.core.leg_kinematics import (
    LEG_NAMES,
    LegGeometry,
    feet_in_world,
    foot_positions_and_jacobians,
)
from drake_qmpc.core.model import LegInertia
from drake_qmpc.core.sensors import imu_in_base
from drake_qmpc.core.so3 import quat_to_rotation_floats
from drake_qmpc.core.torques import _leg_gravity, leg_gravity_constants

#: The filter's state vector (kept in the Context): the attitude quaternion R_WB (wxyz),
#: the gyro bias in B [rad/s], the three per-axis KF states [p, v, p_F1..4] (x, y, z),
#: their covariances (3 x 6 x 6, row-major), the low-passed angular velocity in world, the
#: low-passed base velocity of the attitude filter's acceleration reference, the low-passed
#: joint velocities, the contact flags, the touchdown times [s] and the fused contact
#: probabilities.
FILTER_STATE = VectorLayout("kinematic_inertial_state", [
    ("quat", ("qw", "qx", "qy", "qz")),
    ("gyro_bias", ("bwx", "bwy", "bwz")),
    ("kf", tuple(f"{a}_{s}" for a in "xyz" for s in ("p", "v", *(f"f{leg}" for leg in LEG_NAMES)))),
    ("cov", tuple(f"P_{a}_{i}{j}" for a in "xyz" for i in range(6) for j in range(6))),
    ("w", ("wx", "wy", "wz")),
    ("v_lp", ("vx_lp", "vy_lp", "vz_lp")),
    ("qd", tuple(f"qd{i}" for i in range(12))),
    ("contact", tuple(f"contact_{leg}" for leg in LEG_NAMES)),
    ("touchdown", tuple(f"touchdown_{leg}" for leg in LEG_NAMES)),
    ("probability", tuple(f"p_contact_{leg}" for leg in LEG_NAMES)),
])

_N_KF = 6  # per axis: p, v, four feet
_MIN_TRUST = 1e-6  # information floor of an untrusted measurement (a 1e6 larger variance)


@dataclass(frozen=True)
class Measurements:
    """One tick's sensor readings (canonical joint order: legs FL, FR, RL, RR)."""

    accel: np.ndarray  # (3,) specific force in the IMU (= base) frame [m/s^2]
    gyro: np.ndarray  # (3,) angular velocity in the IMU frame [rad/s]
    joint_q: np.ndarray  # (12,) [rad]
    joint_v: np.ndarray  # (12,) [rad/s]
    joint_tau: np.ndarray  # (12,) measured joint torques [N m]
    stance: np.ndarray  # (4,) the gait schedule: 1 stance, 0 swing


class KinematicInertialFilter:
    """The estimator's step function over :data:`FILTER_STATE` (holds no state).

    Args:
        config: the parameters.
        geometry: the legs' kinematics.
        period: the update period [s].
        inertia: the legs' mass distribution (for ``config.leg_gravity``), or None.
        layout: the layout of the estimate it outputs (the robot's ``state_layout``).
        velocity_cutoff_hz: cutoff of the first-order low-pass on the output angular and
            joint velocities [Hz] (0: none).
        imu_rotation, imu_position: the IMU's pose on the base, R_BS (3, 3) and p_BS (3)
            [m] (None: the base frame; :func:`~drake_qmpc.core.sensors.imu_in_base`).
    """

    def __init__(self, config: KinematicInertialConfig, geometry: LegGeometry, period: float,
                 inertia: LegInertia | None = None, layout: VectorLayout = STATE,
                 velocity_cutoff_hz: float = 60.0, imu_rotation=None, imu_position=None):
        config.validate()
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period}")
        if not velocity_cutoff_hz >= 0:
            raise ValueError(f"velocity_cutoff_hz must be >= 0, got {velocity_cutoff_hz}")
        self.config, self.geometry, self.period, self.layout = config, geometry, period, layout
        self._inertia = inertia if config.leg_gravity else None
        c, dt = config, period
        prm = np.zeros(_N_PRM)
        prm[_DT], prm[_KP], prm[_KI], prm[_GATE] = dt, c.attitude_kp, c.attitude_ki, c.accel_gate
        # The dirty derivative of the velocity: a_ref = (alpha / dt) (v - v_lp).
        prm[_ALPHA_A] = low_pass_gain(c.acceleration_cutoff_hz, dt) \
            if c.acceleration_cutoff_hz > 0 else 0.0
        # Process noise per tick: base position, velocity (accelerometer noise), feet.
        prm[_QP] = c.position_process_noise ** 2 * dt
        prm[_QV] = c.accel_noise ** 2 * dt
        prm[_QF] = c.foot_process_noise ** 2 * dt
        prm[_QSW] = c.swing_foot_process_noise ** 2 * dt
        prm[_RP] = c.kinematic_position_noise ** 2
        prm[_RV] = c.kinematic_velocity_noise ** 2
        prm[_RH] = c.foot_height_noise ** 2
        prm[_FOOTZ] = c.ground_height + geometry.foot_radius
        prm[_RF] = geometry.foot_radius
        prm[_ALPHA] = low_pass_gain(velocity_cutoff_hz, dt)
        prm[_RAMP], prm[_SLIP], prm[_HGATE] = c.trust_ramp, c.slip_gate, c.height_gate
        prm[_FTH], prm[_FW] = c.contact_force_threshold, c.contact_force_width
        prm[_CONF], prm[_ON], prm[_OFF] = c.schedule_confidence, c.contact_on, c.contact_off
        prm[_IMU_R:_IMU_R + 9] = np.eye(3).reshape(-1) if imu_rotation is None else \
            np.asarray(imu_rotation, dtype=float).reshape(9)
        prm[_IMU_P:_IMU_P + 3] = 0.0 if imu_position is None else imu_position
        self._prm = prm
        self._fk = np.array(geometry._fk, dtype=float)  # (4, 13), foot_and_jacobian's
        self._signs = np.array(geometry.axis_signs, dtype=float)
        if self._inertia is not None:
            prm[_GRAV] = 1.0
            prm[_GW:_GW + 3] = self._inertia.gravity_W
            self._grav = np.array(leg_gravity_constants(self._inertia, geometry))
        else:
            self._grav = np.zeros((4, 19))
        self._lay = state_block_starts(layout)

    # -- initialization -------------------------------------------------------------
    def initial_state(self, x0: np.ndarray) -> np.ndarray:
        """The filter's state at the start, from the initial state ``x0`` (``layout``):
        the pose defines the world frame (yaw, position) and the attitude; the feet start
        where the kinematics put them; the joints and velocities are taken as at rest
        until the first measurement."""
        L, F = self.layout, FILTER_STATE
        x0 = np.asarray(x0, dtype=float)
        s = np.zeros(F.size)
        quat = x0[L.quat]
        s[F.quat] = quat / np.linalg.norm(quat)
        r = np.array(quat_to_rotation_floats(s[F.quat].tolist())).reshape(3, 3)
        p_BF, _ = foot_positions_and_jacobians(x0[L.q], self.geometry)
        p_WF = x0[L.p] + np.array(p_BF) @ r.T  # (4, 3)
        kf = np.zeros((3, _N_KF))
        kf[:, 0], kf[:, 1], kf[:, 2:] = x0[L.p], x0[L.v], p_WF.T
        s[F.kf] = kf.reshape(-1)
        c = self.config
        P = np.zeros((3, _N_KF, _N_KF))
        P[:, range(_N_KF), range(_N_KF)] = [1e-8, c.initial_velocity_std ** 2] + [
            c.initial_foot_std ** 2] * 4
        s[F.cov] = P.reshape(-1)
        s[F.w] = x0[L.w]
        s[F.v_lp] = x0[L.v]
        s[F.qd] = x0[L.qd]
        s[F.contact] = 1.0  # the robot starts standing
        s[F.touchdown] = -math.inf
        s[F.probability] = 1.0
        return s

    # -- one tick ---------------------------------------------------------------------
    def step(self, s: np.ndarray, m: Measurements, t: float) -> np.ndarray:
        """The filter's state after the measurements ``m`` taken at time ``t`` [s]."""
        return self.step_arrays(s, m.accel, m.gyro, m.joint_q, m.joint_v, m.joint_tau,
                                m.stance, t)

    def step_arrays(self, s, accel, gyro, joint_q, joint_v, joint_tau, stance, t: float,
                    estimate: np.ndarray | None = None, feet: np.ndarray | None = None
                    ) -> np.ndarray:
        """:meth:`step` on the readings as arrays (the system's path: no
        :class:`Measurements`), writing the new state's :meth:`estimate` into ``estimate``
        and its feet's contact points in world (12, as
        :func:`~drake_qmpc.core.estimation.contact_points_world`) into ``feet`` when
        given. One call of the compiled kernel (:mod:`drake_qmpc.core.jit`)."""
        f = _f64
        return _step_kernel(
            writable(s), f(accel), f(gyro), f(joint_q), f(joint_v), f(joint_tau), f(stance),
            float(t), self._prm, self._fk, self._grav, self._signs, self._lay,
            _EMPTY if estimate is None else estimate, _EMPTY if feet is None else feet)

    # -- outputs ----------------------------------------------------------------------
    def warm_up(self) -> None:
        """Load (or, the first time, compile) the kernel now, not at the first tick: one
        step on a standing robot's readings."""
        x0 = np.zeros(self.layout.size)
        x0[self.layout.quat.start] = 1.0
        z = np.zeros(12)
        self.step_arrays(self.initial_state(x0), np.array([0.0, 0.0, GRAVITY]), np.zeros(3),
                         z, z, z, np.ones(4), 0.0, np.zeros(self.layout.size), np.zeros(12))

    def estimate(self, s: np.ndarray, joint_q: np.ndarray) -> np.ndarray:
        """The estimated state (``layout``) of the filter state ``s`` and the encoders'
        joint angles."""
        x = np.empty(self.layout.size)
        _write_estimate(writable(s), _f64(joint_q), self._fk, self._prm[_RF], self._lay, x,
                        _EMPTY)
        return x

    def contact_points(self, s: np.ndarray, joint_q: np.ndarray) -> np.ndarray:
        """(12,) the feet's contact points in world of the estimate (as
        :func:`~drake_qmpc.core.estimation.contact_points_world` of :meth:`estimate`)."""
        feet = np.empty(12)
        _write_estimate(writable(s), _f64(joint_q), self._fk, self._prm[_RF], self._lay,
                        _EMPTY, feet)
        return feet

    @staticmethod
    def feet_world(s: np.ndarray) -> np.ndarray:
        """(4, 3) the KF's foot centers in world [m]."""
        return s[FILTER_STATE.kf].reshape(3, _N_KF)[:, 2:].T.copy()


@jitable
def _vertical_foot_force(J, tau, r) -> float:
    """The vertical (world) ground force on a foot that the joint torques ``tau`` (3)
    hold, ``f = -J^-T tau`` in B, rotated by ``r`` (row-major R_WB) [N]; NaN at a
    singular leg."""
    a0, a1, a2, b0, b1, b2, c0, c1, c2 = J
    # Solve J^T f = -tau by Cramer's rule (J^T's columns are J's rows).
    det = a0 * (b1 * c2 - b2 * c1) - b0 * (a1 * c2 - a2 * c1) + c0 * (a1 * b2 - a2 * b1)
    if abs(det) < 1e-9:
        return math.nan
    t0, t1, t2 = -tau[0], -tau[1], -tau[2]
    # J^T = [[a0, b0, c0], [a1, b1, c1], [a2, b2, c2]].
    fx = (t0 * (b1 * c2 - c1 * b2) - b0 * (t1 * c2 - c1 * t2) + c0 * (t1 * b2 - b1 * t2)) / det
    fy = (a0 * (t1 * c2 - c1 * t2) - t0 * (a1 * c2 - c1 * a2) + c0 * (a1 * t2 - t1 * a2)) / det
    fz = (a0 * (b1 * t2 - t1 * b2) - b0 * (a1 * t2 - t1 * a2) + t0 * (a1 * b2 - b1 * a2)) / det
    return r[6] * fx + r[7] * fy + r[8] * fz


def fused_contact_probability(f_z: float, scheduled_stance: bool,
                              config: KinematicInertialConfig) -> float:
    """The probability that a foot is in contact, from its vertical ground force ``f_z``
    [N] (a logistic about ``contact_force_threshold``; NaN: no information) and the gait
    schedule's prior, fused by Bayes' rule as two independent pieces of evidence."""
    c = config
    prior = c.schedule_confidence if scheduled_stance else 1.0 - c.schedule_confidence
    return _contact_probability(f_z, prior, c.contact_force_threshold, c.contact_force_width)


@jitable
def _contact_probability(f_z: float, prior: float, threshold: float, width: float) -> float:
    """:func:`fused_contact_probability` with the schedule's prior given."""
    if not math.isfinite(f_z):
        return prior
    z = (f_z - threshold) / width
    z = min(max(z, -50.0), 50.0)
    p_force = 1.0 / (1.0 + math.exp(-z))
    num = prior * p_force
    return num / (num + (1.0 - prior) * (1.0 - p_force))


# --------------------------------------------------------------------------------------
# The compiled step (drake_qmpc.core.jit): one tick of the three parts, on arrays.
# --------------------------------------------------------------------------------------

# Indices of the kernel's parameter vector (KinematicInertialFilter._prm).
(_DT, _KP, _KI, _ALPHA_A, _GATE, _QP, _QV, _QF, _QSW, _RP, _RV, _RH, _FOOTZ, _RF, _ALPHA,
 _RAMP, _SLIP, _FTH, _FW, _CONF, _ON, _OFF, _HGATE, _GRAV, _GW) = range(25)
_IMU_R = _GW + 3  # R_BS, 9 row-major: the IMU's axes in the base frame
_IMU_P = _IMU_R + 9  # p_BS: the IMU's origin in the base frame [m]
_N_PRM = _IMU_P + 3
# Blocks of FILTER_STATE, as the kernel's constants.
_S_QUAT, _S_BIAS = FILTER_STATE.quat.start, FILTER_STATE.gyro_bias.start
_S_KF, _S_COV = FILTER_STATE.kf.start, FILTER_STATE.cov.start
_S_W, _S_VLP, _S_QD = FILTER_STATE.w.start, FILTER_STATE.v_lp.start, FILTER_STATE.qd.start
_S_CONTACT, _S_TD = FILTER_STATE.contact.start, FILTER_STATE.touchdown.start
_S_PROB = FILTER_STATE.probability.start
_EMPTY = np.zeros(0)



def _f64(v) -> np.ndarray:
    """``v`` as a float64 array (no copy when it is one)."""
    return np.asarray(v, dtype=np.float64)


def _kf_measure(P, xs, n_xs, kind, i, y, r):
    """One scalar measurement ``y`` (variance ``r``) on the first ``n_xs`` rows of the
    per-axis states ``xs`` (3, 6), which share the covariance ``P`` (6, 6): ``kind`` 0:
    ``p - p_Fi``, 1: ``v``, 2: ``p_Fi``. Sequential scalar updates give the batch update's
    posterior (the measurements' noises are independent)."""
    pc = np.empty(_N_KF)
    for k in range(_N_KF):
        if kind == 0:
            pc[k] = P[k, 0] - P[k, 2 + i]
        elif kind == 1:
            pc[k] = P[k, 1]
        else:
            pc[k] = P[k, 2 + i]
    if kind == 0:
        sv = pc[0] - pc[2 + i] + r
    elif kind == 1:
        sv = pc[1] + r
    else:
        sv = pc[2 + i] + r
    for a in range(n_xs):
        if kind == 0:
            cx = xs[a, 0] - xs[a, 2 + i]
        elif kind == 1:
            cx = xs[a, 1]
        else:
            cx = xs[a, 2 + i]
        g = (y[a] - cx) / sv
        for k in range(_N_KF):
            xs[a, k] += pc[k] * g
    for k in range(_N_KF):
        for j in range(_N_KF):
            P[k, j] -= pc[k] * pc[j] / sv


def _step_kernel(s, accel, gyro, q12, qd12, tau_m, stance, t, prm, fk, grav, signs, lay,
                 est, feet):
    """One tick of :class:`KinematicInertialFilter` (see the module's docstring): the new
    filter state; ``est`` and ``feet`` (when not empty) get the estimate and the feet's
    contact points in world."""
    out = s.copy()
    dt = prm[_DT]
    (ax, ay, az), gyro = imu_in_base(
        accel, gyro, (prm[_IMU_R], prm[_IMU_R + 1], prm[_IMU_R + 2], prm[_IMU_R + 3],
                      prm[_IMU_R + 4], prm[_IMU_R + 5], prm[_IMU_R + 6], prm[_IMU_R + 7],
                      prm[_IMU_R + 8]), (prm[_IMU_P], prm[_IMU_P + 1], prm[_IMU_P + 2]))
    if not math.isfinite(gyro[0] + gyro[1] + gyro[2] + ax + ay + az):
        _write_estimate(out, q12, fk, prm[_RF], lay, est, feet)
        return out  # a lost IMU sample: hold the estimate

    # Attitude: Mahony's filter.
    qw, qx, qy, qz = s[_S_QUAT], s[_S_QUAT + 1], s[_S_QUAT + 2], s[_S_QUAT + 3]
    bx, by, bz = s[_S_BIAS], s[_S_BIAS + 1], s[_S_BIAS + 2]
    r = quat_to_rotation_floats((qw, qx, qy, qz))
    wx, wy, wz = gyro[0] - bx, gyro[1] - by, gyro[2] - bz
    ox, oy, oz = wx, wy, wz  # bias-corrected rate, for the kinematics
    n = math.sqrt(ax * ax + ay * ay + az * az)
    # The specific force expected in world: gravity's up plus the base's acceleration.
    vk0, vk1, vk2 = s[_S_KF + 1], s[_S_KF + 7], s[_S_KF + 13]
    vl0, vl1, vl2 = s[_S_VLP], s[_S_VLP + 1], s[_S_VLP + 2]
    ka = prm[_ALPHA_A] / dt
    ex, ey, ez = ka * (vk0 - vl0), ka * (vk1 - vl1), ka * (vk2 - vl2) + GRAVITY
    vx = r[0] * ex + r[3] * ey + r[6] * ez  # ... in B: R^T (a_ref + g e_z)
    vy = r[1] * ex + r[4] * ey + r[7] * ez
    vz = r[2] * ex + r[5] * ey + r[8] * ez
    nv = math.sqrt(vx * vx + vy * vy + vz * vz)
    weight = 0.0
    if prm[_GATE] > 0 and n > 0:
        # Less weight as the base accelerates: its estimate is then less sure.
        a_lin = math.sqrt(ex * ex + ey * ey + (ez - GRAVITY) ** 2)
        weight = max(0.0, 1.0 - (abs(n - nv) + 0.5 * a_lin) / (prm[_GATE] * GRAVITY))
    if weight > 0:
        ux, uy, uz = ax / n, ay / n, az / n  # measured direction, in B
        vx, vy, vz = vx / nv, vy / nv, vz / nv  # estimated direction, in B
        ex, ey, ez = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        # Only roll and pitch: the part of e about the vertical (R^T e_z), which the
        # accelerometer cannot tell but the compensation's errors can put there, is
        # dropped, so yaw is the gyro's alone.
        ez_up = ex * r[6] + ey * r[7] + ez * r[8]
        ex, ey, ez = ex - ez_up * r[6], ey - ez_up * r[7], ez - ez_up * r[8]
        kp, ki = prm[_KP] * weight, prm[_KI] * weight * dt
        wx, wy, wz = wx + kp * ex, wy + kp * ey, wz + kp * ez
        bx, by, bz = bx - ki * ex, by - ki * ey, bz - ki * ez
    # q <- q * exp(omega dt / 2), omega in B.
    hx, hy, hz = 0.5 * dt * wx, 0.5 * dt * wy, 0.5 * dt * wz
    h = math.sqrt(hx * hx + hy * hy + hz * hz)
    cs, sn = math.cos(h), (math.sin(h) / h if h > 1e-12 else 1.0)
    hx, hy, hz = hx * sn, hy * sn, hz * sn
    qw, qx, qy, qz = (qw * cs - qx * hx - qy * hy - qz * hz,
                      qw * hx + qx * cs + qy * hz - qz * hy,
                      qw * hy - qx * hz + qy * cs + qz * hx,
                      qw * hz + qx * hy - qy * hx + qz * cs)
    nq = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    qw, qx, qy, qz = qw / nq, qx / nq, qy / nq, qz / nq
    r = quat_to_rotation_floats((qw, qx, qy, qz))

    # Legs: kinematics, ground forces and contacts.
    g_b0 = g_b1 = g_b2 = 0.0
    if prm[_GRAV] > 0:
        gw0, gw1, gw2 = prm[_GW], prm[_GW + 1], prm[_GW + 2]
        g_b0 = r[0] * gw0 + r[3] * gw1 + r[6] * gw2
        g_b1 = r[1] * gw0 + r[4] * gw1 + r[7] * gw2
        g_b2 = r[2] * gw0 + r[5] * gw1 + r[8] * gw2
    rf = prm[_RF]
    conf = prm[_CONF]
    y_p = np.empty((4, 3))  # world offsets of the feet from the base, R p_BF
    v_feet = np.empty((4, 3))
    trust = np.zeros(4)
    for i in range(4):
        j = 3 * i
        p, J = foot_and_jacobian(q12[j], q12[j + 1], q12[j + 2], fk[i], True)
        t0, t1, t2 = tau_m[j], tau_m[j + 1], tau_m[j + 2]
        if prm[_GRAV] > 0:
            tg = _leg_gravity(q12[j], q12[j + 1], q12[j + 2], g_b0, g_b1, g_b2, grav[i])
            t0, t1, t2 = t0 - tg[0], t1 - tg[1], t2 - tg[2]
        f_z = _vertical_foot_force(J, (t0, t1, t2), r)
        prior = conf if stance[i] > 0.5 else 1.0 - conf
        p_i = _contact_probability(f_z, prior, prm[_FTH], prm[_FW])
        out[_S_PROB + i] = p_i
        if out[_S_CONTACT + i] > 0.5:
            if p_i < prm[_OFF]:
                out[_S_CONTACT + i] = 0.0
        elif p_i > prm[_ON]:
            out[_S_CONTACT + i], out[_S_TD + i] = 1.0, t
        ramp = prm[_RAMP]
        tr = out[_S_CONTACT + i] * (1.0 if ramp <= 0 else
                                    min(1.0, max(0.0, (t - out[_S_TD + i]) / ramp)))
        trust[i] = tr
        px, py, pz = p
        y_p[i, 0] = r[0] * px + r[1] * py + r[2] * pz
        y_p[i, 1] = r[3] * px + r[4] * py + r[5] * pz
        y_p[i, 2] = r[6] * px + r[7] * py + r[8] * pz
        if tr > 0:
            # A still foot: v = -R (omega x p_BF + J qdot), for the foot's center.
            d0, d1, d2 = qd12[j], qd12[j + 1], qd12[j + 2]
            ux = oy * pz - oz * py + J[0] * d0 + J[1] * d1 + J[2] * d2
            uy = oz * px - ox * pz + J[3] * d0 + J[4] * d1 + J[5] * d2
            uz = ox * py - oy * px + J[6] * d0 + J[7] * d1 + J[8] * d2
            # The foot sphere rolls: its lowest point is still, its center moves at
            # r w_shank x e_z (w_shank: the base's rate plus the leg's joints').
            g0, g1, g2 = signs[i, 0], signs[i, 1], signs[i, 2]
            a0, b12 = g0 * q12[j], g1 * d1 + g2 * d2
            sx, sy, sz = ox + g0 * d0, oy + math.cos(a0) * b12, oz + math.sin(a0) * b12
            wsx = r[0] * sx + r[1] * sy + r[2] * sz
            wsy = r[3] * sx + r[4] * sy + r[5] * sz
            v_feet[i, 0] = -(r[0] * ux + r[1] * uy + r[2] * uz - rf * wsy)
            v_feet[i, 1] = -(r[3] * ux + r[4] * uy + r[5] * uz + rf * wsx)
            v_feet[i, 2] = -(r[6] * ux + r[7] * uy + r[8] * uz)

    # Position and velocity: the Kalman filter, one per axis (x, y, z); x and y share
    # their covariance (the same model, noises and measurements' variances).
    u0 = r[0] * ax + r[1] * ay + r[2] * az
    u1 = r[3] * ax + r[4] * ay + r[5] * az
    u2 = r[6] * ax + r[7] * ay + r[8] * az - GRAVITY
    u = (u0, u1, u2)
    xs = np.empty((3, _N_KF))
    for a in range(3):
        for k in range(_N_KF):
            xs[a, k] = s[_S_KF + _N_KF * a + k]
    Pxy = np.empty((_N_KF, _N_KF))
    Pz = np.empty((_N_KF, _N_KF))
    for k in range(_N_KF):
        for j in range(_N_KF):
            Pxy[k, j] = s[_S_COV + _N_KF * k + j]
            Pz[k, j] = s[_S_COV + 2 * _N_KF * _N_KF + _N_KF * k + j]
    hh = 0.5 * dt * dt
    v_pred = np.empty(3)
    for a in range(3):
        v_pred[a] = xs[a, 1] + dt * u[a]
        xs[a, 0] += dt * xs[a, 1] + hh * u[a]
        xs[a, 1] += dt * u[a]
    for P in (Pxy, Pz):
        for j in range(_N_KF):
            P[0, j] += dt * P[1, j]
        for k in range(_N_KF):
            P[k, 0] += dt * P[k, 1]
    # A foot whose velocity disagrees with the prediction beyond the gate slips (or is
    # not in contact): its trust falls as 1 / (its Mahalanobis distance)^2.
    qv, rv = prm[_QV], prm[_RV]
    s_xy, s_z = Pxy[1, 1] + qv + rv, Pz[1, 1] + qv + rv
    gate2 = prm[_SLIP] ** 2
    v_sum0 = v_sum1 = v_sum2 = w_sum = 0.0
    for i in range(4):
        tr = trust[i]
        if tr <= 0:
            continue
        if gate2 > 0:
            m2 = ((v_feet[i, 0] - v_pred[0]) ** 2 / s_xy + (v_feet[i, 1] - v_pred[1]) ** 2
                  / s_xy + (v_feet[i, 2] - v_pred[2]) ** 2 / s_z)
            if m2 > gate2:
                tr *= gate2 / m2
                trust[i] = tr
        v_sum0 += tr * v_feet[i, 0]
        v_sum1 += tr * v_feet[i, 1]
        v_sum2 += tr * v_feet[i, 2]
        w_sum += tr
    for P in (Pxy, Pz):
        P[0, 0] += prm[_QP]
        P[1, 1] += qv
        for i in range(4):
            P[2 + i, 2 + i] += prm[_QF] * trust[i] + prm[_QSW] * (1.0 - trust[i])
    y = np.empty(3)
    if w_sum > 0:
        v_meas, r_v = (v_sum0 / w_sum, v_sum1 / w_sum, v_sum2 / w_sum), rv / w_sum
    else:  # no foot in contact: no velocity measurement (the residual is zero)
        v_meas, r_v = (v_pred[0], v_pred[1], v_pred[2]), 1.0
    rp, rh = prm[_RP], prm[_RH]
    foot_z_prior = np.empty(4)
    for i in range(4):
        foot_z_prior[i] = xs[2, 2 + i]
    xy = xs[0:2]
    z = xs[2:3]
    # x and y: the feet relative to the base and the velocity.
    for i in range(4):
        y[0], y[1] = -y_p[i, 0], -y_p[i, 1]
        _kf_measure(Pxy, xy, 2, 0, i, y, rp)
    y[0], y[1] = v_meas[0], v_meas[1]
    _kf_measure(Pxy, xy, 2, 1, 0, y, r_v)
    # z: the same, and the feet's heights on flat ground (0 noise: none; as the others'
    # the residual is zero then, their variance 1).
    for i in range(4):
        y[0] = -y_p[i, 2]
        _kf_measure(Pz, z, 1, 0, i, y, rp)
    y[0] = v_meas[2]
    _kf_measure(Pz, z, 1, 1, 0, y, r_v)
    hg2 = prm[_HGATE] ** 2
    for i in range(4):
        if rh > 0:
            y[0] = prm[_FOOTZ]
            r_h = rh / max(trust[i], _MIN_TRUST)
            # Height gate: a foot far off the flat ground (a step, a stone) is not on it.
            if hg2 > 0 and (y[0] - z[0, 2 + i]) ** 2 > hg2 * (Pz[2 + i, 2 + i] + r_h):
                continue
            _kf_measure(Pz, z, 1, 2, i, y, r_h)
        else:
            y[0] = foot_z_prior[i]
            _kf_measure(Pz, z, 1, 2, i, y, 1.0)

    # The new state.
    out[_S_QUAT], out[_S_QUAT + 1], out[_S_QUAT + 2], out[_S_QUAT + 3] = qw, qx, qy, qz
    out[_S_BIAS], out[_S_BIAS + 1], out[_S_BIAS + 2] = bx, by, bz
    for a in range(3):
        for k in range(_N_KF):
            out[_S_KF + _N_KF * a + k] = xs[a, k]
    for k in range(_N_KF):
        for j in range(_N_KF):
            pxy, pz_ = 0.5 * (Pxy[k, j] + Pxy[j, k]), 0.5 * (Pz[k, j] + Pz[j, k])
            out[_S_COV + _N_KF * k + j] = pxy
            out[_S_COV + _N_KF * _N_KF + _N_KF * k + j] = pxy
            out[_S_COV + 2 * _N_KF * _N_KF + _N_KF * k + j] = pz_
    # The outputs' filtered velocities.
    al, aa = prm[_ALPHA], prm[_ALPHA_A]
    w_w = (r[0] * ox + r[1] * oy + r[2] * oz,
           r[3] * ox + r[4] * oy + r[5] * oz,
           r[6] * ox + r[7] * oy + r[8] * oz)
    vk = (vk0, vk1, vk2)
    for k in range(3):
        ws = s[_S_W + k]
        out[_S_W + k] = ws + al * (w_w[k] - ws)
        vl = s[_S_VLP + k]
        out[_S_VLP + k] = vl + aa * (vk[k] - vl)
    for k in range(12):
        qds = s[_S_QD + k]
        out[_S_QD + k] = qds + al * (qd12[k] - qds)
    _write_estimate(out, q12, fk, rf, lay, est, feet)
    return out


def _write_estimate(s, q12, fk, rf, lay, est, feet):
    """The estimate of the filter state ``s`` and the encoders' angles ``q12`` into
    ``est`` (the layout of starts ``lay``: quat, p, q, w, v, qd), and its feet's contact
    points in world (:func:`~drake_qmpc.core.estimation.contact_points_world`) into
    ``feet``; an empty array is skipped."""
    if est.size > 0:
        i_quat, i_p, i_q, i_w, i_v, i_qd = lay[0], lay[1], lay[2], lay[3], lay[4], lay[5]
        for k in range(4):
            est[i_quat + k] = s[_S_QUAT + k]
        for k in range(3):
            est[i_p + k] = s[_S_KF + _N_KF * k]
            est[i_w + k] = s[_S_W + k]
            est[i_v + k] = s[_S_KF + _N_KF * k + 1]
        for k in range(12):
            est[i_q + k] = q12[k]
            est[i_qd + k] = s[_S_QD + k]
    if feet.size > 0:
        feet_in_world((s[_S_QUAT], s[_S_QUAT + 1], s[_S_QUAT + 2], s[_S_QUAT + 3]),
                      (s[_S_KF], s[_S_KF + _N_KF], s[_S_KF + 2 * _N_KF]), q12, fk, rf, feet)


_kf_measure = njit(_kf_measure)
_write_estimate = njit(_write_estimate)
_step_kernel = njit(_step_kernel)
