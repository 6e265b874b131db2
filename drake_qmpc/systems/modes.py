"""ModeManager: the controller's mode (passive, damping, lie down, stand up, locomotion) as
state, its changes and their reasons (:mod:`drake_qmpc.core.modes`)."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.jit import writable
from drake_qmpc.core.layout import VectorLayout
from drake_qmpc.core.modes import MODES, START, ModeConfig, _mode_tick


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
    ``e_stop_windows`` ((start, end), ... [s]), and the config's ``requests`` are pressed
    at their times (each on the first tick at or after it). ``mode`` (3,) is [mode, reason of its last
    change, time of that change [s]] (:data:`~drake_qmpc.core.modes.MODES`,
    :data:`~drake_qmpc.core.modes.REASONS`).

    State (discrete): [mode, reason, entered at] (the output), how long each fault has
    held [s] (a non-finite estimate, torques at the limits, the tilt), and the number of
    the config's requests pressed so far. One compiled tick
    (:func:`~drake_qmpc.core.modes._mode_tick`).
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
        self._mode = self.DeclareDiscreteState(np.array([MODES[config.initial], START, 0.0]))
        self._timers = self.DeclareDiscreteState(3)
        requests = sorted(config.requests, key=lambda r: r.at)
        self._requests = tuple((float(r.at), MODES[r.mode]) for r in requests)
        self._next_request = self.DeclareDiscreteState(1)
        self._cfg_array = np.array(config.limits() + (config.tilt_limit,))
        self._quat0 = int(layout.quat.start)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self._period, offset_sec=0.0,
                                                update=self._Update)
        self.DeclareStateOutputPort("mode", self._mode)

    def _Update(self, context, discrete_state):
        # discrete_state holds the current values: updated in place.
        mode = discrete_state.get_mutable_vector(self._mode).get_mutable_value()
        timers = discrete_state.get_mutable_vector(self._timers).get_mutable_value()
        t = context.get_time()
        estop = (self._estop_port.HasValue(context)
                 and self._estop_port.Eval(context)[0] > 0.5) or \
            any(a <= t < b for a, b in self._windows)
        request = int(round(self._request_port.Eval(context)[0])) \
            if self._request_port.HasValue(context) else -1
        if self._requests:
            pressed = discrete_state.get_mutable_vector(self._next_request)
            k = int(pressed[0])
            if k < len(self._requests) and self._requests[k][0] <= t and request < 0:
                request = self._requests[k][1]
                pressed[0] = k + 1
        _mode_tick(writable(self._state_port.Eval(context)),
                   writable(self._tau_port.Eval(context)), self._limits, self._quat0,
                   self._period, t, bool(estop), request, self._cfg_array, mode, timers)
