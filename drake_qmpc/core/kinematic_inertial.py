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
  rolls, its lowest point still, its center not) and their height on flat ground. A foot's trust
  (0 to 1) is its contact flag, ramped in over ``trust_ramp`` after touchdown: it scales
  the velocity and height measurements' information and moves the foot's process noise
  from the stance value to the swing one (a swinging foot is free). In world the model
  splits exactly into three filters of 6 states, one per axis (x, y, z), run as one
  batch; the still-foot velocities of the four feet are one fused measurement (the same
  information as four). Position in x and y and yaw are not observable and drift.

The filter's whole state is one vector (:data:`FILTER_STATE`), kept in the system's
Context; :class:`KinematicInertialFilter` is its (stateless) step function.
"""

import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.layout import STATE, VectorLayout
from drake_qmpc.core.leg_kinematics import LEG_NAMES, LegGeometry, foot_positions_and_jacobians
from drake_qmpc.core.model import LegInertia
from drake_qmpc.core.so3 import quat_to_rotation_floats
from drake_qmpc.core.torques import leg_gravity_torques

#: Standard gravity [m/s^2] (the accelerometer's "1 g").
GRAVITY = 9.81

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
_N_Y = 9  # per axis: four relative foot positions, one velocity, four foot heights (z)
_MIN_TRUST = 1e-6  # information floor of an untrusted measurement (a 1e6 larger variance)


@dataclass
class KinematicInertialConfig:
    """Parameters of the ``kinematic_inertial`` estimator (scenario YAML:
    ``estimator.kinematic_inertial``). Noises are standard deviations."""

    # -- attitude (Mahony filter) --
    # Proportional gain of the accelerometer's correction [rad/s per unit error]: the
    # bandwidth at which roll and pitch follow the accelerometer (small: trotting shakes).
    attitude_kp: float = 0.3
    # Integral gain [rad/s^2 per unit error]: how fast the gyro bias is learned (slowly:
    # a fast integral learns the trot's transients as a bias).
    attitude_ki: float = 0.01
    # Cutoff of the base acceleration the accelerometer's reading is compensated for [Hz]:
    # the derivative of the KF's velocity (which the legs' kinematics hold), low-passed;
    # 0: no compensation (a sustained acceleration then tilts the estimate).
    acceleration_cutoff_hz: float = 2.0
    # The accelerometer corrects with full weight when its reading's norm is the expected
    # one and the base does not accelerate, and none when the norm's error plus half the
    # estimated acceleration reach this fraction of g (linear in between) [-]; 0 ignores
    # the accelerometer.
    accel_gate: float = 2.0
    # -- position and velocity (Kalman filter) --
    # White noise of the IMU acceleration, the KF's input [m/s^2/sqrt(Hz)].
    accel_noise: float = 0.1
    # Process noise of the base position [m/sqrt(s)].
    position_process_noise: float = 0.002
    # Process noise of a foot in contact, a still foot that may slip [m/sqrt(s)].
    foot_process_noise: float = 0.005
    # Process noise of a swinging foot, free to move [m/sqrt(s)].
    swing_foot_process_noise: float = 2.0
    # Error of a foot's position relative to the base from the leg kinematics [m].
    kinematic_position_noise: float = 0.002
    # Error of the base velocity a foot in contact implies (joint velocities, a rolling
    # or sliding foot) [m/s].
    kinematic_velocity_noise: float = 0.05
    # Error of the flat-ground assumption on a contact foot's height [m]; 0 measures no
    # foot height (uneven ground: the height then drifts as x and y do).
    foot_height_noise: float = 0.005
    # Height of the flat ground [m] (the foot sphere's center is a foot radius above it).
    ground_height: float = 0.0
    # A foot's trust ramps from 0 to 1 over this time after its touchdown [s].
    trust_ramp: float = 0.02
    # Slip gate: a contact foot whose still-foot velocity is farther than this many
    # standard deviations from the predicted base velocity loses trust as the square of
    # the ratio [-]; 0: no gate.
    slip_gate: float = 3.0
    # Initial standard deviations of the base velocity [m/s] and of the feet relative to
    # the base [m] (the position and attitude start from the initial state).
    initial_velocity_std: float = 0.1
    initial_foot_std: float = 0.01
    # -- contacts --
    # Vertical ground force on a foot at which the force alone says "contact" with
    # probability 0.5 [N], and the logistic's width [N].
    contact_force_threshold: float = 15.0
    contact_force_width: float = 5.0
    # Prior probability of contact for a foot the gait schedules in stance (1 minus it
    # for a scheduled swing) [-], in (0, 1).
    schedule_confidence: float = 0.8
    # Hysteresis on the fused probability: contact is declared above contact_on and
    # released below contact_off [-].
    contact_on: float = 0.7
    contact_off: float = 0.3
    # Subtract the legs' own gravity torques from the measured ones (when the robot's
    # model has the legs' inertia).
    leg_gravity: bool = True

    _NONNEGATIVE = ("attitude_kp", "attitude_ki", "acceleration_cutoff_hz", "accel_gate", "accel_noise",
                    "position_process_noise", "foot_height_noise", "trust_ramp", "slip_gate")
    _POSITIVE = ("foot_process_noise", "swing_foot_process_noise", "kinematic_position_noise",
                 "kinematic_velocity_noise", "initial_velocity_std", "initial_foot_std",
                 "contact_force_width")

    def validate(self) -> None:
        """Raise ValueError naming the first bad field."""
        for name in self._NONNEGATIVE + self._POSITIVE + (
                "ground_height", "contact_force_threshold", "schedule_confidence",
                "contact_on", "contact_off"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number, got {value!r}")
        for name in self._NONNEGATIVE:
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in self._POSITIVE:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("schedule_confidence", "contact_on", "contact_off"):
            if not 0 < getattr(self, name) < 1:
                raise ValueError(f"{name} must be in (0, 1), got {getattr(self, name)}")
        if not self.contact_off <= self.contact_on:
            raise ValueError(f"contact_off must be <= contact_on, got {self.contact_off} > "
                             f"{self.contact_on}")
        if not isinstance(self.leg_gravity, bool):
            raise ValueError(  # noqa: TRY004 (bad config: a ValueError, as the others)
                f"leg_gravity must be true or false, got {self.leg_gravity!r}")


@dataclass(frozen=True)
class Measurements:
    """One tick's sensor readings (canonical joint order: legs FL, FR, RL, RR)."""

    accel: np.ndarray  # (3,) specific force in the IMU (= base) frame [m/s^2]
    gyro: np.ndarray  # (3,) angular velocity in the IMU frame [rad/s]
    joint_q: np.ndarray  # (12,) [rad]
    joint_v: np.ndarray  # (12,) [rad/s]
    joint_tau: np.ndarray  # (12,) measured joint torques [N m]
    stance: np.ndarray  # (4,) the gait schedule: 1 stance, 0 swing


def _measurement_matrices() -> np.ndarray:
    """(3, 9, 6) C per axis: rows 0-3 ``p - p_Fi``, row 4 ``v``, rows 5-8 ``p_Fi`` (z only;
    zero rows for x and y, which have no height measurement)."""
    C = np.zeros((3, _N_Y, _N_KF))
    for a in range(3):
        for i in range(4):
            C[a, i, 0], C[a, i, 2 + i] = 1.0, -1.0
            if a == 2:
                C[a, 5 + i, 2 + i] = 1.0
        C[a, 4, 1] = 1.0
    return C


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
    """

    def __init__(self, config: KinematicInertialConfig, geometry: LegGeometry, period: float,
                 inertia: LegInertia | None = None, layout: VectorLayout = STATE,
                 velocity_cutoff_hz: float = 60.0):
        config.validate()
        if not period > 0:
            raise ValueError(f"period must be > 0, got {period}")
        if not velocity_cutoff_hz >= 0:
            raise ValueError(f"velocity_cutoff_hz must be >= 0, got {velocity_cutoff_hz}")
        self.config, self.geometry, self.period, self.layout = config, geometry, period, layout
        self._inertia = inertia if config.leg_gravity else None
        c, dt = config, period
        self._C = _measurement_matrices()
        self._Ct = np.ascontiguousarray(self._C.transpose(0, 2, 1))
        # Process noise per tick: base position, velocity (accelerometer noise), feet.
        self._q_p = c.position_process_noise ** 2 * dt
        self._q_v = c.accel_noise ** 2 * dt
        self._q_f = c.foot_process_noise ** 2 * dt
        self._q_swing = c.swing_foot_process_noise ** 2 * dt
        self._r_p = c.kinematic_position_noise ** 2
        self._r_v = c.kinematic_velocity_noise ** 2
        self._r_h = c.foot_height_noise ** 2
        self._foot_z = c.ground_height + geometry.foot_radius
        self._alpha = _low_pass_gain(velocity_cutoff_hz, dt)
        # The dirty derivative of the velocity: a_ref = (alpha / dt) (v - v_lp).
        self._alpha_a = _low_pass_gain(c.acceleration_cutoff_hz, dt) \
            if c.acceleration_cutoff_hz > 0 else 0.0
        s = FILTER_STATE
        self._kf, self._cov = s.kf, s.cov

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
        F = FILTER_STATE
        c, dt = self.config, self.period
        st = s.tolist() if isinstance(s, np.ndarray) else list(s)
        gyro, accel = _floats(m.gyro), _floats(m.accel)
        if not math.isfinite(sum(gyro) + sum(accel)):
            return np.array(st)  # a lost IMU sample: hold the estimate

        # Attitude: Mahony's filter.
        qw, qx, qy, qz = st[F.quat]
        bx, by, bz = st[F.gyro_bias]
        r = quat_to_rotation_floats((qw, qx, qy, qz))
        wx, wy, wz = gyro[0] - bx, gyro[1] - by, gyro[2] - bz
        w_B = (wx, wy, wz)  # bias-corrected rate, for the kinematics
        ax, ay, az = accel
        n = math.sqrt(ax * ax + ay * ay + az * az)
        # The specific force expected in world: gravity's up plus the base's acceleration.
        vk = st[self._kf]
        vl = st[F.v_lp]
        ka = self._alpha_a / dt
        ex, ey, ez = ka * (vk[1] - vl[0]), ka * (vk[7] - vl[1]), ka * (vk[13] - vl[2]) + GRAVITY
        vx = r[0] * ex + r[3] * ey + r[6] * ez  # ... in B: R^T (a_ref + g e_z)
        vy = r[1] * ex + r[4] * ey + r[7] * ez
        vz = r[2] * ex + r[5] * ey + r[8] * ez
        nv = math.sqrt(vx * vx + vy * vy + vz * vz)
        weight = 0.0
        if c.accel_gate > 0 and n > 0:
            # Less weight as the base accelerates: its estimate is then less sure.
            a_lin = math.sqrt(ex * ex + ey * ey + (ez - GRAVITY) ** 2)
            weight = max(0.0, 1.0 - (abs(n - nv) + 0.5 * a_lin) / (c.accel_gate * GRAVITY))
        if weight > 0:
            ux, uy, uz = ax / n, ay / n, az / n  # measured direction, in B
            vx, vy, vz = vx / nv, vy / nv, vz / nv  # estimated direction, in B
            ex, ey, ez = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            # Only roll and pitch: the part of e about the vertical (R^T e_z), which the
            # accelerometer cannot tell but the compensation's errors can put there, is
            # dropped, so yaw is the gyro's alone.
            ez_up = ex * r[6] + ey * r[7] + ez * r[8]
            ex, ey, ez = ex - ez_up * r[6], ey - ez_up * r[7], ez - ez_up * r[8]
            kp, ki = c.attitude_kp * weight, c.attitude_ki * weight * dt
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
        quat = (qw / nq, qx / nq, qy / nq, qz / nq)
        r = quat_to_rotation_floats(quat)

        # Legs: kinematics, ground forces and contacts.
        q12, qd12 = _floats(m.joint_q), _floats(m.joint_v)
        tau, stance = _floats(m.joint_tau), _floats(m.stance)
        p_BF, J = foot_positions_and_jacobians(q12, self.geometry)
        if self._inertia is not None:
            gw = self._inertia.gravity_W
            g_B = tuple(r[k] * gw[0] + r[3 + k] * gw[1] + r[6 + k] * gw[2] for k in range(3))
            tau_g = leg_gravity_torques(q12, g_B, self._inertia, self.geometry)
            tau = [a - b for a, b in zip(tau, tau_g)]
        contact = st[F.contact]
        touchdown = st[F.touchdown]
        prob = []
        trust = []
        y_p, v_feet = [], []
        rf = self.geometry.foot_radius
        for i in range(4):
            j = 3 * i
            Ji = J[i]
            f_z = _vertical_foot_force(Ji, tau[j:j + 3], r)
            p_i = fused_contact_probability(f_z, stance[i] > 0.5, c)
            prob.append(p_i)
            if contact[i] > 0.5:
                if p_i < c.contact_off:
                    contact[i] = 0.0
            elif p_i > c.contact_on:
                contact[i], touchdown[i] = 1.0, t
            tr = contact[i] * (1.0 if c.trust_ramp <= 0 else
                               min(1.0, max(0.0, (t - touchdown[i]) / c.trust_ramp)))
            trust.append(tr)
            px, py, pz = p_BF[i]
            # World offset of the foot from the base: R p_BF.
            y_p.append((r[0] * px + r[1] * py + r[2] * pz,
                        r[3] * px + r[4] * py + r[5] * pz,
                        r[6] * px + r[7] * py + r[8] * pz))
            if tr > 0:
                # A still foot: v = -R (omega x p_BF + J qdot), for the foot's center.
                d0, d1, d2 = qd12[j:j + 3]
                ox, oy, oz = w_B
                ux = oy * pz - oz * py + Ji[0] * d0 + Ji[1] * d1 + Ji[2] * d2
                uy = oz * px - ox * pz + Ji[3] * d0 + Ji[4] * d1 + Ji[5] * d2
                uz = ox * py - oy * px + Ji[6] * d0 + Ji[7] * d1 + Ji[8] * d2
                # The foot sphere rolls: its lowest point is still, its center moves at
                # r w_shank x e_z (w_shank: the base's rate plus the leg's joints').
                g0, g1, g2 = self.geometry.axis_signs[i]
                a0, b12 = g0 * q12[j], g1 * d1 + g2 * d2
                sx, sy, sz = ox + g0 * d0, oy + math.cos(a0) * b12, oz + math.sin(a0) * b12
                wsx = r[0] * sx + r[1] * sy + r[2] * sz
                wsy = r[3] * sx + r[4] * sy + r[5] * sz
                v_feet.append((i, -(r[0] * ux + r[1] * uy + r[2] * uz - rf * wsy),
                               -(r[3] * ux + r[4] * uy + r[5] * uz + rf * wsx),
                               -(r[6] * ux + r[7] * uy + r[8] * uz)))

        # Position and velocity: the Kalman filter, three axes in one batch.
        u = (r[0] * ax + r[1] * ay + r[2] * az,
             r[3] * ax + r[4] * ay + r[5] * az,
             r[6] * ax + r[7] * ay + r[8] * az - GRAVITY)
        arr = np.array(s, dtype=float)
        x = arr[self._kf].reshape(3, _N_KF)  # views of arr
        P = arr[self._cov].reshape(3, _N_KF, _N_KF)
        h = 0.5 * dt * dt
        x[:, :2] += [(dt * vk[6 * k + 1] + h * u[k], dt * u[k]) for k in range(3)]
        P[:, 0, :] += dt * P[:, 1, :]
        P[:, :, 0] += dt * P[:, :, 1]
        # A foot whose velocity disagrees with the prediction beyond the gate slips (or
        # is not in contact): its trust falls as 1 / (its Mahalanobis distance)^2.
        v_pred = [vk[6 * k + 1] + dt * u[k] for k in range(3)]
        s_v = [P[k, 1, 1] + self._q_v + self._r_v for k in range(3)]
        v_sum, w_sum, gate2 = [0.0, 0.0, 0.0], 0.0, c.slip_gate ** 2
        for i, vx, vy, vz in v_feet:
            tr = trust[i]
            if gate2 > 0:
                m2 = ((vx - v_pred[0]) ** 2 / s_v[0] + (vy - v_pred[1]) ** 2 / s_v[1]
                      + (vz - v_pred[2]) ** 2 / s_v[2])
                if m2 > gate2:
                    tr *= gate2 / m2
                    trust[i] = tr
            v_sum[0] += tr * vx
            v_sum[1] += tr * vy
            v_sum[2] += tr * vz
            w_sum += tr
        # The diagonals, as strided views of the flat covariances (no fancy indexing).
        P.reshape(3, _N_KF * _N_KF)[:, ::_N_KF + 1] += [self._q_p, self._q_v] + [
            self._q_f * tr + self._q_swing * (1.0 - tr) for tr in trust]
        if w_sum > 0:
            v_meas, r_v = [v / w_sum for v in v_sum], self._r_v / w_sum
        else:  # no foot in contact: no velocity measurement (the residual is zero)
            v_meas, r_v = v_pred, 1.0
        r_p = self._r_p
        y = [[-y_p[0][k], -y_p[1][k], -y_p[2][k], -y_p[3][k], v_meas[k], 0.0, 0.0, 0.0, 0.0]
             for k in range(3)]
        rd = [[r_p, r_p, r_p, r_p, r_v, 1.0, 1.0, 1.0, 1.0] for _ in range(2)]
        if self._r_h > 0:
            y[2][5:] = [self._foot_z] * 4
            rd.append([r_p, r_p, r_p, r_p, r_v] + [self._r_h / max(tr, _MIN_TRUST)
                                                   for tr in trust])
        else:
            y[2][5:] = x[2, 2:].tolist()
            rd.append(rd[0])
        y, rd = np.array(y), np.array(rd)
        x, P = self._kf_update(x, P, y, rd)

        # The outputs' filtered velocities.
        a = self._alpha
        ox, oy, oz = w_B
        w_W = (r[0] * ox + r[1] * oy + r[2] * oz,
               r[3] * ox + r[4] * oy + r[5] * oz,
               r[6] * ox + r[7] * oy + r[8] * oz)
        ws = st[F.w]
        qds = st[F.qd]
        aa = self._alpha_a
        arr[F.quat] = quat
        arr[F.gyro_bias] = (bx, by, bz)
        arr[self._kf] = x.reshape(-1)
        arr[self._cov] = P.reshape(-1)
        arr[F.w] = [ws[k] + a * (w_W[k] - ws[k]) for k in range(3)]
        arr[F.v_lp] = [vl[k] + aa * (vk[1 + 6 * k] - vl[k]) for k in range(3)]
        arr[F.qd] = [qds[k] + a * (qd12[k] - qds[k]) for k in range(12)]
        arr[F.contact.start:F.probability.stop] = contact + touchdown + prob
        return arr

    def _kf_update(self, x: np.ndarray, P: np.ndarray, y: np.ndarray, rd: np.ndarray):
        """The batched measurement update of the three axes' filters: ``x`` (3, 6), ``P``
        (3, 6, 6), measurements ``y`` (3, 9) of variances ``rd`` (3, 9)."""
        C, Ct = self._C, self._Ct
        PCt = P @ Ct  # (3, 6, 9)
        S = C @ PCt
        S.reshape(3, _N_Y * _N_Y)[:, ::_N_Y + 1] += rd
        Kt = np.linalg.solve(S, PCt.transpose(0, 2, 1))  # (3, 9, 6) = K^T
        resid = y - (C @ x[:, :, None])[:, :, 0]
        x = x + (resid[:, None, :] @ Kt)[:, 0, :]
        P = P - PCt @ Kt
        P = 0.5 * (P + P.transpose(0, 2, 1))
        return x, P

    # -- outputs ----------------------------------------------------------------------
    def estimate(self, s: np.ndarray, joint_q: np.ndarray) -> np.ndarray:
        """The estimated state (``layout``) of the filter state ``s`` and the encoders'
        joint angles."""
        F, L = FILTER_STATE, self.layout
        x = np.empty(L.size)
        kf = s[F.kf].reshape(3, _N_KF)
        x[L.quat] = s[F.quat]
        x[L.p] = kf[:, 0]
        x[L.q] = joint_q
        x[L.w] = s[F.w]
        x[L.v] = kf[:, 1]
        x[L.qd] = s[F.qd]
        return x

    @staticmethod
    def feet_world(s: np.ndarray) -> np.ndarray:
        """(4, 3) the KF's foot centers in world [m]."""
        return s[FILTER_STATE.kf].reshape(3, _N_KF)[:, 2:].T.copy()


def _floats(v) -> list:
    """A vector as a list of floats (an array's ``tolist``)."""
    return v.tolist() if isinstance(v, np.ndarray) else [float(a) for a in v]


def _low_pass_gain(cutoff_hz: float, period: float) -> float:
    """Gain of the first-order low-pass ``y += alpha (u - y)`` (1: none, at cutoff 0)."""
    return 1.0 if cutoff_hz <= 0 else 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period)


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
    if not math.isfinite(f_z):
        return prior
    z = (f_z - c.contact_force_threshold) / c.contact_force_width
    z = min(max(z, -50.0), 50.0)
    p_force = 1.0 / (1.0 + math.exp(-z))
    num = prior * p_force
    return num / (num + (1.0 - prior) * (1.0 - p_force))
