"""The legs' joint and foot references at one instant: the 500 Hz path of the motion generator.

Stance feet stay at their contact points; swing feet follow
:func:`~drake_qmpc.core.foothold.swing_trajectory` from their lift-off points to their
footholds: the Raibert formula (:func:`~drake_qmpc.core.foothold.raibert_offset`) from the
hip at touchdown (:func:`~drake_qmpc.core.foothold.predict_hip_position`), from the actual
position, attitude and velocity, as the paper's [4]; the MPC's footholds over the horizon
use the same two functions. The foot targets are expressed in the estimated base frame
and turned into ``q_ref`` by the legs' inverse kinematics and ``qdot_ref`` by damped least
squares (:func:`~drake_qmpc.core.leg_kinematics.leg_ik`).

The composition runs on plain floats, four legs of three numbers: with numpy every one of
its ~60 small operations costs about a microsecond, more than the arithmetic, and this
runs 500 times per simulated second (118 -> 30 us a call, measured warm).
``tests/core/test_leg_reference.py`` checks it against the same composition written with
numpy's linear algebra.
"""

from __future__ import annotations

import math

import numpy as np

from drake_qmpc.core.foothold import (
    FootholdConfig,
    check_stance_duration,
    check_swing_duration,
    predict_hip_position,
    raibert_offset_floats,
    swing_trajectory_floats,
)
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.layout import LEG_REFERENCE, STATE, VectorLayout
from drake_qmpc.core.jit import njit, writable
from drake_qmpc.core.leg_formulas import leg_ik_and_rates
from drake_qmpc.core.leg_kinematics import (
    DLS_DAMPING,
    LegGeometry,
    foot_positions,
    foothold_centers_base,
)
from drake_qmpc.core.so3 import quat_to_rotation_floats

_Q_REF, _QD_REF = LEG_REFERENCE.q_ref.start, LEG_REFERENCE.qd_ref.start
_P_FOOT, _V_FOOT = LEG_REFERENCE.p_foot.start, LEG_REFERENCE.v_foot.start
_STANCE = LEG_REFERENCE.stance.start


class LegReferencePlanner:
    """Leg references (:data:`~drake_qmpc.core.layout.LEG_REFERENCE`) from the estimated
    state, for one gait.

    Args:
        gait: the gait (schedule, phases, durations).
        swing_height: apex of the swing above the higher endpoint [m].
        geometry: leg geometry (hips for the footholds, kinematics).
        foothold: parameters of the Raibert heuristic.
        layout: the layout of the estimated state.
    """

    def __init__(self, gait: Gait, swing_height: float, geometry: LegGeometry,
                 foothold: FootholdConfig | None = None, layout: VectorLayout = STATE):
        self._layout = layout
        self._gait = gait
        self._cfg = foothold or FootholdConfig()
        self._geom = geometry
        self._swing_height = float(swing_height)
        self._radius = float(geometry.foot_radius)
        self._p_BH = foothold_centers_base(geometry)
        cfg = self._cfg
        self._foothold = np.array([cfg.ground_height, cfg.k_raibert, cfg.k_capture,
                                   cfg.gravity, cfg.max_step])

    def __call__(self, t: float, x: np.ndarray, feet: np.ndarray, liftoff: np.ndarray,
                 v_des: np.ndarray, yaw_rate_des: float, gait=None) -> np.ndarray:
        """The leg reference (52,) at time t.

        Args:
            t: time [s].
            x: the estimated state (the plant's layout).
            feet: (4, 3) contact points of the feet in world [m].
            liftoff: (4, 3) lift-off points of the feet in world [m] (swing feet start there).
            v_des, yaw_rate_des: the body reference's velocity [m/s] and yaw rate [rad/s]
                at t (for the footholds).
            gait: the gait to follow instead of this planner's (a
                :class:`~drake_qmpc.core.gait_switch.GaitTransition` across a gait switch).

        Returns:
            (52,) finite; if a reference comes out non-finite, "hold the legs where they
            are" (q_ref = q, zero rates) instead.
        """
        if gait is None:
            gait, swing_height = self._gait, self._swing_height
        else:
            swing_height = gait.config.swing_height
        gs = gait.evaluate(t)
        stance = writable(gs.in_stance, np.float64)
        swing_duration = writable(gs.swing_duration)
        if not stance.all():
            check_stance_duration(gait.stance_duration)
            for i in range(4):
                if stance[i] < 0.5:
                    check_swing_duration(float(swing_duration[i]))
        out = np.empty(LEG_REFERENCE.size)
        L, cfg = self._layout, self._cfg
        finite = _leg_reference_kernel(
            writable(x), L.quat.start, L.p.start, L.v.start, L.w.start,
            writable(feet).reshape(4, 3), writable(liftoff).reshape(4, 3), writable(v_des),
            float(yaw_rate_des), stance, writable(gs.time_to_touchdown), swing_duration,
            writable(gs.swing_phase), float(gait.stance_duration), swing_height,
            self._foothold, self._p_BH, self._radius, self._geom._fk_array,
            self._geom._ik_array, DLS_DAMPING, out)
        if not finite:
            out = self.hold(x, stance.tolist())
        return out

    def hold(self, x: np.ndarray, stance) -> np.ndarray:
        """"Hold the legs where they are": q_ref = q, zero rates, the feet's current
        positions; non-finite joint angles read as 0."""
        L = LEG_REFERENCE
        q = np.nan_to_num(np.asarray(x[self._layout.q], dtype=float), nan=0.0, posinf=0.0,
                          neginf=0.0)
        out = np.zeros(L.size)
        out[L.q_ref] = q
        out[L.p_foot] = [a for p in foot_positions(q, self._geom) for a in p]
        out[L.stance] = np.asarray(stance, dtype=float)
        return out


def _leg_reference_kernel(x, quat0, p0, v0, w0, feet, lift, v_des, yaw, stance, ttd,
                          swing_duration, phase, stance_duration, swing_height, foothold,
                          p_BH, radius, fk, ik, damping, out) -> bool:
    """The kernel of :meth:`LegReferencePlanner.__call__` into ``out`` (52,); returns
    whether every entry is finite.

    ``x`` the estimated state with its quaternion, position, velocity and angular velocity
    at ``quat0``, ``p0``, ``v0``, ``w0``; ``feet``, ``lift`` (4, 3); the gait's state at t
    (``stance`` 0/1, ``ttd``, ``swing_duration``, ``phase``, 4 each); ``foothold`` the
    :class:`~drake_qmpc.core.foothold.FootholdConfig`'s [ground_height, k_raibert,
    k_capture, gravity, max_step]; ``p_BH`` (4, 3) the footholds' centres in the base
    frame; ``fk``, ``ik`` the legs' constants as arrays (4, 13), (4, 27)."""
    r = quat_to_rotation_floats((x[quat0], x[quat0 + 1], x[quat0 + 2], x[quat0 + 3]))
    px, py, pz = x[p0], x[p0 + 1], x[p0 + 2]
    wx, wy, wz = x[w0], x[w0 + 1], x[w0 + 2]
    vx, vy, vz = x[v0], x[v0 + 1], x[v0 + 2]
    ground = foothold[0]
    ox = oy = 0.0
    for i in range(4):
        if stance[i] < 0.5:
            # The offset is the same for every foot; each foot's hip at its touchdown.
            ox, oy = raibert_offset_floats(vx, vy, v_des[0], v_des[1], yaw, stance_duration,
                                           pz - ground, foothold[1], foothold[2],
                                           foothold[3], foothold[4])
            break
    finite = True
    for i in range(4):
        if stance[i] > 0.5:
            tx, ty, tz = feet[i, 0], feet[i, 1], feet[i, 2]
            ux = uy = uz = 0.0
        else:
            hx, hy, _ = predict_hip_position((px, py, pz), r, (v_des[0], v_des[1], v_des[2]),
                                             yaw, ttd[i], (p_BH[i, 0], p_BH[i, 1], p_BH[i, 2]))
            (tx, ty, tz), (ux, uy, uz) = swing_trajectory_floats(
                (lift[i, 0], lift[i, 1], lift[i, 2]), (hx + ox, hy + oy, ground),
                swing_height, phase[i], swing_duration[i])
        # Foot centre relative to the base, and its velocity relative to the base's
        # motion, both rotated into the base frame: R^T (.).
        ax, ay, az = tx - px, ty - py, tz + radius - pz
        bx = ux - vx - (wy * az - wz * ay)
        by = uy - vy - (wz * ax - wx * az)
        bz = uz - vz - (wx * ay - wy * ax)
        fx = r[0] * ax + r[3] * ay + r[6] * az
        fy = r[1] * ax + r[4] * ay + r[7] * az
        fz = r[2] * ax + r[5] * ay + r[8] * az
        dx = r[0] * bx + r[3] * by + r[6] * bz
        dy = r[1] * bx + r[4] * by + r[7] * bz
        dz = r[2] * bx + r[5] * by + r[8] * bz
        # The legs' inverse kinematics and damped least squares (leg_kinematics.leg_ik).
        q, qd = leg_ik_and_rates(fx, fy, fz, dx, dy, dz, ik[i], fk[i], damping)
        j = 3 * i
        for k in range(3):
            out[_Q_REF + j + k] = q[k]
            out[_QD_REF + j + k] = qd[k]
        out[_P_FOOT + j], out[_P_FOOT + j + 1], out[_P_FOOT + j + 2] = fx, fy, fz
        out[_V_FOOT + j], out[_V_FOOT + j + 1], out[_V_FOOT + j + 2] = dx, dy, dz
        out[_STANCE + i] = stance[i]
    for k in range(out.shape[0]):
        if not math.isfinite(out[k]):
            finite = False
    return finite


_leg_reference_kernel = njit(_leg_reference_kernel)
