"""Raibert-style footholds and swing-foot trajectories.

The paper (Sec. IV) uses "a heuristic online foot trajectory planner [...] which
calculates the foot trajectories based on the actual position, attitude, and velocity of
the robot", following MIT Cheetah 3 (ref. [4], Di Carlo et al. 2018). This module is that
planner:

* :func:`predict_hip_position` projects a hip to its touchdown time with the base moving
  at a given velocity and yaw rate;
* :func:`raibert_offset` is the Raibert formula below, the foothold's offset from that hip;
* :func:`swing_trajectory` interpolates a swing foot from lift-off to touchdown;
* :func:`horizon_footholds` gives the contact points over the MPC horizon, the
  ``feet=(K, n_feet, 3)`` argument of the MPC's ``prediction_matrices`` (100 Hz).

The legs' 500 Hz path (:mod:`drake_qmpc.core.leg_reference`) composes the same three
functions for the swing feet. They run on plain floats, one hip or foot at a time: with
three numbers a point numpy's ~1 us per call would be most of the cost.

The foothold of a foot whose projected hip at touchdown is ``p_hip`` is (the "Raibert
formula" referred to below)

    p_foot_xy = p_hip_xy + clamp( T_st / 2 * v_xy                       (mid-stance)
                                  + k_raibert * (v_xy - v_des_xy)       (velocity feedback)
                                  + k_capture sqrt(h / g) (v_xy - v_des_xy)  (capture point)
                                  + h / (2 g) * (v x w_des)_xy,         (centripetal)
                                  max_step )
    p_foot_z  = ground_height

with ``T_st`` the stance duration [s], ``v`` the measured base velocity [m/s],
``w_des = (0, 0, yaw_rate_des)`` [rad/s], so ``(v x w_des)_xy = (v_y, -v_x) yaw_rate_des``,
and ``h`` the base height above the ground [m]. ``clamp`` scales the horizontal offset
down to a norm of at most ``max_step``, keeping its direction. This is the formula of
MIT's ``ConvexMPCLocomotion`` (which clamps each component instead of the norm). The
first term places the foot so that the hip passes over it at mid-stance, the second is
Raibert's velocity feedback, the third leans the support into a turn. The capture-point
term (off by default, ``k_capture = 0``) is the linear inverted pendulum's: a foot placed
``sqrt(h / g) (v - v_des)`` ahead of the hip stops the velocity error in one step
(Quadruped-PyMPC's and Pratt's capture point). The offset's clamp ``max_step`` is the leg's
reach for the robot (each robot's YAML sets it).
"""


import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.constants import GRAVITY
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.jit import jitable, njit, writable
from drake_qmpc.core.leg_kinematics import foothold_centers_base
from drake_qmpc.core.profiles import quintic_smoothstep

DEFAULT_P_BH = foothold_centers_base()
"""(4, 3) foothold centres in the base frame B [m] of the default leg geometry (the URDF's:
its hip-pitch joints, (±0.19, ±0.15, 0)); see ``foothold_centers_base``. Read-only."""
DEFAULT_P_BH.flags.writeable = False


@dataclass
class FootholdConfig:
    """Parameters of the Raibert foothold heuristic (the Raibert formula of the module doc),
    checked by :meth:`validate`."""

    # Raibert velocity-feedback gain k on (v - v_des) [s] (MIT Cheetah: 0.03).
    k_raibert: float = 0.03
    # Gain of the capture-point term sqrt(h / g) (v - v_des) [-] (0: off, the paper's).
    k_capture: float = 0.0
    # Largest horizontal distance of a foothold from its projected hip [m].
    max_step: float = 0.25
    # Height of the flat ground, where footholds are placed [m].
    ground_height: float = 0.0
    # Magnitude of gravity in the centripetal term h / (2 g) [m/s^2].
    gravity: float = GRAVITY

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not (math.isfinite(self.k_raibert) and self.k_raibert >= 0.0):
            raise ValueError(f"k_raibert must be finite and >= 0 [s], got {self.k_raibert}")
        if not (math.isfinite(self.k_capture) and self.k_capture >= 0.0):
            raise ValueError(f"k_capture must be finite and >= 0, got {self.k_capture}")
        if not (math.isfinite(self.max_step) and self.max_step > 0.0):
            raise ValueError(f"max_step must be finite and > 0 [m], got {self.max_step}")
        if not math.isfinite(self.ground_height):
            raise ValueError(f"ground_height must be finite [m], got {self.ground_height}")
        if not (math.isfinite(self.gravity) and self.gravity > 0.0):
            raise ValueError(f"gravity must be finite and > 0 [m/s^2], got {self.gravity}")


@jitable
def predict_hip_position(
    p_WB: Sequence[float],
    R_WB: Sequence[float],
    v_W: Sequence[float],
    yaw_rate: float,
    dt: float,
    p_BH: Sequence[float],
) -> tuple[float, float, float]:
    """World position of one hip after ``dt``, for a base moving at constant velocity.

    The base translates at the constant world velocity ``v_W`` and yaws at the constant
    rate ``yaw_rate`` (first order, as MIT Cheetah's planner):
    ``p_WH = p_WB + dt v_W + Rz(yaw_rate dt) R_WB p_BH``.

    Args:
        p_WB: base position in the world (3 floats) [m].
        R_WB: base orientation, the rotation matrix's 9 entries row-major
            (``R.ravel()``); ``rot_z(yaw).ravel()`` ignores roll and pitch.
        v_W: base velocity in the world (3 floats) [m/s] (MIT uses the desired velocity).
        yaw_rate: base yaw rate [rad/s].
        dt: prediction time [s] (e.g. the leg's ``time_to_touchdown``).
        p_BH: the hip in the base frame (3 floats) [m] (a row of ``DEFAULT_P_BH``).

    Returns:
        The hip's world position (3 floats) [m].
    """
    hx, hy, hz = p_BH
    r = R_WB
    # R_WB p_BH, then rotated about z by the yaw accumulated over dt.
    rx = r[0] * hx + r[1] * hy + r[2] * hz
    ry = r[3] * hx + r[4] * hy + r[5] * hz
    rz = r[6] * hx + r[7] * hy + r[8] * hz
    c, s = math.cos(yaw_rate * dt), math.sin(yaw_rate * dt)
    return (p_WB[0] + dt * v_W[0] + (c * rx - s * ry),
            p_WB[1] + dt * v_W[1] + (s * rx + c * ry),
            p_WB[2] + dt * v_W[2] + rz)


def raibert_offset(
    v_W: Sequence[float],
    v_des_W: Sequence[float],
    yaw_rate_des: float,
    stance_duration: float,
    base_height: float,
    cfg: FootholdConfig = FootholdConfig(),
) -> tuple[float, float]:
    """Horizontal foothold offset from the projected hip, the Raibert formula (clamped).

    Args:
        v_W: measured base velocity in the world (x, y used) [m/s].
        v_des_W: desired base velocity in the world (x, y used) [m/s].
        yaw_rate_des: desired yaw rate [rad/s].
        stance_duration: stance duration T_st [s], finite and >= 0.
        base_height: base height above the ground h [m].
        cfg: heuristic parameters.

    Returns:
        The offset's x and y [m].

    Raises:
        ValueError: if ``stance_duration`` is not finite and >= 0 (e.g. a static gait's inf).
    """
    check_stance_duration(stance_duration)
    return raibert_offset_floats(v_W[0], v_W[1], v_des_W[0], v_des_W[1], yaw_rate_des,
                                 stance_duration, base_height, cfg.k_raibert, cfg.k_capture,
                                 cfg.gravity, cfg.max_step)


def check_stance_duration(stance_duration: float) -> None:
    """Raises ValueError unless ``stance_duration`` is finite and >= 0 [s] (a static
    gait's is inf: it has no Raibert offset)."""
    if not (math.isfinite(stance_duration) and stance_duration >= 0.0):
        raise ValueError(f"stance_duration must be finite and >= 0 [s], got {stance_duration}")


@jitable
def raibert_offset_floats(vx: float, vy: float, vdx: float, vdy: float, yaw_rate_des: float,
                          stance_duration: float, base_height: float, k_raibert: float,
                          k_capture: float, gravity: float, max_step: float
                          ) -> tuple[float, float]:
    """:func:`raibert_offset` on floats (the :class:`FootholdConfig`'s fields spelled out),
    unchecked: the formula, compiled into the 500 Hz leg reference."""
    half_t = 0.5 * stance_duration
    c_h = 0.5 * base_height / gravity
    # (v x w_des)_xy = (v_y, -v_x) yaw_rate_des.
    k = k_raibert
    if k_capture > 0.0:
        k += k_capture * math.sqrt(max(base_height, 0.0) / gravity)
    ox = half_t * vx + k * (vx - vdx) + c_h * (vy * yaw_rate_des)
    oy = half_t * vy + k * (vy - vdy) + c_h * (vx * -yaw_rate_des)
    norm = math.sqrt(ox * ox + oy * oy)
    scale = min(1.0, max_step / max(norm, 1e-300))
    return ox * scale, oy * scale


def swing_trajectory(
    p_liftoff: Sequence[float],
    p_touchdown: Sequence[float],
    swing_height: float,
    s: float,
    swing_duration: float,
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Position and velocity of a swing foot at swing progress ``s``.

    Horizontal: ``p_xy = p0 + (p1 - p0) f(s)`` with the quintic smoothstep
    ``f(u) = 10u^3 - 15u^4 + 6u^5`` (zero velocity and acceleration at both ends).
    Vertical: up from ``z0`` to the apex ``z_apex = max(z0, z1) + swing_height`` as
    ``z0 + (z_apex - z0) f(2s)`` for s <= 1/2, then down to ``z1`` as
    ``z_apex + (z1 - z_apex) f(2s - 1)``: the apex is reached at s = 1/2 and the vertical
    velocity and acceleration are zero at lift-off, apex and touchdown; the profile is C2.
    Time derivatives use ``ds/dt = 1 / swing_duration``. ``s`` is clipped to [0, 1].

    Args:
        p_liftoff: lift-off point p0 (3 floats) [m].
        p_touchdown: touchdown point p1 (3 floats) [m].
        swing_height: apex height above the higher endpoint [m].
        s: swing progress in [0, 1] (``Gait.swing_phase``).
        swing_duration: duration of the swing [s], finite and > 0.

    Returns:
        ``(pos, vel)``, 3 floats each: [m], [m/s].

    Raises:
        ValueError: if ``swing_duration`` is not finite and > 0.
    """
    check_swing_duration(swing_duration)
    return swing_trajectory_floats(p_liftoff, p_touchdown, swing_height, s, swing_duration)


def check_swing_duration(swing_duration: float) -> None:
    """Raises ValueError unless ``swing_duration`` is finite and > 0 [s]."""
    if not 0.0 < swing_duration < math.inf:
        raise ValueError(f"swing_duration must be finite and > 0 [s], got {swing_duration}")


@jitable
def swing_trajectory_floats(p_liftoff, p_touchdown, swing_height: float, s: float,
                            swing_duration: float):
    """:func:`swing_trajectory`, unchecked: the formula, compiled into the 500 Hz leg
    reference."""
    s = min(max(s, 0.0), 1.0)
    fx, dfx = quintic_smoothstep(s)
    z0, z1 = p_liftoff[2], p_touchdown[2]
    z_apex = max(z0, z1) + swing_height
    if s <= 0.5:
        start, delta, arg = z0, z_apex - z0, 2.0 * s - 0.0
    else:
        start, delta, arg = z_apex, z1 - z_apex, 2.0 * s - 1.0
    fz, dfz = quintic_smoothstep(arg)
    x0, y0 = p_liftoff[0], p_liftoff[1]
    dx, dy = p_touchdown[0] - x0, p_touchdown[1] - y0
    rate = 1.0 / swing_duration  # d s / dt; d arg / dt is twice that
    rate_z = 2.0 / swing_duration
    return ((x0 + dx * fx, y0 + dy * fx, start + delta * fz),
            (dx * rate * dfx, dy * rate * dfx, delta * rate_z * dfz))


def horizon_footholds(gait: Gait, t: float, dt: float, horizon: int, p_WF: np.ndarray,
                      p_WB_ref: np.ndarray, R_WB_ref: np.ndarray, v_W: np.ndarray,
                      v_des_W: np.ndarray, yaw_rate_des: float,
                      cfg: FootholdConfig = FootholdConfig(),
                      p_BH: np.ndarray = DEFAULT_P_BH, steps=None) -> np.ndarray:
    """Contact point of every foot at every MPC step: the ``feet=(K, n_feet, 3)`` argument
    of the MPC's ``prediction_matrices``.

    Steps are those of :meth:`Gait.contact_schedule`, at times ``t_k = t + k dt``,
    k = 0..K-1. For foot i at step k:

    * if the foot has been in stance at every step 0..k, its current contact point
      ``p_WF[i]`` (it has not lifted off yet);
    * otherwise it swung at some step <= k; let ``t_td = t_s + time_to_touchdown(t_s)``,
      with ``t_s`` the last step of its latest such swing, be the touchdown that ends
      that swing. The entry is the planned foothold of that touchdown, for the swing
      steps (where it gets zero force; the position is only a placeholder, never NaN) as
      for the stance steps from the touchdown step on, until the next lift-off.

    The foothold of a touchdown at ``t_td`` is the Raibert formula (:func:`raibert_offset`)
    from the hip (:func:`predict_hip_position`) predicted from the base reference at the
    step the foot lands on, ``j = min(k_td, K-1)`` with ``k_td`` the first step with
    ``t_k >= t_td``: ``p_hip = p_WB_ref[j] + (t_td - t_j) v_des + Rz(yaw_rate_des (t_td -
    t_j)) R_WB_ref[j] p_BH_i`` (exact for a constant-velocity reference; an extrapolation
    when the touchdown lies past the horizon), and ``h = p_WB_ref[j].z - ground_height``.
    The Raibert term uses the current measured velocity ``v_W``.

    Args:
        gait: the gait.
        t: time of step 0 [s].
        dt: MPC step ΔT [s].
        horizon: number of steps K.
        p_WF: (4, 3) current foot positions in the world [m] (the stance feet's contacts).
        p_WB_ref: (K, 3) base reference positions at the step times t_k [m].
        R_WB_ref: (K, 3, 3) base reference orientations at the step times.
        v_W: (3,) measured base velocity [m/s].
        v_des_W: (3,) desired base velocity [m/s].
        yaw_rate_des: desired yaw rate [rad/s].
        cfg: heuristic parameters.
        p_BH: (4, 3) hip positions in the base frame [m].
        steps: the gait at the step times (``gait.evaluate(gait.step_times(t, dt, K))``),
            if the caller has it.

    Returns:
        (K, 4, 3) foot positions in the world [m].

    Raises:
        ValueError: if an array has the wrong shape.
    """
    K = int(horizon)
    p_WF, p_WB_ref, R_WB_ref, p_BH = _horizon_arrays(K, p_WF, p_WB_ref, R_WB_ref, p_BH)
    step_times = gait.step_times(t, dt, K)
    if steps is None:
        steps = gait.evaluate(step_times)
    stance = np.asarray(steps.in_stance, dtype=float)
    feet = np.empty((K, 4, 3))
    if not stance.all():
        check_stance_duration(gait.stance_duration)
    _horizon_footholds_kernel(
        float(t), float(dt), writable(p_WF), writable(p_WB_ref),
        writable(R_WB_ref).reshape(K, 9), stance, writable(steps.time_to_touchdown),
        writable(step_times),
        np.asarray(v_W, dtype=float).reshape(3), np.asarray(v_des_W, dtype=float).reshape(3),
        float(yaw_rate_des), float(gait.stance_duration),
        np.array([cfg.ground_height, cfg.k_raibert, cfg.k_capture, cfg.gravity, cfg.max_step]),
        writable(p_BH), feet)
    return feet


def _horizon_footholds_kernel(t, dt, p_WF, p_ref, R_ref, stance, ttd, times, v, v_des, yaw,
                              stance_duration, foothold, p_BH, feet) -> None:
    """The kernel of :func:`horizon_footholds` into ``feet`` (K, 4, 3): ``stance`` and
    ``ttd`` (K, 4) the gait at the step ``times`` (K), ``R_ref`` (K, 9) row-major,
    ``foothold`` the :class:`FootholdConfig`'s [ground_height, k_raibert, k_capture,
    gravity, max_step]."""
    K = p_ref.shape[0]
    ground = foothold[0]
    for k in range(K):
        for leg in range(4):
            for a in range(3):
                feet[k, leg, a] = p_WF[leg, a]
    for leg in range(4):
        hip = (p_BH[leg, 0], p_BH[leg, 1], p_BH[leg, 2])
        k = 0
        while k < K:
            if stance[k, leg] > 0.5:
                k += 1
                continue
            # A swing at steps k..last; its foothold holds up to the next lift-off, end.
            last = k
            while last + 1 < K and not stance[last + 1, leg] > 0.5:
                last += 1
            end = last + 1
            while end < K and stance[end, leg] > 0.5:
                end += 1
            t_td = times[last] + ttd[last, leg]
            # The step the foot lands on; 1e-9 tolerance as a touchdown at t_k belongs to k.
            j = min(math.ceil((t_td - t) / dt - 1e-9), K - 1)
            hx, hy, _ = predict_hip_position((p_ref[j, 0], p_ref[j, 1], p_ref[j, 2]), R_ref[j],
                                             (v_des[0], v_des[1], v_des[2]), yaw,
                                             t_td - times[j], hip)
            ox, oy = raibert_offset_floats(v[0], v[1], v_des[0], v_des[1], yaw,
                                           stance_duration, p_ref[j, 2] - ground, foothold[1],
                                           foothold[2], foothold[3], foothold[4])
            for kk in range(k, end):
                feet[kk, leg, 0] = hx + ox
                feet[kk, leg, 1] = hy + oy
                feet[kk, leg, 2] = ground
            k = end


_horizon_footholds_kernel = njit(_horizon_footholds_kernel)


def _horizon_arrays(K: int, p_WF, p_WB_ref, R_WB_ref, p_BH) -> tuple[np.ndarray, ...]:
    """:func:`horizon_footholds`' arrays as float arrays, their shapes checked.

    Raises:
        ValueError: naming the first array of the wrong shape.
    """
    p_WF = np.asarray(p_WF, dtype=float)
    p_WB_ref = np.asarray(p_WB_ref, dtype=float)
    R_WB_ref = np.asarray(R_WB_ref, dtype=float)
    p_BH = np.asarray(p_BH, dtype=float)
    if p_WF.shape != (4, 3):
        raise ValueError(f"p_WF must have shape (4, 3), got {p_WF.shape}")
    if p_WB_ref.shape != (K, 3):
        raise ValueError(f"p_WB_ref must have shape ({K}, 3), got {p_WB_ref.shape}")
    if R_WB_ref.shape != (K, 3, 3):
        raise ValueError(f"R_WB_ref must have shape ({K}, 3, 3), got {R_WB_ref.shape}")
    if p_BH.shape != (4, 3):
        raise ValueError(f"p_BH must have shape (4, 3), got {p_BH.shape}")
    return p_WF, p_WB_ref, R_WB_ref, p_BH
