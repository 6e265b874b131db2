"""Joint torques of the paper's Eqs. (6)-(8) and their gains (plain floats: they run at
500 Hz)."""

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from drake_qmpc.core.centroidal import VARIANTS
from drake_qmpc.core.jit import jitable, njit, writable
from drake_qmpc.core.layout import LEG_REFERENCE, STATE, VectorLayout
from drake_qmpc.core.leg_formulas import foot_and_jacobian
from drake_qmpc.core.leg_kinematics import LegGeometry
from drake_qmpc.core.model import LegInertia
from drake_qmpc.core.so3 import quat_to_rotation_floats
from drake_qmpc.core.variant_settings import (
    apply_variant_settings,
    validate_variant_settings,
    variant_settings_class,
)

_Q_REF, _QD_REF = LEG_REFERENCE.q_ref.start, LEG_REFERENCE.qd_ref.start
_P_FOOT, _V_FOOT = LEG_REFERENCE.p_foot.start, LEG_REFERENCE.v_foot.start
_STANCE = LEG_REFERENCE.stance.start


@dataclass
class TorqueParams:
    """Gains of the joint PD (7), the swing-leg impedance and the output limits.

    Per-joint values are [abad, hip pitch, knee], the same for every leg.
    :class:`TorqueGains` adds the per-variant settings.
    """

    # Update period of the zero-order-held torque [s] (500 Hz; 0.001 for 1 kHz).
    period: float = 0.002
    # Stance-leg joint PD of Eq. (7): K_p^q [N m/rad] and K_d^q [N m s/rad].
    kp_stance: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    kd_stance: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    # Swing-leg joint PD [N m/rad], [N m s/rad].
    kp_swing: list[float] = field(default_factory=lambda: [10.0, 10.0, 10.0])
    kd_swing: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])
    # Swing-leg Cartesian impedance on the foot, in the base frame: stiffness [N/m],
    # damping [N s/m] per axis (x, y, z).
    kp_cartesian: list[float] = field(default_factory=lambda: [500.0, 500.0, 500.0])
    kd_cartesian: list[float] = field(default_factory=lambda: [10.0, 10.0, 10.0])
    # Effort limit |tau| <= effort_limit [N m] on every joint; None: each joint's actuator
    # limit from the robot's model (the robot YAML's or its URDF's).
    effort_limit: float | None = None
    # Joint damping used when an input is not finite [N m s/rad].
    safe_damping: float = 1.0
    # Leg gravity compensation: true adds to every leg, stance and swing, the joint torques
    # that hold its own links against gravity with the base fixed (from the model's leg
    # inertia and the estimated attitude; see leg_gravity_torques); false leaves it out,
    # as the paper's massless-leg model does (table1).
    gravity_compensation: bool = False

    def validate(self) -> None:
        if not self.period > 0:
            raise ValueError(f"period must be > 0, got {self.period}")
        for name in ("kp_stance", "kd_stance", "kp_swing", "kd_swing", "kp_cartesian",
                     "kd_cartesian"):
            val = np.asarray(getattr(self, name), dtype=float)
            if val.shape != (3,) or np.any(val < 0) or not np.all(np.isfinite(val)):
                raise ValueError(f"{name} must be 3 nonnegative numbers, got {getattr(self, name)}")
        if self.effort_limit is not None and not self.effort_limit > 0:
            raise ValueError(f"effort_limit must be > 0, got {self.effort_limit}")
        if not isinstance(self.gravity_compensation, bool):
            raise ValueError(f"gravity_compensation must be true or false, got "
                             f"{self.gravity_compensation!r}")


#: A partial TorqueParams (None = not set): one MPC variant's own gains. (``effort_limit:
#: null`` reads as "not set": a variant's settings cannot reset it to the model's limits.)
TorqueVariantSettings = variant_settings_class(TorqueParams, "TorqueVariantSettings")


@dataclass
class TorqueGains(TorqueParams):
    """:class:`TorqueParams` with per-variant settings (``torque.variants: {mit: {kd_stance:
    [...]}}`` in a scenario YAML); :meth:`resolved` gives the gains one variant runs with."""

    # Per-variant settings: MPC variant name -> the gains it uses instead of the shared ones.
    variants: dict[str, TorqueVariantSettings] = field(default_factory=dict)

    def validate(self) -> None:
        super().validate()
        validate_variant_settings(self, TorqueParams, VARIANTS)

    def resolved(self, variant: str) -> "TorqueGains":
        """The gains of ``variant``: its settings over the shared ones, no variants left."""
        settings = self.variants.get(variant)
        if settings is None:
            return dataclasses.replace(self, variants={})
        return apply_variant_settings(self, settings, variants={})


def leg_gravity_torques(q12, g_B, inertia: LegInertia, geom: LegGeometry) -> list[float]:
    """The joint torques that hold the legs' own links against gravity, the base fixed.

    ``tau_g = -sum_b J_b^T (m_b g_B)`` per joint, over the leg's stages b the joint moves
    (:class:`~drake_qmpc.core.model.LegInertia`), ``J_b`` the Jacobian of stage b's center
    of mass in the base frame: minus the leg entries of the plant's gravity generalized
    forces. On plain floats, leg by leg (it runs at 500 Hz).

    Args:
        q12: (12,) joint angles in leg order [rad] (an array or a list).
        g_B: the gravity vector in the base frame, ``R_WB^T g_W`` [m/s^2] (3 numbers).
        inertia: the legs' masses and centers of mass.
        geom: the legs' kinematics (the joints' offsets and axis signs).

    Returns:
        12 joint torques in leg order [N m].
    """
    q = q12 if type(q12) is list else np.asarray(q12, dtype=float).reshape(-1).tolist()
    gx, gy, gz = g_B
    out = []
    for i, c in enumerate(leg_gravity_constants(inertia, geom)):
        j = 3 * i
        out += _leg_gravity(q[j], q[j + 1], q[j + 2], gx, gy, gz, c)
    return out


def leg_gravity_constants(inertia: LegInertia, geom: LegGeometry) -> tuple[tuple, ...]:
    """Per leg, the constants :func:`_leg_gravity` unpacks (19 floats): the axis signs,
    the stages' masses, their centers of mass, the hip and knee offsets. Kept on
    ``inertia`` for the last ``geom`` (by identity: hashing the two dataclasses at 500 Hz
    would cost more than the formula)."""
    cached = inertia.__dict__.get("_gravity_constants")
    if cached is not None and cached[0] is geom:
        return cached[1]
    consts = _gravity_constants(inertia, geom)
    object.__setattr__(inertia, "_gravity_constants", (geom, consts))
    return consts


def _gravity_constants(inertia: LegInertia, geom: LegGeometry) -> tuple[tuple, ...]:
    out = []
    for i in range(4):
        (_, r0y, r0z), (r1x, r1y, r1z), (r2x, r2y, r2z) = inertia.coms[i]
        _, dhy, dhz = geom.hip_offsets[i]
        out.append(tuple(float(v) for v in (*geom.axis_signs[i], *inertia.masses[i], r0y, r0z,
                                            r1x, r1y, r1z, r2x, r2y, r2z, dhy, dhz,
                                            *geom.knee_offsets[i])))
    return tuple(out)


@jitable
def _leg_gravity(q0: float, q1: float, q2: float, gx: float, gy: float, gz: float, c):
    """One leg's gravity torques (3 floats) at the angles (q0, q1, q2), gravity (gx, gy,
    gz) in B, with the constants ``c`` of :func:`leg_gravity_constants` (plain floats:
    the same source runs compiled in :mod:`drake_qmpc.core.kinematic_inertial`)."""
    s0, s1, s2, m0, m1, m2, r0y, r0z, r1x, r1y, r1z, r2x, r2y, r2z, dhy, dhz, dkx, dky, dkz = c
    a0, a1 = s0 * q0, s1 * q1
    a12 = a1 + s2 * q2
    c0, n0 = math.cos(a0), math.sin(a0)
    c1, n1 = math.cos(a1), math.sin(a1)
    c12, n12 = math.cos(a12), math.sin(a12)
    # Gravity in the ab/ad joint's rotated frame, Rx(a0)^T g_B (x unchanged); there the
    # hip and knee turn about y, Ry(a) (x, z) = (x c + z s, z c - x s).
    hy, hz = c0 * gy + n0 * gz, c0 * gz - n0 * gy
    e1x, e1z = r1x * c1 + r1z * n1, r1z * c1 - r1x * n1  # thigh CoM from the hip
    tx, tz = dkx * c1 + dkz * n1, dkz * c1 - dkx * n1  # knee from the hip
    e2x, e2z = r2x * c12 + r2z * n12, r2z * c12 - r2x * n12  # shank CoM from the knee
    v2x, v2z = tx + e2x, tz + e2z  # shank CoM from the hip
    # Gravity's moment about y of m g at v: m (v_z g_x - v_x g_z); about x of the leg's
    # first moment (from the ab/ad joint): y_s g_z - z_s g_y.
    k2 = s2 * m2 * (e2z * gx - e2x * hz)
    k1 = s1 * (m1 * (e1z * gx - e1x * hz) + m2 * (v2z * gx - v2x * hz))
    ys = m0 * r0y + m1 * (dhy + r1y) + m2 * (dhy + dky + r2y)
    zs = m0 * r0z + m1 * (dhz + e1z) + m2 * (dhz + v2z)
    return (s0 * (zs * hy - ys * hz), -k1, -k2)


class TorqueLaw:
    """Eqs. (6)-(8) for one robot and its gains, as one compiled kernel per 500 Hz tick.

    The gains, the legs' kinematic constants and the gravity-compensation constants are
    turned into arrays once; :meth:`__call__` runs :func:`_torque_tick` (a
    :func:`~drake_qmpc.core.jit.njit` kernel whose plain-Python source is the formula,
    tested against it) on the tick's three inputs.

    Args:
        gains: the gains.
        geom: the legs' kinematics; layout: the layout of the estimated state.
        effort_limits: the limits when ``gains.effort_limit`` is not set (a number or one
            per joint [N m], the robot's actuators').
        inertia: the legs' mass distribution (the model's ``leg_inertia``); needed with
            ``gains.gravity_compensation``.
    """

    def __init__(self, gains: TorqueGains, geom: LegGeometry, layout: VectorLayout = STATE,
                 effort_limits=None, inertia: LegInertia | None = None):
        self._gains = np.array([gains.kp_stance, gains.kd_stance, gains.kp_swing,
                                gains.kd_swing, gains.kp_cartesian, gains.kd_cartesian],
                               dtype=float)
        self._fk = geom._fk_array
        if gains.gravity_compensation:
            if inertia is None:
                raise ValueError("gravity_compensation needs the legs' inertia (the model's "
                                 "leg_inertia)")
            self._grav = np.array(leg_gravity_constants(inertia, geom), dtype=float)
            self._g_W = np.array(inertia.gravity_W, dtype=float)
        else:
            self._grav, self._g_W = np.zeros((0, 19)), np.zeros(3)
        lim = gains.effort_limit if gains.effort_limit is not None else effort_limits
        self._limits = None if lim is None else np.broadcast_to(
            np.asarray(lim, dtype=float), (12,)).copy()
        self._quat, self._q, self._qd = layout.quat.start, layout.q.start, layout.qd.start
        self._damping = float(gains.safe_damping)

    def unclipped(self, x, leg_ref, forces) -> np.ndarray:
        """:func:`joint_torques`: the torques (12,) [N m], not clipped, not guarded."""
        out = np.empty(12)
        _joint_torques_into(writable(x), writable(leg_ref), writable(forces), self._quat,
                            self._q, self._qd, self._gains, self._fk, self._grav, self._g_W,
                            out)
        return out

    def __call__(self, x, leg_ref, forces, previous, has_good: bool, out) -> bool:
        """:func:`guarded_torques` into ``out`` (12,); returns whether it was a fault."""
        if self._limits is None:
            raise ValueError("no effort limit: set gains.effort_limit or pass effort_limits")
        return _torque_tick(writable(x), writable(leg_ref), writable(forces), self._quat,
                            self._q, self._qd, self._gains, self._fk, self._grav, self._g_W,
                            self._limits, writable(previous), bool(has_good), self._damping,
                            out)


def _joint_torques_into(x, ref, f, quat0, q0, qd0, gains, fk, grav, g_W, out) -> None:
    """The kernel of :func:`joint_torques` into ``out`` (12,): the state's quaternion,
    joint angles and rates at ``quat0``, ``q0``, ``qd0``; ``gains`` (6, 3) the rows
    kp_stance, kd_stance, kp_swing, kd_swing, kp_cartesian, kd_cartesian; ``fk`` (4, 13)
    the legs' constants; ``grav`` (4, 19) the :func:`leg_gravity_constants` (0 rows: no
    compensation) and ``g_W`` gravity in world."""
    r = quat_to_rotation_floats((x[quat0], x[quat0 + 1], x[quat0 + 2], x[quat0 + 3]))
    comp = grav.shape[0] > 0
    gx = gy = gz = 0.0
    cg = (0.0, 0.0, 0.0)
    if comp:
        gx = r[0] * g_W[0] + r[3] * g_W[1] + r[6] * g_W[2]
        gy = r[1] * g_W[0] + r[4] * g_W[1] + r[7] * g_W[2]
        gz = r[2] * g_W[0] + r[5] * g_W[1] + r[8] * g_W[2]
    for i in range(4):
        j = 3 * i
        p, J = foot_and_jacobian(x[q0 + j], x[q0 + j + 1], x[q0 + j + 2], fk[i], True)
        stance = ref[_STANCE + i] > 0.5
        row = 0 if stance else 2
        if stance:
            # Eq. (8): tau_ff = -J^T f with J = R J_B, i.e. -J_B^T (R^T f).
            fx, fy, fz = f[j], f[j + 1], f[j + 2]
            g = (-(r[0] * fx + r[3] * fy + r[6] * fz), -(r[1] * fx + r[4] * fy + r[7] * fz),
                 -(r[2] * fx + r[5] * fy + r[8] * fz))
        else:
            # Swing: the foot impedance force J_B^T f_imp, in the base frame.
            u0, u1, u2 = x[qd0 + j], x[qd0 + j + 1], x[qd0 + j + 2]
            g = (gains[4, 0] * (ref[_P_FOOT + j] - p[0])
                 + gains[5, 0] * (ref[_V_FOOT + j] - (J[0] * u0 + J[1] * u1 + J[2] * u2)),
                 gains[4, 1] * (ref[_P_FOOT + j + 1] - p[1])
                 + gains[5, 1] * (ref[_V_FOOT + j + 1] - (J[3] * u0 + J[4] * u1 + J[5] * u2)),
                 gains[4, 2] * (ref[_P_FOOT + j + 2] - p[2])
                 + gains[5, 2] * (ref[_V_FOOT + j + 2] - (J[6] * u0 + J[7] * u1 + J[8] * u2)))
        if comp:
            cg = _leg_gravity(x[q0 + j], x[q0 + j + 1], x[q0 + j + 2], gx, gy, gz, grav[i])
        for k in range(3):
            fb = gains[row, k] * (ref[_Q_REF + j + k] - x[q0 + j + k]) + \
                gains[row + 1, k] * (ref[_QD_REF + j + k] - x[qd0 + j + k])  # Eq. (7)
            tau = fb + (J[k] * g[0] + J[3 + k] * g[1] + J[6 + k] * g[2])
            out[j + k] = tau + cg[k] if comp else tau


def _torque_tick(x, ref, f, quat0, q0, qd0, gains, fk, grav, g_W, limits, previous,
                 has_good, damping, out) -> bool:
    """The kernel of :func:`guarded_torques` into ``out``; returns the fault flag."""
    fault = False
    for a in (x, ref, f):
        for v in a:
            if not math.isfinite(v):
                fault = True
    if not fault:
        _joint_torques_into(x, ref, f, quat0, q0, qd0, gains, fk, grav, g_W, out)
        for k in range(12):
            if not math.isfinite(out[k]):
                fault = True
    if fault:
        for k in range(12):
            if has_good:
                out[k] = previous[k]
            else:
                v = x[qd0 + k]
                out[k] = -damping * (v if math.isfinite(v) else 0.0)
    for k in range(12):
        out[k] = min(max(out[k], -limits[k]), limits[k])
    return fault


_joint_torques_into = jitable(_joint_torques_into)
_torque_tick = njit(_torque_tick)


def joint_torques(x: np.ndarray, leg_ref: np.ndarray, forces: np.ndarray, gains: TorqueGains,
                  geom: LegGeometry, layout: VectorLayout = STATE,
                  inertia: LegInertia | None = None) -> np.ndarray:
    """Eqs. (6)-(8) for stance legs, PD plus foot impedance for swing legs, unclipped.

    ``tau = tau_fb + tau_ff`` per joint: the joint PD of Eq. (7),
    ``tau_fb = K_p (q_ref - q) + K_d (qdot_ref - qdot)``, plus, for a stance leg, Eq. (8)
    ``tau_ff = -J^T f`` (J the foot Jacobian in world, f the MPC's force of the ground on
    the foot), and for a swing leg ``J_B^T f_imp`` with the Cartesian foot impedance
    ``f_imp = K_p^c (p_ref - p) + K_d^c (v_ref - J_B qdot)`` in the base frame. With
    ``gains.gravity_compensation``, every leg also gets :func:`leg_gravity_torques` at the
    estimated attitude (``-J^T f`` balances the ground's force on a stance foot, not the
    weight of the links between the joints and the foot).

    Args:
        x: estimated state (the plant layout ``layout``).
        leg_ref: (52,) the ``leg_reference`` (:data:`~drake_qmpc.core.layout.LEG_REFERENCE`).
        forces: (12,) f_opt per foot in world [N] (ground on foot).
        gains: the gains.
        geom: the legs' kinematics; layout: the layout of ``x``.
        inertia: the legs' mass distribution (the model's ``leg_inertia``); needed with
            ``gains.gravity_compensation``.

    Returns:
        (12,) joint torques in leg order [N m].
    """
    return TorqueLaw(gains, geom, layout, inertia=inertia).unclipped(x, leg_ref, forces)


def guarded_torques(x: np.ndarray, leg_ref: np.ndarray, forces: np.ndarray,
                    gains: TorqueGains,
                    previous: np.ndarray, has_good: bool,
                    geom: LegGeometry, layout: VectorLayout = STATE,
                    effort_limits=None, inertia: LegInertia | None = None
                    ) -> tuple[np.ndarray, bool]:
    """:func:`joint_torques` clipped to the effort limits, never non-finite.

    The limits are ``gains.effort_limit`` if set, else ``effort_limits`` (a number or one
    per joint [N m], the robot's actuators'); one of them must be given. ``inertia`` as
    for :func:`joint_torques`. (The :class:`TorqueLaw` of these arguments, once.)

    If an input or the result is not finite, the last good command ``previous`` is held,
    or, before there is one (``has_good`` False), the joints are damped with
    ``gains.safe_damping``.

    Returns:
        The torques (12,) [N m] and whether this update was a fault.
    """
    out = np.empty(12)
    law = TorqueLaw(gains, geom, layout, effort_limits, inertia)
    fault = law(x, leg_ref, forces, previous, has_good, out)
    return out, bool(fault)
