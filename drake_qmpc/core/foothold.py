"""Raibert-style foothold planner and swing-foot trajectories (pure numpy).

The paper (Sec. IV) uses "a heuristic online foot trajectory planner [...] which
calculates the foot trajectories based on the actual position, attitude, and velocity of
the robot", following MIT Cheetah 3 (ref. [4], Di Carlo et al. 2018). This module is that
planner:

* :func:`predict_hip_positions` projects the hips to the touchdown time with the base
  moving at a given velocity and yaw rate;
* :func:`plan_footholds` adds the Raibert offset to the projected hips (the Raibert
  formula below) and puts the footholds on the ground;
* :func:`touchdown_footholds` chains the two for the current state (swing-foot control);
* :func:`horizon_footholds` gives the contact points over the MPC horizon, the
  ``feet=(K, n_feet, 3)`` argument of the MPC's ``prediction_matrices``;
* :func:`swing_trajectory` interpolates a swing foot from lift-off to touchdown.

The foothold of a foot whose projected hip at touchdown is ``p_hip`` is (the "Raibert
formula" referred to below)

    p_foot_xy = p_hip_xy + clamp( T_st / 2 * v_xy                       (mid-stance)
                                  + k_raibert * (v_xy - v_des_xy)       (velocity feedback)
                                  + h / (2 g) * (v x w_des)_xy,         (centripetal)
                                  max_step )
    p_foot_z  = ground_height

with ``T_st`` the stance duration [s], ``v`` the measured base velocity [m/s],
``w_des = (0, 0, yaw_rate_des)`` [rad/s], so ``(v x w_des)_xy = (v_y, -v_x) yaw_rate_des``,
and ``h`` the base height above the ground [m]. ``clamp`` scales the horizontal offset
down to a norm of at most ``max_step``, keeping its direction. This is the formula of
MIT's ``ConvexMPCLocomotion`` (which clamps each component instead of the norm). The
first term places the foot so that the hip passes over it at mid-stance, the second is
Raibert's velocity feedback, the third leans the support into a turn.
"""


import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.gait import Gait
from drake_qmpc.core.leg_kinematics import hip_pitch_positions_base

DEFAULT_P_BH = hip_pitch_positions_base()
"""(4, 3) hip-pitch joint positions in the base frame B [m] of the default leg geometry
(the URDF's): (±0.19, ±0.15, 0). Read-only."""
DEFAULT_P_BH.flags.writeable = False


@dataclass
class FootholdConfig:
    """Parameters of the Raibert foothold heuristic (the Raibert formula of the module doc),
    checked by :meth:`validate`."""

    # Raibert velocity-feedback gain k on (v - v_des) [s] (MIT Cheetah: 0.03).
    k_raibert: float = 0.03
    # Largest horizontal distance of a foothold from its projected hip [m].
    max_step: float = 0.25
    # Height of the flat ground, where footholds are placed [m].
    ground_height: float = 0.0
    # Magnitude of gravity in the centripetal term h / (2 g) [m/s^2].
    gravity: float = 9.81

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range."""
        if not (math.isfinite(self.k_raibert) and self.k_raibert >= 0.0):
            raise ValueError(f"k_raibert must be finite and >= 0 [s], got {self.k_raibert}")
        if not (math.isfinite(self.max_step) and self.max_step > 0.0):
            raise ValueError(f"max_step must be finite and > 0 [m], got {self.max_step}")
        if not math.isfinite(self.ground_height):
            raise ValueError(f"ground_height must be finite [m], got {self.ground_height}")
        if not (math.isfinite(self.gravity) and self.gravity > 0.0):
            raise ValueError(f"gravity must be finite and > 0 [m/s^2], got {self.gravity}")


_CROSS_SIGNS = np.array([1.0, -1.0])


def _predict_hips(
    p_WB: np.ndarray,
    R_WB: np.ndarray,
    v_W: np.ndarray,
    yaw_rate: float,
    tau: np.ndarray,
    p_BH: np.ndarray,
) -> np.ndarray:
    """Batched hip prediction: p_WB (n,3) or (3,), R_WB (n,3,3) or (3,3), tau (n,),
    p_BH (n,3) -> (n,3).

    ``Rz(yaw_rate tau) R_WB p_BH``: the hip offset in world, rotated about z by the yaw
    accumulated over tau (the rotation is applied to the vector, not built as a matrix).
    """
    if R_WB.ndim == 2:
        r = p_BH @ R_WB.T  # R_WB p_BH row-wise, (n, 3)
    else:
        r = (R_WB @ p_BH[:, :, None])[:, :, 0]
    angle = yaw_rate * tau
    c, s = np.cos(angle), np.sin(angle)
    out = p_WB + tau[:, None] * v_W
    out[:, 0] += c * r[:, 0] - s * r[:, 1]
    out[:, 1] += s * r[:, 0] + c * r[:, 1]
    out[:, 2] += r[:, 2]
    return out


def predict_hip_positions(
    p_WB: np.ndarray,
    R_WB: np.ndarray,
    v_W: np.ndarray,
    yaw_rate: float,
    dt: float | np.ndarray,
    p_BH: np.ndarray = DEFAULT_P_BH,
) -> np.ndarray:
    """World positions of the hips after ``dt``, for a base moving at constant velocity.

    The base translates at the constant world velocity ``v_W`` and yaws at the constant
    rate ``yaw_rate`` (first order, as MIT Cheetah's planner):
    ``p_WH_i = p_WB + dt_i v_W + Rz(yaw_rate dt_i) R_WB p_BH_i``.

    Args:
        p_WB: (3,) base position in the world [m].
        R_WB: (3, 3) base orientation; pass ``rot_z(yaw)`` to ignore roll and pitch.
        v_W: (3,) base velocity in the world [m/s] (MIT uses the desired velocity here).
        yaw_rate: base yaw rate [rad/s].
        dt: prediction time [s], scalar or (4,) per leg (e.g. ``time_to_touchdown``).
        p_BH: (4, 3) hip positions in the base frame [m].

    Returns:
        (4, 3) predicted hip positions in the world [m].
    """
    p_BH = np.asarray(p_BH, dtype=float)
    n = p_BH.shape[0]
    tau = np.broadcast_to(np.asarray(dt, dtype=float), (n,))
    return _predict_hips(
        np.asarray(p_WB, dtype=float).reshape(3), np.asarray(R_WB, dtype=float).reshape(3, 3),
        np.asarray(v_W, dtype=float).reshape(3), float(yaw_rate), tau, p_BH
    )


def raibert_offset(
    v_W: np.ndarray,
    v_des_W: np.ndarray,
    yaw_rate_des: float,
    stance_duration: float,
    base_height: float | np.ndarray,
    cfg: FootholdConfig = FootholdConfig(),
) -> np.ndarray:
    """Horizontal foothold offset from the projected hip, the Raibert formula (clamped).

    Args:
        v_W: (3,) measured base velocity in the world [m/s].
        v_des_W: (3,) desired base velocity in the world [m/s].
        yaw_rate_des: desired yaw rate [rad/s].
        stance_duration: stance duration T_st [s], finite and >= 0.
        base_height: base height above the ground h [m], scalar or (n,).
        cfg: heuristic parameters.

    Returns:
        (3,) offset (z = 0) [m], or (n, 3) if ``base_height`` is an (n,) array.

    Raises:
        ValueError: if ``stance_duration`` is not finite and >= 0 (e.g. a static gait's inf).
    """
    if not (math.isfinite(stance_duration) and stance_duration >= 0.0):
        raise ValueError(f"stance_duration must be finite and >= 0 [s], got {stance_duration}")
    v = np.asarray(v_W, dtype=float).reshape(3)[:2]
    v_des = np.asarray(v_des_W, dtype=float).reshape(3)[:2]
    h = np.asarray(base_height, dtype=float)
    # (v x w_des)_xy with w_des = (0, 0, yaw_rate_des).
    v_cross_w = v[::-1] * (yaw_rate_des * _CROSS_SIGNS)
    offset_xy = (0.5 * stance_duration) * v + cfg.k_raibert * (v - v_des) \
        + (0.5 * h[..., None] / cfg.gravity) * v_cross_w
    norm = np.sqrt((offset_xy * offset_xy).sum(axis=-1))
    scale = np.minimum(1.0, cfg.max_step / np.maximum(norm, 1e-300))
    offset = np.zeros(offset_xy.shape[:-1] + (3,))
    offset[..., :2] = offset_xy * scale[..., None]
    return offset


def plan_footholds(
    p_hips_W: np.ndarray,
    v_W: np.ndarray,
    v_des_W: np.ndarray,
    yaw_rate_des: float,
    stance_duration: float,
    base_height: float,
    cfg: FootholdConfig = FootholdConfig(),
) -> np.ndarray:
    """Footholds on the ground from the hips at touchdown, the Raibert formula of the module doc.

    Args:
        p_hips_W: (n, 3) predicted hip positions at touchdown in the world [m] (n = 4
            usually; see :func:`predict_hip_positions`).
        v_W: (3,) measured base velocity in the world [m/s].
        v_des_W: (3,) desired base velocity in the world [m/s].
        yaw_rate_des: desired yaw rate [rad/s].
        stance_duration: stance duration T_st [s] (``Gait.stance_duration``).
        base_height: base height above the ground h [m].
        cfg: heuristic parameters.

    Returns:
        (n, 3) footholds in the world [m], with z = ``cfg.ground_height``.
    """
    p_hips_W = np.asarray(p_hips_W, dtype=float)
    p = p_hips_W + raibert_offset(v_W, v_des_W, yaw_rate_des, stance_duration, base_height, cfg)
    p[..., 2] = cfg.ground_height
    return p


def touchdown_footholds(
    gait: Gait,
    t: float,
    p_WB: np.ndarray,
    R_WB: np.ndarray,
    v_W: np.ndarray,
    v_des_W: np.ndarray,
    yaw_rate_des: float,
    cfg: FootholdConfig = FootholdConfig(),
    p_BH: np.ndarray = DEFAULT_P_BH,
) -> np.ndarray:
    """Foothold of each foot's next touchdown, from the current state (for swing control).

    The hips are projected to ``t + gait.time_to_touchdown(t)`` with the desired velocity
    and yaw rate (:func:`predict_hip_positions`), then :func:`plan_footholds` is applied
    with ``h = p_WB.z - ground_height``. For a static gait (no touchdown ever) the result
    is the ground point below each current hip.

    Args:
        gait: the gait.
        t: current time [s].
        p_WB: (3,) base position [m].
        R_WB: (3, 3) base orientation.
        v_W: (3,) measured base velocity [m/s].
        v_des_W: (3,) desired base velocity [m/s].
        yaw_rate_des: desired yaw rate [rad/s].
        cfg: heuristic parameters.
        p_BH: (4, 3) hip positions in the base frame [m].

    Returns:
        (4, 3) footholds in the world [m].
    """
    p_WB = np.asarray(p_WB, dtype=float).reshape(3)
    if gait.is_static:
        p = predict_hip_positions(p_WB, R_WB, v_W, 0.0, 0.0, p_BH)
        p[:, 2] = cfg.ground_height
        return p
    hips = predict_hip_positions(p_WB, R_WB, v_des_W, yaw_rate_des, gait.time_to_touchdown(t), p_BH)
    return plan_footholds(
        hips,
        v_W,
        v_des_W,
        yaw_rate_des,
        gait.stance_duration,
        p_WB[2] - cfg.ground_height,
        cfg,
    )


def horizon_footholds(
    gait: Gait,
    t: float,
    dt: float,
    horizon: int,
    p_WF: np.ndarray,
    p_WB_ref: np.ndarray,
    R_WB_ref: np.ndarray,
    v_W: np.ndarray,
    v_des_W: np.ndarray,
    yaw_rate_des: float,
    cfg: FootholdConfig = FootholdConfig(),
    p_BH: np.ndarray = DEFAULT_P_BH,
) -> np.ndarray:
    """Contact point of every foot at every MPC step: the ``feet=(K, n_feet, 3)`` argument
    of the MPC's ``prediction_matrices``.

    Steps are those of :meth:`Gait.contact_schedule`, at times ``t_k = t + k dt``,
    k = 0..K-1. For foot i at step k:

    * if the foot has been in stance at every step 0..k, its current contact point
      ``p_WF[i]`` (it has not lifted off yet);
    * otherwise it swung at some step <= k; let ``t_td`` be the touchdown that ends its
      latest such swing. The entry is the planned foothold of that touchdown, for the
      swing steps (where it gets zero force; the position is only a placeholder, never
      NaN) as for the stance steps from the touchdown step on, until the next lift-off.

    The foothold of a touchdown at ``t_td`` follows :func:`plan_footholds`, with the hip
    predicted from the base reference at the step the foot lands on,
    ``j = min(k_td, K-1)`` with ``k_td`` the first step with ``t_k >= t_td``:
    ``p_hip = p_WB_ref[j] + (t_td - t_j) v_des + Rz(yaw_rate_des (t_td - t_j))
    R_WB_ref[j] p_BH_i`` (exact for a constant-velocity reference; an extrapolation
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

    Returns:
        (K, 4, 3) foot positions in the world [m].

    Raises:
        ValueError: if an array has the wrong shape.
    """
    K = int(horizon)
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

    stance = gait.contact_schedule(t, dt, K).T  # (K, 4)
    feet = np.broadcast_to(p_WF, (K, 4, 3)).copy()
    if not np.any(~stance):
        return feet

    steps = np.arange(K)
    times = t + dt * steps
    ttd = gait.time_to_touchdown(times)  # (K, 4)
    # Index of the latest swing step at or before k (-1: no lift-off yet).
    last_swing = np.maximum.accumulate(np.where(stance, -1, steps[:, None]), axis=0)
    k_idx, leg = np.nonzero(last_swing >= 0)
    src = last_swing[k_idx, leg]
    t_td = times[src] + ttd[src, leg]

    # Step the foot lands on; 1e-9 s tolerance as a touchdown at t_k belongs to step k.
    k_td = np.ceil((t_td - t) / dt - 1e-9).astype(int)
    j = np.minimum(k_td, K - 1)
    tau = t_td - times[j]
    hips = _predict_hips(
        p_WB_ref[j],
        R_WB_ref[j],
        np.asarray(v_des_W, dtype=float).reshape(3),
        float(yaw_rate_des),
        tau,
        p_BH[leg],
    )
    offsets = raibert_offset(
        v_W, v_des_W, yaw_rate_des, gait.stance_duration, p_WB_ref[j, 2] - cfg.ground_height, cfg
    )
    footholds = hips + offsets
    footholds[:, 2] = cfg.ground_height
    feet[k_idx, leg] = footholds
    return feet


def _smoothstep5(u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quintic smoothstep 10u^3 - 15u^4 + 6u^5 and its first two derivatives in u."""
    u2 = u * u
    f = u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
    df = 30.0 * u2 * (1.0 - u) ** 2
    ddf = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return f, df, ddf


def swing_trajectory(
    p_liftoff: np.ndarray,
    p_touchdown: np.ndarray,
    swing_height: float | np.ndarray,
    s: float | np.ndarray,
    swing_duration: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Swing-foot position, velocity and acceleration at swing progress ``s``.

    Horizontal: ``p_xy = p0 + (p1 - p0) f(s)`` with the quintic smoothstep
    ``f(u) = 10u^3 - 15u^4 + 6u^5`` (zero velocity and acceleration at both ends).
    Vertical: up from ``z0`` to the apex ``z_apex = max(z0, z1) + swing_height`` as
    ``z0 + (z_apex - z0) f(2s)`` for s <= 1/2, then down to ``z1`` as
    ``z_apex + (z1 - z_apex) f(2s - 1)``: the apex is reached at s = 1/2 and the vertical
    velocity is zero at lift-off, apex and touchdown; the profile is C2.
    Time derivatives use ``ds/dt = 1 / swing_duration``. ``s`` is clipped to [0, 1].

    Args:
        p_liftoff: (3,) or (n, 3) lift-off positions p0 [m].
        p_touchdown: (3,) or (n, 3) touchdown positions p1 [m].
        swing_height: apex height above the higher endpoint [m], scalar or (n,).
        s: swing progress in [0, 1] (``Gait.swing_phase``), scalar or (n,).
        swing_duration: duration of the swing [s], > 0.

    Returns:
        ``(pos, vel, acc)``, each (3,) or (n, 3): [m], [m/s], [m/s^2].

    Raises:
        ValueError: if ``swing_duration`` is not finite and > 0.
    """
    if not (math.isfinite(swing_duration) and swing_duration > 0.0):
        raise ValueError(f"swing_duration must be finite and > 0 [s], got {swing_duration}")
    p0 = np.asarray(p_liftoff, dtype=float)
    p1 = np.asarray(p_touchdown, dtype=float)
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    height = np.asarray(swing_height, dtype=float)
    shape = np.broadcast_shapes(p0.shape[:-1], p1.shape[:-1], s.shape, height.shape) + (3,)

    # Every axis is start + delta * f(arg) with the quintic f: x, y from p0 to p1 with
    # arg = s; z from z0 to the apex (arg = 2s) or from the apex to z1 (arg = 2s - 1).
    z0, z1 = p0[..., 2], p1[..., 2]
    z_apex = np.maximum(z0, z1) + height
    rising = s <= 0.5
    start = np.empty(shape)
    delta = np.empty(shape)
    arg = np.empty(shape)
    start[..., :2] = p0[..., :2]
    delta[..., :2] = p1[..., :2] - p0[..., :2]
    arg[..., :2] = s[..., None]
    start[..., 2] = np.where(rising, z0, z_apex)
    delta[..., 2] = np.where(rising, z_apex - z0, z1 - z_apex)
    arg[..., 2] = 2.0 * s - np.where(rising, 0.0, 1.0)
    f, df, ddf = _smoothstep5(arg)
    # d arg / dt: 1 / T horizontally, 2 / T vertically.
    rate = _AXIS_RATE / swing_duration
    slope = delta * rate
    return start + delta * f, slope * df, slope * rate * ddf


_AXIS_RATE = np.array([1.0, 1.0, 2.0])
