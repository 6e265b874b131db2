"""Tests of drake_qmpc.core.gait_switch: a gait switch waits for the cycle and keeps every
foot's stance and swing whole."""

import numpy as np
import pytest

from drake_qmpc.core.gait import GAIT_NAMES, GaitConfig, gait_index
from drake_qmpc.core.gait_switch import (
    SWITCH_STATE,
    initial_switch_state,
    make_transition,
    switch_gait,
    switch_index,
)

FL, FR, RL, RR = range(4)


def test_a_switch_waits_for_the_cycle_and_no_foot_leaves_mid_swing():
    configs = [GaitConfig(name=n, start_time=0.0) for n in GAIT_NAMES]
    trot, pace = gait_index("trot"), gait_index("pace")
    s = initial_switch_state(trot, 0.0, 0.25)
    # Requested at 1.3 s: the trot's clock started at 0.25 s, so its next cycle start at
    # or after 1.3 + 0.25 s is 1.75 s.
    s2 = switch_gait(s, 1.3, pace, configs, 0.25)
    assert s2[SWITCH_STATE.index("new")] == pace
    assert s2[SWITCH_STATE.index("new_clock")] == pytest.approx(1.75)
    before, after = make_transition(s, configs), make_transition(s2, configs)
    t = np.arange(0.0, 1.75, 0.002)
    np.testing.assert_array_equal(before.in_stance(t), after.in_stance(t))  # unchanged
    t = np.arange(1.75, 3.5, 0.002)
    st = after.in_stance(t)
    # The trot's swing legs at 1.75 s (FR, RL lift off then) finish a trot swing (0.25 s).
    assert not st[(t >= 1.75) & (t < 1.999), FR].any()
    # Every stance lasts at least half a pace stance (no touchdown-lift-off flicker).
    for leg in range(4):
        edges = np.flatnonzero(np.diff(st[:, leg].astype(int)))
        runs = np.diff(edges) * 0.002
        down = [r for r, e in zip(runs, edges[:-1]) if st[e + 1, leg]]
        assert min(down) >= 0.5 * 0.15 - 1e-6
    # After the handover the lateral pairs move together: a pace.
    late = t > 3.0
    np.testing.assert_array_equal(st[late, FL], st[late, RL])
    np.testing.assert_array_equal(st[late, FR], st[late, RR])
    np.testing.assert_array_equal(st[late, FL], ~st[late, FR])
    # A second request during the handover waits.
    assert np.array_equal(switch_gait(s2, 1.8, trot, configs, 0.25), s2)


def test_the_switch_state_layout_names_its_entries():
    trot, pace = gait_index("trot"), gait_index("pace")
    s = initial_switch_state(trot, 0.5, 0.25)
    S = SWITCH_STATE
    assert S.size == s.size == 16
    assert s[S.index("old")] == s[S.index("new")] == trot == switch_index(s)
    np.testing.assert_array_equal(s[S.new_hold], 0.75)
    assert np.all(s[S.handover] < 0.0)  # no switch yet: every leg handed over long ago
    configs = [GaitConfig(name=n, start_time=0.0) for n in GAIT_NAMES]
    s2 = switch_gait(s, 1.3, pace, configs, 0.25)
    assert s2[S.index("old")] == trot and switch_index(s2) == pace
    assert s2[S.index("old_clock")] == s[S.index("new_clock")]
