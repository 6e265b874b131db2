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
    predict_hip_position,
    raibert_offset,
    swing_trajectory,
)
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.layout import LEG_REFERENCE, STATE, VectorLayout
from drake_qmpc.core.leg_kinematics import (
    LegGeometry,
    foot_positions,
    foothold_centers_base,
    leg_ik,
)
from drake_qmpc.core.so3 import quat_to_rotation_floats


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
        self._p_BH = [tuple(row) for row in foothold_centers_base(geometry).tolist()]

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
        xs, L = x.tolist(), self._layout
        r = quat_to_rotation_floats(xs[L.quat])
        p_WB, v_WB = xs[L.p], xs[L.v]
        px, py, pz = p_WB
        wx, wy, wz = xs[L.w]
        vx, vy, vz = v_WB
        if gait is None:
            gait, swing_height = self._gait, self._swing_height
        else:
            swing_height = gait.config.swing_height
        gs = gait.evaluate(t)
        stance = gs.in_stance.tolist()
        targets = feet.tolist()
        vels = [(0.0, 0.0, 0.0)] * 4
        if not all(stance):
            cfg = self._cfg
            ttd = gs.time_to_touchdown.tolist()
            swing_duration = gs.swing_duration.tolist()
            phase = gs.swing_phase.tolist()
            lift = liftoff.tolist()
            v_des = np.asarray(v_des, dtype=float).tolist()
            yaw = float(yaw_rate_des)
            # The offset is the same for every foot; each foot's hip at its touchdown.
            ox, oy = raibert_offset(v_WB, v_des, yaw, gait.stance_duration,
                                    pz - cfg.ground_height, cfg)
            for i in range(4):
                if stance[i]:
                    continue
                hx, hy, _ = predict_hip_position(p_WB, r, v_des, yaw, ttd[i], self._p_BH[i])
                targets[i], vels[i] = swing_trajectory(
                    lift[i], (hx + ox, hy + oy, cfg.ground_height), swing_height,
                    phase[i], swing_duration[i])
        p_B, v_B = [], []
        for (tx, ty, tz), (ux, uy, uz) in zip(targets, vels):
            # Foot centre relative to the base, and its velocity relative to the base's
            # motion, both rotated into the base frame: R^T (.).
            ax, ay, az = tx - px, ty - py, tz + self._radius - pz
            bx = ux - vx - (wy * az - wz * ay)
            by = uy - vy - (wz * ax - wx * az)
            bz = uz - vz - (wx * ay - wy * ax)
            p_B.append((r[0] * ax + r[3] * ay + r[6] * az, r[1] * ax + r[4] * ay + r[7] * az,
                        r[2] * ax + r[5] * ay + r[8] * az))
            v_B.append((r[0] * bx + r[3] * by + r[6] * bz, r[1] * bx + r[4] * by + r[7] * bz,
                        r[2] * bx + r[5] * by + r[8] * bz))
        q_ref, qd_ref = leg_ik(p_B, v_B, geom=self._geom)
        out = np.array(q_ref + qd_ref + [a for row in p_B for a in row]
                       + [a for row in v_B for a in row] + [float(a) for a in stance])
        if not math.isfinite(out.sum()):
            out = self.hold(x, stance)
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
