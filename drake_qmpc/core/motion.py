"""The motion generator of Fig. 2 in numpy: what the MPC and the legs are asked to do.

From the offline body reference (Sec. IV-A) and the gait, :class:`MotionGenerator` gives

- the MPC's command over the horizon (:meth:`MotionGenerator.mpc_command`): the reference
  states x_1..x_K of the QP (30), the contact schedule and the feet's contact points per
  step (Raibert-style footholds inside the horizon, the paper's [4]);
- the legs' joint and foot references at one instant (:meth:`MotionGenerator.leg_reference`,
  the ``leg_reference`` layout of :mod:`drake_qmpc.core.leg_reference`);
- the lift-off bookkeeping of the swing legs (:meth:`MotionGenerator.update_liftoff`), a
  pure function of the previous bookkeeping, so its caller keeps it (the reference
  systems, ``OfflineReference`` and ``CommandReference``, in their Context).

It holds no state: the body reference and the gait are read through caches of pure
functions of time (:class:`~drake_qmpc.core.grid.GridWindow`).
"""

from __future__ import annotations

import math

import numpy as np

from drake_qmpc.core.body_reference import BodyReference, GridSampler
from drake_qmpc.core.foothold import FootholdConfig, horizon_footholds
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.jit import njit, writable
from drake_qmpc.core.layout import STATE, VectorLayout
from drake_qmpc.core.leg_kinematics import LegGeometry, foothold_centers_base
from drake_qmpc.core.leg_reference import LegReferencePlanner
from drake_qmpc.core.mpc_qp import MpcCommand, MpcReference

#: Columns of a body reference row (:attr:`GridSampler.COLUMNS`).
_P, _V, _RPY, _W, _R = (GridSampler.COLUMNS[k] for k in
                        ("p_WC", "v_WC", "rpy", "w_WB_W", "R_WB"))


class MotionGenerator:
    """Body references over the horizon, contact schedule, footholds and leg references.

    Args:
        body_reference: the offline body reference (None: every call gives the body
            reference's rows, e.g. a velocity command's).
        gait: the gait (read on this generator's grid of ``period``).
        horizon: MPC steps K; dt: MPC step Delta T [s].
        period: the grid the caller evaluates on (its update period) [s].
        foothold: parameters of the Raibert heuristic.
        geometry: leg geometry (hips for the footholds, kinematics).
        layout: the layout of the estimated state.
    """

    def __init__(self, body_reference: BodyReference | None, gait: Gait, *, horizon: int, dt: float,
                 period: float, geometry: LegGeometry, foothold: FootholdConfig | None = None,
                 layout: VectorLayout = STATE):
        self.body_reference = body_reference
        # Its own copy of the gait, read on this generator's grid (Gait.sample_on_grid).
        self.gait = Gait(gait.config)
        self.gait.sample_on_grid(period)
        self.horizon = int(horizon)
        self.dt = float(dt)
        self._foothold = foothold or FootholdConfig()
        self._foothold.validate()
        self._p_BH = foothold_centers_base(geometry)
        self._legs = LegReferencePlanner(self.gait, gait.config.swing_height, geometry,
                                         self._foothold, layout)
        # The leg references need the body reference at every tick, the MPC command on
        # its horizon: both read one grid sampled ahead.
        self._grid = None if body_reference is None else GridSampler(body_reference, period)

    def body_reference_at(self, t: float) -> np.ndarray:
        """(12,) [p_ref, rpy_ref, v_ref, w_ref] at time t."""
        row = self._grid.row(t)
        return np.concatenate([row[_P], row[_RPY], row[_V], row[_W]])

    def mpc_command(self, t: float, v_WB: np.ndarray, feet: np.ndarray, *, rows=None,
                    gait=None) -> MpcCommand:
        """The MPC's command at time t.

        The footholds inside the horizon follow the body reference; the measured velocity
        enters their Raibert term.

        Args:
            t: time of step 0 [s].
            v_WB: (3,) estimated base velocity in world [m/s].
            feet: (4, 3) contact points of the feet in world [m].
            rows: (K + 1, 24) body reference rows at t + k dt (GridSampler.COLUMNS), in
                place of the offline reference's (a velocity command's,
                :func:`drake_qmpc.core.command.horizon_reference`).
            gait: the gait in place of this generator's (across a gait switch).

        Returns:
            References x_1..x_K, the (4, K) schedule and the (K, 4, 3) contact points.
        """
        K, dt = self.horizon, self.dt
        if rows is None:
            rows = self._grid.rows(t + dt * np.arange(K + 1))  # x_0 .. x_K
        gait = self.gait if gait is None else gait
        p, v, w = rows[:, _P], rows[:, _V], rows[:, _W]
        R = rows[:, _R].reshape(K + 1, 3, 3)
        # The gait at the steps, read once for the schedule (Gait.contact_schedule's) and
        # the footholds.
        steps = gait.evaluate(gait.step_times(t, dt, K))
        schedule = steps.in_stance.T.copy()
        feet_k = horizon_footholds(gait, t, dt, K, feet, p[:K], R[:K], v_WB, v[0],
                                   float(w[0, 2]), self._foothold, self._p_BH, steps=steps)
        reference = MpcReference(p=p[1:], v=v[1:], R=R[1:], w=w[1:])
        return MpcCommand(t, reference, schedule, feet_k)

    def initial_liftoff(self, t: float, feet: np.ndarray, gait=None) -> np.ndarray:
        """(16,) bookkeeping at the start: [stance (4), lift-off points (12) = the feet]."""
        stance = (self.gait if gait is None else gait).in_stance(t).astype(float)
        return np.concatenate([stance, np.asarray(feet, dtype=float).reshape(-1)])

    def update_liftoff(self, book: np.ndarray, t: float, feet: np.ndarray, gait=None,
                       out: np.ndarray | None = None) -> np.ndarray:
        """The bookkeeping after time t: a foot in stance keeps updating its lift-off
        point to its contact point; it freezes when the foot lifts.

        Args:
            book: (16,) the previous bookkeeping [was_stance (4), lift-off points (12)].
            t: time [s]; feet: (12,) contact points of the feet in world [m].
            out: (16,) where to write it (a new array if None; may be ``book``).
        """
        stance = (self.gait if gait is None else gait).in_stance(t)
        if out is None:
            out = np.empty(16)
        _liftoff_into(writable(book), writable(stance, np.float64),
                      writable(feet).reshape(-1), out)
        return out

    def leg_reference(self, t: float, x: np.ndarray, feet: np.ndarray,
                      book: np.ndarray, *, row=None, gait=None) -> np.ndarray:
        """Joint and foot references (the ``leg_reference`` layout) at time t.

        Stance legs: the foot stays at its contact point (q_ref by IK of it in the
        estimated base frame, qdot_ref so that it does not move in world). Swing legs:
        the swing trajectory from the lift-off point to the foothold planned now
        (:class:`~drake_qmpc.core.leg_reference.LegReferencePlanner`).

        Args:
            t: time [s]; x: the estimated state (plant layout); feet: (4, 3) contact
                points [m]; book: (16,) the lift-off bookkeeping.
            row: (24,) the body reference row at t in place of the offline one's.
            gait: the gait in place of this generator's.
        """
        if row is None:
            row = self._grid.row(t)
        return self._legs(t, x, feet, np.asarray(book)[4:].reshape(4, 3), row[_V],
                          row[_W][2], gait)


@njit
def _liftoff_into(book, stance, feet, out) -> None:
    """:meth:`MotionGenerator.update_liftoff` into ``out``: ``stance`` (4) 0/1, ``feet``
    (12)."""
    for k in range(16):
        out[k] = book[k]
    for i in range(4):
        out[i] = stance[i]
        j = 3 * i
        if stance[i] > 0.5 and math.isfinite(feet[j] + feet[j + 1] + feet[j + 2]):
            out[4 + j], out[5 + j], out[6 + j] = feet[j], feet[j + 1], feet[j + 2]
