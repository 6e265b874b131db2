"""The formulas of one 3-DoF leg, on plain floats.

Forward kinematics and the Jacobian (:func:`foot_and_jacobian`), the analytic inverse
kinematics (:func:`leg_angles`) and the damped least squares of the joint velocities
(:func:`damped_least_squares`) of one leg, with the per-leg constants that
:class:`~drake_qmpc.core.leg_kinematics.LegGeometry` computes once. The model, its
conventions and the all-legs functions built on these are
:mod:`drake_qmpc.core.leg_kinematics`'s.

Plain floats and tuples, no numpy and no exceptions caught by class: the same source runs
as Python and, where marked :func:`~drake_qmpc.core.jit.jitable`, compiled into the 500 Hz
kernels (:mod:`drake_qmpc.core.jit`).
"""

from __future__ import annotations

import math

from drake_qmpc.core.jit import jitable
from drake_qmpc.core.so3 import wrap_angle_float

_FAR_TARGET = 10.0  # IK targets farther than this from the hip are shrunk to it [m].


@jitable
def damped_least_squares(J, v, damping: float) -> tuple[float, float, float]:
    """(J^T J + damping I)^-1 J^T v for a row-major (9,) J, by a 3x3 Cholesky."""
    a0, a1, a2, b0, b1, b2, c0, c1, c2 = J
    v0, v1, v2 = v
    m00 = a0 * a0 + b0 * b0 + c0 * c0 + damping
    m01 = a0 * a1 + b0 * b1 + c0 * c1
    m02 = a0 * a2 + b0 * b2 + c0 * c2
    m11 = a1 * a1 + b1 * b1 + c1 * c1 + damping
    m12 = a1 * a2 + b1 * b2 + c1 * c2
    m22 = a2 * a2 + b2 * b2 + c2 * c2 + damping
    r0 = a0 * v0 + b0 * v1 + c0 * v2
    r1 = a1 * v0 + b1 * v1 + c1 * v2
    r2 = a2 * v0 + b2 * v1 + c2 * v2
    # Not positive definite (only for a non-finite input: damping > 0): NaN out.
    if not m00 > 0.0:
        return (math.nan, math.nan, math.nan)
    l00 = math.sqrt(m00)
    l10, l20 = m01 / l00, m02 / l00
    d1 = m11 - l10 * l10
    if not d1 > 0.0:
        return (math.nan, math.nan, math.nan)
    l11 = math.sqrt(d1)
    l21 = (m12 - l20 * l10) / l11
    d2 = m22 - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        return (math.nan, math.nan, math.nan)
    l22 = math.sqrt(d2)
    y0 = r0 / l00
    y1 = (r1 - l10 * y0) / l11
    y2 = (r2 - l20 * y0 - l21 * y1) / l22
    x2 = y2 / l22
    x1 = (y1 - l21 * x2) / l11
    x0 = (y0 - l10 * x1 - l20 * x2) / l00
    return (x0, x1, x2)


# A vector (x, z) of the x-z plane is taken as the complex number z + i x: then Ry(a) is
# the product with e^{i a}, and its angle is atan2(x, z).


#: What :func:`foot_and_jacobian` returns for a Jacobian not asked for (a tuple, as a
#: Jacobian, so that the compiled twin of :mod:`drake_qmpc.core.jit` has one return type).
_NO_JACOBIAN = (math.nan,) * 9


@jitable
def foot_and_jacobian(q0: float, q1: float, q2: float, c: tuple, jacobian: bool):
    """Foot center (3 floats) and, if asked, the Jacobian (9 floats, row-major; else
    NaNs) of a leg with the constants ``c`` its
    :class:`~drake_qmpc.core.leg_kinematics.LegGeometry` holds (``geom._fk[i]``). Plain
    floats, no exceptions: the same source runs compiled (:mod:`drake_qmpc.core.jit`)."""
    hx, hy, hz, dhx, dhz, y, dkx, dkz, dfx, dfz, g0, g1, g2 = c
    a1 = g1 * q1
    a12 = a1 + g2 * q2
    a0 = g0 * q0
    if math.isinf(a0) or math.isinf(a1) or math.isinf(a12):  # NaN out, as numpy would
        s1 = c1 = s12 = c12 = c0 = s0 = math.nan
    else:
        s1, c1 = math.sin(a1), math.cos(a1)
        s12, c12 = math.sin(a12), math.cos(a12)
        c0, s0 = math.cos(a0), math.sin(a0)
    # Thigh t = Ry(a1) d_knee and shank e = Ry(a1 + a2) d_foot (x, z), in the ab/ad frame.
    tx, tz = dkx * c1 + dkz * s1, dkz * c1 - dkx * s1
    ex, ez = dfx * c12 + dfz * s12, dfz * c12 - dfx * s12
    # Foot in the (rotated) ab/ad frame, before the ab/ad rotation; y is constant.
    x = dhx + tx + ex
    z = dhz + tz + ez
    ry, rz = c0 * y - s0 * z, s0 * y + c0 * z
    p = (hx + x, hy + ry, hz + rz)
    if not jacobian:
        return p, _NO_JACOBIAN
    # Column j: axis_j x (foot - joint_j) in B. For the ab/ad joint s0 x x (ry, rz); for
    # the hip and knee Rx(a0) applied to y x (vx, vz) = (vz, -vx), v = t + e resp. e.
    vx, vz = tx + ex, tz + ez
    m1, m2 = g1 * -vx, g2 * -ex
    J = (0.0, g1 * vz, g2 * ez,
         -g0 * rz, -s0 * m1, -s0 * m2,
         g0 * ry, c0 * m1, c0 * m2)
    return p, J


@jitable
def leg_angles(px: float, py: float, pz: float, c: tuple) -> tuple[float, float, float]:
    """Joint angles of a leg with the constants ``c`` its
    :class:`~drake_qmpc.core.leg_kinematics.LegGeometry` holds (``geom._ik[i]``) reaching the
    foot center (px, py, pz) (see :func:`~drake_qmpc.core.leg_kinematics.leg_ik`)."""
    (hx, hy, hz, y, dhx, dhz, dkx, dkz, dfx, dfz, g0, g1, g2, kd, delta, lk2, lf2, lklf2,
     lo0, lo1, lo2, hi0, hi1, hi2, lo1w, lo2w, hi2w) = c
    px, py, pz = px - hx, py - hy, pz - hz
    dist = math.hypot(math.hypot(px, py), pz)
    if dist > _FAR_TARGET:
        # Only the direction of a target far beyond reach matters; shrinking it keeps the
        # squares below from overflowing.
        scale = _FAR_TARGET / dist
        px, py, pz = px * scale, py * scale, pz * scale
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(pz)):
        return (math.nan, math.nan, math.nan)

    # Ab/ad: (py, pz) = Rx(a0) (y, z), y the lateral offset and z the foot's depth in the
    # leg plane. Two branches, z = -+sqrt(.); take the foot-below-hip one (z <= 0) unless
    # only the other respects the ab/ad limits.
    depth = math.sqrt(max(py * py + pz * pz - y * y, 0.0))
    angle_p = math.atan2(pz, py)
    q0 = g0 * wrap_angle_float(angle_p - math.atan2(-depth, y))
    if not lo0 <= q0 <= hi0:
        q0_up = g0 * wrap_angle_float(angle_p - math.atan2(depth, y))
        q0 = q0_up if lo0 <= q0_up <= hi0 else min(max(q0, lo0), hi0)
    a0 = g0 * q0
    # Leg-plane depth for the (possibly clipped) ab/ad angle; (vx, vz) from the hip joint.
    z = -math.sin(a0) * py + math.cos(a0) * pz
    vx, vz = px - dhx, z - dhz

    # Knee from the law of cosines: |v|^2 = lk^2 + lf^2 + 2 lk lf cos(phi), phi the angle
    # from the thigh to the shank, of the sign of the knee direction.
    cos_phi = (vx * vx + vz * vz - lk2 - lf2) / lklf2
    phi = kd * math.acos(min(max(cos_phi, -1.0), 1.0))
    q2 = g2 * (phi + delta)
    if not lo2w <= q2 <= hi2w:  # else within the limits and the window already
        q2 = _wrap_into(q2, lo2w, lo2, hi2)
    # Hip: the direction of v minus that of w = d_knee + Ry(a2) d_foot (the leg as the
    # knee shapes it), taken modulo 2 pi into the limits (or to the nearer limit).
    a2 = g2 * q2
    s2, c2 = math.sin(a2), math.cos(a2)
    wx, wz = dkx + (dfx * c2 + dfz * s2), dkz + (dfz * c2 - dfx * s2)
    q1 = _wrap_into(g1 * (math.atan2(-vx, -vz) - math.atan2(-wx, -wz)), lo1w, lo1, hi1)
    return (q0, q1, q2)


@jitable
def leg_ik_and_rates(px: float, py: float, pz: float, vx: float, vy: float, vz: float,
                     c_ik, c_fk, damping: float):
    """One leg's joint angles reaching the foot centre (px, py, pz) (:func:`leg_angles`)
    and the damped-least-squares joint rates moving it at (vx, vy, vz) there
    (:func:`damped_least_squares` of :func:`foot_and_jacobian`'s Jacobian): two tuples of
    3 floats. ``c_ik``, ``c_fk`` the leg's rows of ``geom._ik`` and ``geom._fk``."""
    q = leg_angles(px, py, pz, c_ik)
    J = foot_and_jacobian(q[0], q[1], q[2], c_fk, True)[1]
    return q, damped_least_squares(J, (vx, vy, vz), damping)


@jitable
def _wrap_into(a: float, lo_w: float, lo: float, hi: float) -> float:
    """The angle equal to ``a`` modulo 2 pi in [lo_w, lo_w + 2 pi), if it is <= hi, else the
    limit (lo or hi) nearer to it [rad]."""
    a = lo_w + (a - lo_w) % (2.0 * math.pi)
    if a <= hi:
        return a
    return hi if a - hi < lo + 2.0 * math.pi - a else lo
