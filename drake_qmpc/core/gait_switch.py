"""Switching gaits at phase-consistent instants (pure numpy).

A switch happens at an instant ``t_s`` (:func:`switch_gait`): the request waits for the
current gait's next cycle start (any instant for a static gait), a leg in stance at
``t_s`` hands over to the new gait there, a leg in swing finishes the old gait's swing and
hands over at its touchdown. :class:`GaitTransition` is the contact schedule across the
switch. Its whole state is one vector (:data:`SWITCH_STATE`), kept in the
reference system's Context; the functions here are pure functions of it.
"""


import math

import numpy as np

from drake_qmpc.core.gait import PHASE_TOLERANCE, Gait, GaitConfig, GaitState
from drake_qmpc.core.layout import VectorLayout
from drake_qmpc.core.leg_kinematics import LEG_NAMES

#: A gait switch's state (kept in the Context, (16,)): [old gait index, old clock start
#: [s], old holds (4) [s], new gait index, new clock start [s], new holds (4) [s],
#: handover times (4) [s]], legs FL, FR, RL, RR.
SWITCH_STATE = VectorLayout("gait_switch", [
    ("old", ("old_gait",)), ("old_clock", ("old_clock_start",)),
    ("old_hold", tuple(f"old_hold_{leg}" for leg in LEG_NAMES)),
    ("new", ("new_gait",)), ("new_clock", ("new_clock_start",)),
    ("new_hold", tuple(f"new_hold_{leg}" for leg in LEG_NAMES)),
    ("handover", tuple(f"handover_{leg}" for leg in LEG_NAMES))])
SWITCH_STATE_SIZE = SWITCH_STATE.size
_OLD, _OLD_CLOCK, _OLD_HOLD = (SWITCH_STATE.index("old"), SWITCH_STATE.index("old_clock"),
                               SWITCH_STATE.old_hold)
_NEW, _NEW_CLOCK, _NEW_HOLD = (SWITCH_STATE.index("new"), SWITCH_STATE.index("new_clock"),
                               SWITCH_STATE.new_hold)
_HANDOVER = SWITCH_STATE.handover
_LONG_AGO = -1.0e9


class GaitTransition:
    """The contact schedule across a gait switch: leg i follows the old gait before its
    handover time ``h_i`` and the new gait from then on.

    A switch happens at an instant ``t_s`` (:func:`switch_gait`); a leg in stance at
    ``t_s`` hands over at ``t_s``, a leg in swing finishes the old gait's swing and hands
    over at its touchdown. The new gait's clock starts at ``t_s`` and it skips every swing
    that would lift a leg off before its hold time (a leg that just landed stays down for
    at least half a stance, and no leg lifts before the last old swing has landed), so no
    foot is ever asked to be in the air where it is not, no stance is cut short, and the
    two gaits' swings never overlap. It has the interface of :class:`Gait` that the motion
    generator uses (``evaluate``, ``in_stance``, ``contact_schedule``, ``step_times``,
    ``stance_duration``, ``swing_duration``).

    Args:
        old, new: the gaits before and after.
        handover: (4,) handover times [s].
    """

    def __init__(self, old: Gait, new: Gait, handover) -> None:
        self.old, self.new = old, new
        self._handover = np.asarray(handover, dtype=float).reshape(4)
        self._plain = bool(np.all(self._handover <= _LONG_AGO / 2))
        self._memo: dict[object, GaitState] = {}
        self.step_times = Gait.step_times

    @property
    def config(self) -> GaitConfig:
        return self.new.config

    @property
    def is_static(self) -> bool:
        return self.new.is_static and self._plain

    @property
    def period(self) -> float:
        return self.new.period

    @property
    def stance_duration(self) -> float:
        """The new gait's stance duration (the footholds are the new gait's), or the old
        one's when the new gait is static (its swings are the old gait's)."""
        d = self.new.stance_duration
        return d if math.isfinite(d) else self.old.stance_duration

    @property
    def swing_duration(self) -> float:
        d = self.new.swing_duration
        return d if d > 0.0 else self.old.swing_duration

    def evaluate(self, t: float | np.ndarray) -> GaitState:
        """As :meth:`Gait.evaluate`, leg by leg from the old or the new gait."""
        if self._plain:
            return self.new.evaluate(t)
        key = float(t) if np.ndim(t) == 0 else (np.shape(t), np.asarray(t, float).tobytes())
        state = self._memo.get(key)
        if state is not None:
            return state
        a, b = self.old.evaluate(t), self.new.evaluate(t)
        use_new = np.asarray(t, dtype=float)[..., None] >= self._handover
        state = GaitState(*(np.where(use_new, getattr(b, f), getattr(a, f))
                            for f in GaitState.__dataclass_fields__))
        if len(self._memo) >= 8:
            self._memo.clear()
        self._memo[key] = state
        return state

    def in_stance(self, t):
        return self.evaluate(t).in_stance

    def contact_schedule(self, t: float, dt: float, horizon: int) -> np.ndarray:
        return self.evaluate(self.step_times(t, dt, horizon)).in_stance.T.copy()


def initial_switch_state(index: int, t0: float, lead: float) -> np.ndarray:
    """(16,) switch state of a run that starts standing in gait ``index`` at ``t0``: the
    gait's clock starts at ``t0 + lead`` (every foot down until then)."""
    start = t0 + lead
    out = np.zeros(SWITCH_STATE_SIZE)
    out[_OLD] = out[_NEW] = index
    out[_OLD_CLOCK] = out[_NEW_CLOCK] = start
    out[_OLD_HOLD] = out[_NEW_HOLD] = start
    out[_HANDOVER] = _LONG_AGO
    return out


def switch_index(state) -> int:
    """The gait a switch state is in (or switching to): an index into GAIT_NAMES."""
    return int(round(float(state[_NEW])))


def make_transition(state, configs) -> GaitTransition:
    """The :class:`GaitTransition` of a switch state.

    Args:
        state: (16,) switch state.
        configs: GaitConfig per gait index (GAIT_NAMES order).
    """
    s = np.asarray(state, dtype=float)
    old = Gait(configs[int(round(s[_OLD]))], clock_start=s[_OLD_CLOCK], hold=s[_OLD_HOLD])
    new = Gait(configs[int(round(s[_NEW]))], clock_start=s[_NEW_CLOCK], hold=s[_NEW_HOLD])
    return GaitTransition(old, new, s[_HANDOVER])


def switch_gait(state, t: float, requested: int, configs, lead: float) -> np.ndarray:
    """The switch state after a request for gait ``requested`` at time t.

    A request is taken when the previous switch is complete (every leg handed over) and
    becomes effective at the next phase-consistent instant ``t_s >= t + lead``: for a
    static gait any instant, else the start of a cycle of the current gait's clock (its
    phase 0, where the reference leg touches down). ``lead`` lets the MPC see the new
    schedule over its horizon before it starts. Until then the state is unchanged, and
    the caller asks again at its next tick.

    Args:
        state: (16,) the switch state.
        t: time [s].
        requested: index of the requested gait (GAIT_NAMES).
        configs: GaitConfig per gait index.
        lead: least time from the request to the switch [s].

    Returns:
        (16,) the new switch state (the same values if nothing changes).
    """
    s = np.asarray(state, dtype=float).copy()
    if requested == switch_index(s) or t < float(np.max(s[_HANDOVER])):
        return s
    current = make_transition(s, configs)
    gait = current.new
    earliest = t + lead
    if gait.is_static:
        t_s = earliest
    else:
        c, T = s[_NEW_CLOCK], gait.period
        t_s = c + math.ceil((earliest - c) / T - PHASE_TOLERANCE) * T
        t_s = max(t_s, earliest) if t_s < c else t_s
    at = current.evaluate(t_s)
    stance = np.asarray(at.in_stance)
    handover = np.where(stance, t_s, t_s + np.asarray(at.time_to_touchdown))
    new_cfg = configs[requested]
    new_gait = Gait(new_cfg)
    # A leg stays down at least half a stance of the new gait after its touchdown, the
    # last one before t_s or the one that ends its swing.
    settle = 0.0 if new_gait.is_static else 0.5 * new_gait.stance_duration
    old_stance = current.stance_duration
    with np.errstate(invalid="ignore"):
        elapsed = old_stance - np.asarray(at.time_to_liftoff)  # in stance so far at t_s
    elapsed = np.where(np.isfinite(elapsed), elapsed, math.inf)
    hold = np.where(stance, np.maximum(t_s, t_s - elapsed + settle), handover + settle)
    # No leg starts a swing of the new gait while one still finishes the old gait's: two
    # gaits' swings overlapping can leave a single foot down.
    hold = np.maximum(hold, float(np.max(handover)))
    out = s.copy()
    out[_OLD], out[_OLD_CLOCK], out[_OLD_HOLD] = s[_NEW], s[_NEW_CLOCK], s[_NEW_HOLD]
    out[_NEW], out[_NEW_CLOCK], out[_NEW_HOLD] = requested, t_s, hold
    out[_HANDOVER] = handover
    return out
