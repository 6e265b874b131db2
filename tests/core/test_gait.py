"""Tests of drake_qmpc.core.gait: contact schedule and phase bookkeeping."""

import numpy as np
import pytest

from drake_qmpc.core.gait import Gait, GaitConfig

FL, FR, RL, RR = range(4)
PAPER_K, PAPER_DT = 10, 0.05  # the paper's horizon: 10 steps of 0.05 s = one 0.5 s cycle


def test_trot_schedule_from_cycle_start_is_the_closed_form():
    schedule = Gait(GaitConfig(name="trot")).contact_schedule(0.0, PAPER_DT, PAPER_K)
    first_half = np.arange(PAPER_K) < 5
    expected = np.stack([first_half, ~first_half, ~first_half, first_half])
    assert schedule.dtype == bool
    np.testing.assert_array_equal(schedule, expected)


# Start times on and off the step grid, including sums that carry float round-off.
@pytest.mark.parametrize("t", [0.0, 0.05 * 3, 0.1 + 0.2, 0.013, 0.2499999, 7.77, 123.45])
def test_trot_schedule_diagonal_pairs_alternate(t):
    schedule = Gait(GaitConfig(name="trot")).contact_schedule(t, PAPER_DT, PAPER_K)
    assert schedule.shape == (4, PAPER_K)
    np.testing.assert_array_equal(schedule[FL], schedule[RR])
    np.testing.assert_array_equal(schedule[FR], schedule[RL])
    np.testing.assert_array_equal(schedule[FL], ~schedule[FR])
    np.testing.assert_array_equal(schedule.sum(axis=0), 2)  # two feet down at every step
    np.testing.assert_array_equal(schedule.sum(axis=1), 5)  # each leg down 5 of 10 steps


@pytest.mark.parametrize(
    "name, pairs",
    [("pace", [(FL, RL), (FR, RR)]), ("bound", [(FL, FR), (RL, RR)])],
)
def test_pace_and_bound_pair_the_right_legs(name, pairs):
    schedule = Gait(GaitConfig(name=name)).contact_schedule(0.02, PAPER_DT, PAPER_K)
    (a, b), (c, d) = pairs
    np.testing.assert_array_equal(schedule[a], schedule[b])
    np.testing.assert_array_equal(schedule[c], schedule[d])
    np.testing.assert_array_equal(schedule[a], ~schedule[c])


def test_stand_is_always_in_stance():
    gait = Gait(GaitConfig(name="stand"))
    assert gait.is_static
    assert gait.contact_schedule(3.21, PAPER_DT, PAPER_K).all()
    state = gait.evaluate(np.linspace(0.0, 2.0, 17))
    assert state.in_stance.all()
    assert np.isinf(state.time_to_touchdown).all() and np.isinf(state.time_to_liftoff).all()
    assert gait.stance_duration == np.inf and gait.swing_duration == 0.0


def test_all_stance_before_start_time_then_trot():
    gait = Gait(GaitConfig(name="trot", start_time=1.0))
    assert gait.in_stance(np.linspace(-1.0, 0.999, 50)).all()
    # A horizon that straddles the start: standing steps, then the trot.
    schedule = gait.contact_schedule(0.9, PAPER_DT, PAPER_K)
    assert schedule[:, :2].all()
    np.testing.assert_array_equal(schedule[:, 2], [True, False, False, True])
    np.testing.assert_array_equal(schedule[:, 2:], Gait().contact_schedule(0.0, PAPER_DT, 8))
    # Right after the start FR and RL are up; they lift at the start itself.
    np.testing.assert_allclose(gait.time_to_liftoff(0.9)[[FR, RL]], 0.1)


def test_time_to_touchdown_decreases_at_rate_one_during_swing():
    gait = Gait(GaitConfig(name="trot", period=0.5, duty_factor=0.5))
    h = 1e-3
    checked = 0
    for t in np.linspace(0.0, 1.0, 37):
        now, later = gait.evaluate(t), gait.evaluate(t + h)
        swinging = ~now.in_stance & ~later.in_stance
        np.testing.assert_allclose(
            later.time_to_touchdown[swinging], now.time_to_touchdown[swinging] - h, atol=1e-12
        )
        for leg in np.nonzero(~now.in_stance)[0]:
            ttd = now.time_to_touchdown[leg]
            assert 0.0 < ttd <= gait.swing_duration + 1e-12
            assert not gait.in_stance(t + ttd - 1e-6)[leg]
            assert gait.in_stance(t + ttd)[leg]
            assert gait.in_stance(t + ttd + 1e-6)[leg]
            checked += 1
    assert checked > 30


def test_time_to_liftoff_decreases_at_rate_one_during_stance():
    gait = Gait(GaitConfig(name="trot", period=0.6, duty_factor=0.6))
    h = 1e-3
    for t in np.linspace(0.0, 1.2, 29):
        now, later = gait.evaluate(t), gait.evaluate(t + h)
        down = now.in_stance & later.in_stance
        np.testing.assert_allclose(
            later.time_to_liftoff[down], now.time_to_liftoff[down] - h, atol=1e-12
        )
        for leg in np.nonzero(now.in_stance)[0]:
            ttl = now.time_to_liftoff[leg]
            assert gait.in_stance(t + ttl - 1e-6)[leg]
            assert not gait.in_stance(t + ttl + 1e-6)[leg]


def test_event_times_are_consistent_with_durations():
    gait = Gait(GaitConfig(name="trot", period=0.5, duty_factor=0.7))
    assert gait.stance_duration == pytest.approx(0.35)
    assert gait.swing_duration == pytest.approx(0.15)
    state = gait.evaluate(np.linspace(0.0, 1.0, 41))
    stance, ttd, ttl = state.in_stance, state.time_to_touchdown, state.time_to_liftoff
    np.testing.assert_allclose(ttd[stance], ttl[stance] + gait.swing_duration)
    np.testing.assert_allclose(ttl[~stance], ttd[~stance] + gait.stance_duration)


def test_stance_and_swing_phase_progress_linearly():
    gait = Gait(GaitConfig(name="trot", period=0.5, duty_factor=0.5))
    # FL touches down at t = 0 and lifts off at t = 0.25; FR does the opposite.
    for x in [0.0, 0.2, 0.5, 0.9]:
        state = gait.evaluate(x * 0.25)
        assert state.stance_phase[FL] == pytest.approx(x)
        assert state.swing_phase[FR] == pytest.approx(x)
        assert state.swing_phase[FL] == 0.0 and state.stance_phase[FR] == 0.0
    np.testing.assert_allclose(gait.leg_phase(0.1), [0.2, 0.7, 0.7, 0.2])


def test_no_foot_starts_in_mid_swing():
    # With duty 0.4, FR and RL would be in mid-swing at the start: they must wait.
    cfg = GaitConfig(name="trot", duty_factor=0.4, start_time=0.3)
    gait = Gait(cfg)
    for t in np.linspace(0.3, 1.5, 97):
        state = gait.evaluate(t)
        swinging = ~state.in_stance
        liftoff_time = t - state.swing_phase[swinging] * gait.swing_duration
        assert np.all(liftoff_time >= cfg.start_time - 1e-9)
    # FR's first swing is the one after its first full stance: it lifts at phase 0.4 of
    # the next cycle, 0.25 + 0.2 s after the start.
    np.testing.assert_allclose(gait.time_to_liftoff(0.3)[FR], 0.45)


def test_vectorized_evaluation_matches_scalar_calls():
    gait = Gait(GaitConfig(name="trot", duty_factor=0.6, start_time=0.1))
    times = np.linspace(0.0, 1.3, 23)
    batch = gait.evaluate(times)
    for i, t in enumerate(times):
        one = gait.evaluate(float(t))
        for field in ("phase", "stance_phase", "swing_phase", "time_to_touchdown"):
            np.testing.assert_allclose(getattr(batch, field)[i], getattr(one, field))
        np.testing.assert_array_equal(batch.in_stance[i], one.in_stance)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"name": "canter"}, "name"),
        ({"period": 0.0}, "period"),
        ({"duty_factor": 0.0}, "duty_factor"),
        ({"duty_factor": 1.5}, "duty_factor"),
        ({"phase_offsets": [0.0, 0.5, 0.5]}, "phase_offsets"),
        ({"phase_offsets": [0.0, 0.5, 1.0, 0.0]}, "phase_offsets"),
        ({"swing_height": -0.01}, "swing_height"),
    ],
)
def test_config_validation_names_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        GaitConfig(**kwargs).validate()
    with pytest.raises(ValueError, match=field):
        Gait(GaitConfig(**kwargs))


def test_contact_schedule_rejects_bad_arguments():
    gait = Gait()
    with pytest.raises(ValueError, match="dt"):
        gait.contact_schedule(0.0, 0.0, 10)
    with pytest.raises(ValueError, match="horizon"):
        gait.contact_schedule(0.0, 0.05, 0)


def test_custom_offsets_override_the_named_gait():
    cfg = GaitConfig(name="trot", phase_offsets=[0.0, 0.25, 0.5, 0.75], duty_factor=0.75)
    np.testing.assert_allclose(cfg.offsets(), [0.0, 0.25, 0.5, 0.75])
    schedule = Gait(cfg).contact_schedule(0.0, PAPER_DT, PAPER_K)
    np.testing.assert_array_equal(schedule.sum(axis=0), 3)  # a walk: three feet down


def test_event_times_with_float_round_off_count_as_reached():
    gait = Gait(GaitConfig(name="trot"))
    assert 0.7 - 0.2 < 0.5 and 0.35 - 0.1 < 0.25  # just before the events in floating point
    # FL and RR touch down at 0.5 s, and lift off at 0.25 s.
    np.testing.assert_array_equal(gait.in_stance(0.7 - 0.2), [True, False, False, True])
    np.testing.assert_array_equal(gait.in_stance(0.35 - 0.1), [False, True, True, False])
    assert gait.swing_phase(0.35 - 0.1)[FL] == pytest.approx(0.0, abs=1e-9)


def test_gait_read_on_a_grid_equals_direct_evaluation():
    from drake_qmpc.core.gait import Gait, GaitConfig

    for name in ("trot", "stand"):
        cfg = GaitConfig(name=name, start_time=0.3)
        plain, gridded = Gait(cfg), Gait(cfg)
        gridded.sample_on_grid(0.002, window=100)
        fields = ("phase", "in_stance", "stance_phase", "swing_phase", "time_to_touchdown",
                  "time_to_liftoff")
        for k in range(0, 1500, 7):
            t = 0.002 * k
            for times in (t, 0.01 * (k // 5) + 0.05 * np.arange(10), t + 0.0007,
                          np.array([t, t + 0.004, t + 0.02])):
                a, b = plain.evaluate(times), gridded.evaluate(times)
                for f in fields:
                    np.testing.assert_allclose(getattr(b, f), getattr(a, f), rtol=1e-12,
                                               atol=1e-12, err_msg=f"{name} {f} at {times}")
                assert b.in_stance.dtype == bool
        np.testing.assert_array_equal(gridded.contact_schedule(1.3, 0.05, 10),
                                      plain.contact_schedule(1.3, 0.05, 10))
        assert gridded._grid.windows_evaluated > 1  # the window moved with the reads


# -- the gait table -------------------------------------------------------------------

from drake_qmpc.core.gait import GAIT_NAMES, GAIT_TABLE, gait_index  # noqa: E402


def test_gait_table_names_and_duty_factors():
    assert GAIT_NAMES[:3] == ("stand", "walk", "trot")
    assert set(GAIT_NAMES) >= {"stand", "walk", "trot", "flying_trot", "pace", "bound",
                               "pronk", "gallop"}
    assert GAIT_TABLE["walk"].duty_factor == 0.75
    assert GAIT_TABLE["flying_trot"].duty_factor < 0.5  # flight phases
    assert gait_index("pace") == GAIT_NAMES.index("pace")
    with pytest.raises(ValueError, match="unknown gait 'canter'"):
        gait_index("canter")


@pytest.mark.parametrize("name", [n for n in GAIT_NAMES if n != "stand"])
def test_every_gait_spends_its_duty_factor_in_stance(name):
    gait = Gait(GaitConfig(name=name))
    spec = GAIT_TABLE[name]
    t = np.arange(0.0, 4 * spec.period, spec.period / 400) + spec.period  # whole cycles
    frac = gait.in_stance(t).mean(axis=0)
    np.testing.assert_allclose(frac, spec.duty_factor, atol=0.01)
    # Each leg touches down when the clock reads -offset (phase 0).
    state = gait.evaluate(t)
    for leg in range(4):
        downs = t[1:][state.in_stance[1:, leg] & ~state.in_stance[:-1, leg]]
        clock = ((downs / spec.period + spec.phase_offsets[leg]) % 1.0 + 0.01) % 1.0
        np.testing.assert_allclose(clock, 0.01, atol=0.01)


def test_walk_keeps_three_feet_down_and_pronk_moves_all_feet_together():
    t = np.linspace(1.0, 3.0, 801)
    walk = Gait(GaitConfig(name="walk")).in_stance(t).sum(axis=1)
    np.testing.assert_array_equal(walk, 3)  # duty 0.75, one swing at a time
    pronk = Gait(GaitConfig(name="pronk")).in_stance(t)
    assert np.all(pronk == pronk[:, :1])
