"""Gait timing and contact schedule (pure numpy).

A periodic gait is a clock: leg ``i`` has phase

    phi_i(t) = ((t - start_time) / period + phase_offsets[i]) mod 1,

it is in stance while ``phi_i < duty_factor`` and in swing otherwise, so phase 0 is a
touchdown and phase ``duty_factor`` a lift-off (the convention of MIT Cheetah's
``OffsetDurationGait``, ref. [4] of the paper). The paper's setting is a trot of period
0.5 s sampled by an MPC horizon of K = 10 steps of 0.05 s, one full gait cycle.

Two rules make the schedule usable from a standing start:

* Before ``start_time`` every foot is in stance (the clock is frozen at its value at
  ``start_time``), so a trot scenario starts with the robot standing.
* A swing that would have begun before ``start_time`` is skipped: that foot stays in
  stance until its first complete swing, so no foot starts in mid-air. With the standard
  offsets and duty factor 0.5 no swing is skipped (every foot is at phase 0 or 0.5 at
  ``start_time``).

At the exact instant of an event the foot is already in its new state (stance at a
touchdown, swing at a lift-off). Phases within ``PHASE_TOLERANCE`` of an event count as past it, so
step times built as ``t + k * dt`` in floating point land on the intended side.

Legs are ordered FL, FR, RL, RR throughout
(:data:`drake_qmpc.core.leg_kinematics.LEG_NAMES`). A switch from one gait to another is
:mod:`drake_qmpc.core.gait_switch`'s.
"""


import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drake_qmpc.core.grid import GridWindow


@dataclass(frozen=True)
class GaitSpec:
    """One row of :data:`GAIT_TABLE`: a named gait as data."""

    # Gait cycle duration [s].
    period: float
    # Fraction of the cycle each foot spends in stance, in (0, 1] [-].
    duty_factor: float
    # Touchdown phase offsets (FL, FR, RL, RR) [cycles]: leg i touches down when the
    # gait clock reads -offset_i (mod 1).
    phase_offsets: tuple[float, float, float, float]
    # Apex height of a swing foot [m].
    swing_height: float
    # One line for `qmpc list` and the docs.
    description: str = ""


#: The named gaits, tuned on the paper's robot (table1). Phase offsets follow MIT
#: Cheetah's OffsetDurationGait convention (phase 0 = touchdown); the walk is a lateral-
#: sequence four-beat walk (lift-offs RL, FL, RR, FR, a quarter cycle apart); the gallop
#: a transverse gallop (touchdowns FL, FR, RL, RR at 0, 0.2, 0.7, 0.9 of the cycle, MIT's
#: ``galloping`` mirrored). Gaits with a duty factor below 0.5 have flight phases.
GAIT_TABLE: dict[str, GaitSpec] = {
    "stand": GaitSpec(0.5, 1.0, (0.0, 0.0, 0.0, 0.0), 0.0, "all four feet down"),
    "walk": GaitSpec(0.8, 0.75, (0.25, 0.75, 0.0, 0.5), 0.08,
                     "four-beat walk, three feet down"),
    "trot": GaitSpec(0.5, 0.5, (0.0, 0.5, 0.5, 0.0), 0.08, "diagonal pairs (the paper's)"),
    "flying_trot": GaitSpec(0.4, 0.4, (0.0, 0.5, 0.5, 0.0), 0.08,
                            "trot with a flight phase after each pair"),
    "pace": GaitSpec(0.3, 0.5, (0.0, 0.5, 0.0, 0.5), 0.06, "lateral pairs"),
    "bound": GaitSpec(0.3, 0.5, (0.0, 0.0, 0.5, 0.5), 0.08, "front pair, rear pair"),
    "pronk": GaitSpec(0.3, 0.5, (0.0, 0.0, 0.0, 0.0), 0.06, "all four feet together"),
    "gallop": GaitSpec(0.3, 0.4, (0.0, 0.8, 0.3, 0.1), 0.08,
                       "transverse gallop (stretch)"),
}

#: Gait names in the order of the diagram's ``gait`` port (an index into this tuple).
GAIT_NAMES: tuple[str, ...] = tuple(GAIT_TABLE)

# Standard phase offsets (FL, FR, RL, RR) of each named gait, in cycles.
_STANDARD_OFFSETS = {name: spec.phase_offsets for name, spec in GAIT_TABLE.items()}


def gait_index(name: str) -> int:
    """Index of a gait name in :data:`GAIT_NAMES` (the ``gait`` port's value).

    Raises:
        ValueError: for an unknown name, listing the known ones.
    """
    try:
        return GAIT_NAMES.index(name)
    except ValueError:
        raise ValueError(f"unknown gait {name!r}; known: {', '.join(GAIT_NAMES)}") from None

#: Tolerance on phases [cycles]: events closer than this count as having happened.
PHASE_TOLERANCE = 1e-9
# Arrays of times up to this size are remembered by Gait.evaluate (an MPC horizon).
_MEMO_MAX_TIMES = 64


@dataclass
class GaitConfig:
    """Timing of a periodic gait (checked by :meth:`validate`, which :class:`Gait` calls)."""

    # Gait name, one of GAIT_NAMES (stand, walk, trot, flying_trot, pace, bound, pronk,
    # gallop); "stand" keeps all feet in stance. The other fields default to its row of
    # GAIT_TABLE.
    name: str = "trot"
    # Gait cycle duration [s]; None = the table's.
    period: float | None = None
    # Fraction of the period each foot spends in stance, in (0, 1] [-]; None = the table's.
    duty_factor: float | None = None
    # Per-leg phase offsets (FL, FR, RL, RR) in [0, 1) [cycles]; None = the table's
    # offsets of `name` (trot: 0, 0.5, 0.5, 0). A list so that Drake's YAML loader
    # accepts it.
    phase_offsets: list[float] | None = None
    # Apex height of a swing foot above the higher of its lift-off and touchdown points
    # [m]; None = the table's.
    swing_height: float | None = None
    # Time before which every foot is in stance (standing start) [s].
    start_time: float = 0.0

    def resolved(self) -> "GaitConfig":
        """A copy with the fields left None filled from the table's row of ``name``.

        The fields stay None in the configuration itself: Drake's YAML loader sets them
        after construction (on a default ``GaitConfig(name="stand")``, for instance), so a
        value filled in at construction could not be told from one the file gave.
        """
        spec = GAIT_TABLE.get(self.name)
        if spec is None:
            return dataclasses.replace(self)
        return dataclasses.replace(self, **{
            f: getattr(spec, f) if getattr(self, f) is None else getattr(self, f)
            for f in ("period", "duty_factor", "swing_height")})

    def validate(self) -> None:
        """Raise ValueError naming the first field out of range (fields left None take
        the table's values, :meth:`resolved`)."""
        if self.name not in GAIT_TABLE:
            raise ValueError(f"name: unknown gait {self.name!r}; known: {', '.join(GAIT_NAMES)}")
        self = self.resolved()
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"period must be finite and > 0 [s], got {self.period}")
        if not (0.0 < self.duty_factor <= 1.0):
            raise ValueError(f"duty_factor must be in (0, 1], got {self.duty_factor}")
        if self.phase_offsets is not None:
            offsets = np.asarray(self.phase_offsets, dtype=float)
            if offsets.shape != (4,):
                raise ValueError(
                    f"phase_offsets must have 4 entries (FL, FR, RL, RR), got shape {offsets.shape}"
                )
            if not np.all((offsets >= 0.0) & (offsets < 1.0)):
                raise ValueError(f"phase_offsets must lie in [0, 1), got {self.phase_offsets}")
        if not (math.isfinite(self.swing_height) and self.swing_height >= 0.0):
            raise ValueError(f"swing_height must be finite and >= 0 [m], got {self.swing_height}")
        if not math.isfinite(self.start_time):
            raise ValueError(f"start_time must be finite [s], got {self.start_time}")

    def offsets(self) -> np.ndarray:
        """Phase offsets actually used: (4,) [cycles] (``phase_offsets`` or the standard ones)."""
        if self.phase_offsets is None:
            return np.array(_STANDARD_OFFSETS[self.name], dtype=float)
        return np.asarray(self.phase_offsets, dtype=float).copy()


@dataclass(frozen=True)
class GaitState:
    """Snapshot of the gait at one time (or a stack of times).

    Every field has shape ``(4,)`` for a scalar time, or ``t.shape + (4,)`` for an
    array of times; the last axis is the leg (FL, FR, RL, RR).
    """

    # Clock phase in [0, 1) [cycles]; frozen at its start_time value before start_time.
    phase: np.ndarray
    # True where the foot is in stance.
    in_stance: np.ndarray
    # Progress through the current stance in [0, 1] [-]; 0 for swing feet and static gaits.
    stance_phase: np.ndarray
    # Progress through the current swing in [0, 1] [-]; 0 for stance feet.
    swing_phase: np.ndarray
    # Time until the next touchdown [s]; inf for a static gait.
    time_to_touchdown: np.ndarray
    # Time until the next lift-off [s]; inf for a static gait.
    time_to_liftoff: np.ndarray
    # Duration of the leg's current (stance feet: next) swing [s]; 0 for a static gait.
    # Per leg, as a gait switch lets a leg finish the old gait's swing.
    swing_duration: np.ndarray


class Gait:
    """Evaluates a :class:`GaitConfig`: phases, contact states and event times.

    Every query takes a time ``t`` [s], a float or an array of any shape, and returns
    arrays of shape ``np.shape(t) + (4,)`` (the contact schedule is transposed to the
    MPC's (4, K) layout). Evaluation is a handful of vectorized numpy operations (~25 us
    for any number of times); a controller that reads the gait at its ticks and on its
    MPC horizon serves them from a window evaluated at once (:meth:`sample_on_grid`).

    Args:
        config: the gait timing.
    """

    def __init__(self, config: GaitConfig | None = None, *, clock_start: float | None = None,
                 hold: np.ndarray | None = None) -> None:
        config = (GaitConfig() if config is None else config).resolved()
        config.validate()
        self._config = config
        self._offsets = config.offsets()
        # The clock starts at clock_start (default: config.start_time); leg i stays in
        # stance before hold[i] (default: the clock start) and skips the swings that
        # would lift off before it (a gait switch's handover, GaitTransition).
        self._clock_start = float(config.start_time if clock_start is None else clock_start)
        self._hold = (np.full(4, self._clock_start) if hold is None
                      else np.asarray(hold, dtype=float).reshape(4).copy())
        # "stand" and a duty factor of 1 never lift a foot.
        self._static = config.name == "stand" or config.duty_factor >= 1.0
        # The last few states of a scalar time or a short array of times (read-only): a
        # controller tick asks for the same times several times (lift-off bookkeeping,
        # swing legs, footholds; the MPC's schedule and its horizon footholds).
        self._memo: dict[object, GaitState] = {}
        self._grid: GridWindow | None = None

    @property
    def config(self) -> GaitConfig:
        """The gait's configuration."""
        return self._config

    @property
    def is_static(self) -> bool:
        """True if no foot ever lifts off ("stand", or a duty factor of 1)."""
        return self._static

    @property
    def period(self) -> float:
        """Gait cycle duration [s]."""
        return self._config.period

    @property
    def stance_duration(self) -> float:
        """Duration of one stance, ``duty_factor * period`` [s]; inf for a static gait."""
        if self._static:
            return math.inf
        return self._config.duty_factor * self._config.period

    @property
    def swing_duration(self) -> float:
        """Duration of one swing, ``(1 - duty_factor) * period`` [s]; 0 for a static gait."""
        if self._static:
            return 0.0
        return (1.0 - self._config.duty_factor) * self._config.period

    def evaluate(self, t: float | np.ndarray) -> GaitState:
        """All per-leg gait quantities at time(s) ``t`` in one pass.

        Args:
            t: time [s], scalar or array of any shape.

        Returns:
            A :class:`GaitState` whose fields have shape ``np.shape(t) + (4,)``; for a
            scalar ``t`` or up to 64 times its arrays are read-only (they are shared
            between calls).
        """
        grid = self._grid
        if isinstance(t, float) or np.ndim(t) == 0:
            key = float(t)
            state = self._memo.get(key)
            if state is None:
                row = grid.row(key) if grid is not None else None
                if row is not None:
                    state = self._unpack(row)
                else:
                    state = self._frozen(self._evaluate(key))
                self._remember(key, state)
            return state
        t = np.asarray(t, dtype=float)
        if grid is not None and t.ndim == 1:
            rows = grid.rows(t)
            if rows is not None:
                return self._unpack(rows)
        if t.size > _MEMO_MAX_TIMES:
            return self._evaluate(t)
        key = (t.shape, t.tobytes())
        state = self._memo.get(key)
        if state is None:
            state = self._frozen(self._evaluate(t))
            self._remember(key, state)
        return state

    def sample_on_grid(self, period: float, window: int = 500) -> None:
        """Serve the times on the grid ``j * period`` (a controller's ticks and the MPC's
        horizon points) from windows of ``window`` grid points evaluated at once
        (:class:`~drake_qmpc.core.grid.GridWindow`); other times as before."""
        self._grid = GridWindow(self._packed, period, window)

    def _packed(self, times: np.ndarray) -> np.ndarray:
        s = self._evaluate(times)
        return np.hstack([s.phase, s.in_stance, s.stance_phase, s.swing_phase,
                          s.time_to_touchdown, s.time_to_liftoff, s.swing_duration])

    @staticmethod
    def _unpack(rows: np.ndarray) -> GaitState:
        stance = rows[..., 4:8] > 0.5
        stance.setflags(write=False)
        return GaitState(rows[..., 0:4], stance, rows[..., 8:12], rows[..., 12:16],
                         rows[..., 16:20], rows[..., 20:24], rows[..., 24:28])

    @staticmethod
    def _frozen(state: GaitState) -> GaitState:
        for value in vars(state).values():
            value.setflags(write=False)
        return state

    def _remember(self, key, state: GaitState) -> None:
        if len(self._memo) >= 8:
            self._memo.clear()
        self._memo[key] = state

    def _evaluate(self, t: float | np.ndarray) -> GaitState:
        cfg = self._config
        T = cfg.period
        c = self._clock_start
        t = np.asarray(t, dtype=float)[..., None]
        tau = np.maximum(t - c, 0.0)  # the clock is frozen before its start
        cycles = tau / T + self._offsets
        phase = np.clip(cycles - np.floor(cycles + PHASE_TOLERANCE), 0.0, 1.0 - PHASE_TOLERANCE)
        shape = phase.shape

        if self._static:
            inf = np.full(shape, math.inf)
            zero = np.zeros(shape)
            return GaitState(phase, np.ones(shape, dtype=bool), zero, zero.copy(), inf,
                             inf.copy(), zero.copy())

        duty, t_sw, t_st = cfg.duty_factor, self.swing_duration, self.stance_duration
        # Lift-offs of leg i are at c + (n + duty - offset_i) T, n integer; the swing of
        # lift-off L_n lasts until L_n + t_sw. A swing whose lift-off precedes the leg's
        # hold time is skipped (the foot stays down).
        lift0 = c + (duty - self._offsets) * T  # n = 0
        hold = self._hold
        n_last = np.floor((t - lift0) / T + PHASE_TOLERANCE)  # latest lift-off at or before t
        last = lift0 + n_last * T
        in_swing = (t - last < t_sw - PHASE_TOLERANCE * T) & (last >= hold - PHASE_TOLERANCE * T) & (t >= c)
        in_stance = ~in_swing
        # Next valid lift-off strictly after t (or at t for a foot still down).
        start = np.maximum(t, hold)
        n_next = np.ceil((start - lift0) / T - PHASE_TOLERANCE)
        nxt = lift0 + n_next * T
        # A lift-off exactly at t counts as happened (the foot is in swing then), so a
        # stance foot's next lift-off is later than t.
        nxt = np.where(in_stance & (nxt <= t + PHASE_TOLERANCE * T) & (start <= t), nxt + T, nxt)
        nxt = np.where(in_stance & (nxt < t - PHASE_TOLERANCE * T), nxt + T, nxt)
        ttl_stance = nxt - t
        ttd_swing = last + t_sw - t
        time_to_liftoff = np.where(in_stance, ttl_stance, ttd_swing + t_st)
        time_to_touchdown = np.where(in_stance, ttl_stance + t_sw, ttd_swing)

        stance_phase = np.where(in_stance, np.clip(1.0 - time_to_liftoff / t_st, 0.0, 1.0),
                                0.0)
        swing_phase = np.where(in_stance, 0.0, np.clip((t - last) / t_sw, 0.0, 1.0))
        return GaitState(phase, in_stance, stance_phase, swing_phase, time_to_touchdown,
                         time_to_liftoff, np.full(shape, t_sw))

    def leg_phase(self, t: float | np.ndarray) -> np.ndarray:
        """Clock phase of each leg in [0, 1) [cycles], shape ``np.shape(t) + (4,)``."""
        return self.evaluate(t).phase

    def in_stance(self, t: float | np.ndarray) -> np.ndarray:
        """True where the foot is in stance, shape ``np.shape(t) + (4,)``."""
        return self.evaluate(t).in_stance

    def stance_phase(self, t: float | np.ndarray) -> np.ndarray:
        """Progress through the current stance in [0, 1]; 0 for swing feet.

        Computed as ``1 - time_to_liftoff / stance_duration`` clipped to [0, 1] (= phase /
        duty_factor in steady state), so a foot standing before ``start_time`` ramps up to
        1 as its first lift-off approaches. Always 0 for a static gait.
        """
        return self.evaluate(t).stance_phase

    def swing_phase(self, t: float | np.ndarray) -> np.ndarray:
        """Progress through the current swing in [0, 1] (0 at lift-off); 0 for stance feet.

        This is the ``s`` argument of :func:`drake_qmpc.core.foothold.swing_trajectory`.
        """
        return self.evaluate(t).swing_phase

    def time_to_touchdown(self, t: float | np.ndarray) -> np.ndarray:
        """Time until each foot's next touchdown [s]; for a stance foot, the one ending its
        next swing. inf for a static gait. Shape ``np.shape(t) + (4,)``."""
        return self.evaluate(t).time_to_touchdown

    def time_to_liftoff(self, t: float | np.ndarray) -> np.ndarray:
        """Time until each foot's next lift-off [s]; for a swing foot, the one ending its
        next stance. inf for a static gait. Shape ``np.shape(t) + (4,)``."""
        return self.evaluate(t).time_to_liftoff

    def contact_schedule(self, t: float, dt: float, horizon: int) -> np.ndarray:
        """Contact schedule of the MPC horizon.

        Step ``k`` (k = 0..K-1) is sampled at its start time ``t + k * dt``: the contact
        state there is taken to hold for the whole step, which is what a zero-order-hold
        force over ``[t_k, t_k + dt)`` sees. With the paper's trot (period 0.5 s, duty
        0.5) and K = 10, dt = 0.05 s, every leg is in stance for exactly 5 steps.

        Args:
            t: time of step 0 [s].
            dt: MPC step duration ΔT [s], > 0.
            horizon: number of steps K, >= 1.

        Returns:
            (4, K) bool, True = stance.

        Raises:
            ValueError: if ``dt`` or ``horizon`` is out of range.
        """
        return self.evaluate(self.step_times(t, dt, horizon)).in_stance.T.copy()

    @staticmethod
    def step_times(t: float, dt: float, horizon: int) -> np.ndarray:
        """The times ``t + k dt``, k = 0..K-1, of the MPC horizon's steps [s], (K,).

        Raises:
            ValueError: if ``dt`` or ``horizon`` is out of range.
        """
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be finite and > 0 [s], got {dt}")
        if int(horizon) != horizon or horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1, got {horizon}")
        return t + dt * np.arange(int(horizon))
