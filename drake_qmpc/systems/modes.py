"""ModeManager: the controller's mode (passive, damping, locomotion) as state, its changes
and their reasons (:mod:`drake_qmpc.core.modes`)."""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.layout import VectorLayout
from drake_qmpc.core.modes import MODES, START, ModeConfig, next_mode, tilt_of


class ModeManager(LeafSystem):
    """Decides the controller's mode at every control tick.

    .. pydrake_system::

        name: ModeManager
        input_ports:
        - estimated_state
        - joint_torques
        - e_stop
        - mode_request
        output_ports:
        - mode

    ``e_stop`` (1; > 0.5: pressed) and ``mode_request`` (1; a mode's number, -1: none) may
    be left unconnected (not pressed, no request); the e-stop is also pressed inside the
    ``e_stop_windows`` ((start, end), ... [s]). ``mode`` (3,) is [mode, reason of its last
    change, time of that change [s]] (:data:`~drake_qmpc.core.modes.MODES`,
    :data:`~drake_qmpc.core.modes.REASONS`).

    State (discrete): [mode, reason, entered at, and how long each fault has held: a
    non-finite estimate, torques at the limits, the tilt] [s].
    """

    def __init__(self, config: ModeConfig, layout: VectorLayout, effort_limits, *,
                 period: float = 0.002, e_stop_windows=()):
        super().__init__()
        config.validate()
        self._cfg = config
        self._period = float(period)
        self._quat = layout.quat
        self._limits = np.asarray(effort_limits, dtype=float)
        self._windows = tuple((float(w.start), float(w.end)) for w in e_stop_windows)
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._tau_port = self.DeclareVectorInputPort("joint_torques", self._limits.size)
        self._estop_port = self.DeclareVectorInputPort("e_stop", BasicVector([0.0]))
        self._request_port = self.DeclareVectorInputPort("mode_request", BasicVector([-1.0]))
        self._state = self.DeclareDiscreteState(
            np.array([MODES[config.initial], START, 0.0, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareVectorOutputPort("mode", 3, self._CalcMode,
                                     prerequisites_of_calc={self.discrete_state_ticket(
                                         self._state)})

    def _Read(self, port, context, default: float) -> float:
        return float(port.Eval(context)[0]) if port.HasValue(context) else default

    def _Update(self, context, discrete_state):
        s = discrete_state.get_mutable_vector(self._state).get_mutable_value()
        t = context.get_time()
        x = self._state_port.Eval(context)
        tau = self._tau_port.Eval(context)
        cfg, h = self._cfg, self._period
        estop = self._Read(self._estop_port, context, 0.0) > 0.5 or \
            any(a <= t < b for a, b in self._windows)
        request = int(round(self._Read(self._request_port, context, -1.0)))
        finite = bool(np.all(np.isfinite(x)))
        saturated = bool(np.any(np.abs(tau) >= 0.99 * self._limits))
        tilt = tilt_of(x[self._quat]) if finite else math.nan
        s[3] = s[3] + h if not finite else 0.0
        s[4] = s[4] + h if saturated else 0.0
        s[5] = s[5] + h if finite and tilt > cfg.tilt_limit else 0.0
        mode, reason = next_mode(int(s[0]), request, estop, (s[3], s[4], s[5]), cfg)
        if reason >= 0:
            s[0], s[1], s[2] = mode, reason, t

    def _CalcMode(self, context, output: BasicVector):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[:3])
