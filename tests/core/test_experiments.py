"""Tests of the paper's experiments as body references, against closed forms and independent
derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from drake_qmpc.core import so3
from drake_qmpc.core.body_reference import BodyReference
from drake_qmpc.core.experiments import (
    REFERENCE_BUILDERS,
    StandAttitudeParams,
    TrotStraightParams,
    make_reference,
    stand,
    stand_attitude,
    trot_circle_attitude,
    trot_straight,
)

H0 = 0.30


@pytest.fixture(scope="module")
def refs() -> dict[str, BodyReference]:
    return {name: make_reference(name) for name in REFERENCE_BUILDERS}


def _grid_samples(ref: BodyReference):
    return ref.eval_many(ref.times)


# ------------------------------------------------------------------------ stand and trot


def test_constant_reference():
    ref = stand(duration=2.0, base_height=0.28)
    assert ref.duration == pytest.approx(2.0)
    s = _grid_samples(ref)
    np.testing.assert_array_equal(s.p_WC, np.tile([0.0, 0.0, 0.28], (ref.times.size, 1)))
    for field in (s.v_WC, s.rpy, s.rpy_dot, s.w_WB_W):
        assert np.all(field == 0.0)
    np.testing.assert_array_equal(s.R_WB[-1], np.eye(3))


@pytest.fixture(scope="module")
def straight(refs):
    return _grid_samples(refs["trot_straight"])


def test_trot_straight_positions_and_yaw(refs, straight):
    ref, s = refs["trot_straight"], straight
    x, y, yaw = s.p_WC[:, 0], s.p_WC[:, 1], s.rpy[:, 2]
    assert x.max() == pytest.approx(2.0, abs=1e-3)
    assert x[-1] == pytest.approx(0.0, abs=1e-3)
    assert np.abs(y).max() < 1e-9 and np.all(s.p_WC[:, 2] == H0)
    assert np.all(s.rpy[:, :2] == 0.0)
    # Standing during the 1 s settle, x reached at the end of the first 5 s leg.
    assert np.all(s.p_WC[s.t <= 1.0, 0] == 0.0)
    assert ref.eval(6.0).p_WC[0] == pytest.approx(2.0, abs=1e-9)
    # Yaw: 0 -> -pi (first turn, clockwise) -> 0 (second turn), continuous.
    assert yaw.min() == pytest.approx(-np.pi, abs=1e-12)
    i_min = np.argmax(yaw <= -np.pi + 1e-12)
    assert np.all(np.diff(yaw[:i_min]) <= 1e-15)  # first turn only decreases
    assert np.all(np.diff(yaw[i_min:]) >= -1e-15)  # then it only increases
    assert yaw[-1] == pytest.approx(0.0, abs=1e-12)
    # Back leg walks forward in the body frame: body-frame velocity is +x, never sideways.
    v_B = np.einsum("kji,kj->ki", s.R_WB, s.v_WC)
    assert v_B[:, 0].min() > -1e-12 and np.abs(v_B[:, 1]).max() < 1e-9
    assert np.min(s.v_WC[:, 0]) == pytest.approx(-0.5, abs=1e-9)


def test_trot_straight_peaks(straight):
    s = straight
    dt = np.diff(s.t)
    assert np.linalg.norm(s.v_WC, axis=1).max() == pytest.approx(0.5, abs=1e-6)
    assert np.abs(s.rpy_dot[:, 2]).max() == pytest.approx(0.6, abs=1e-6)
    accel = np.linalg.norm(np.diff(s.v_WC, axis=0), axis=1) / dt
    assert accel.max() == pytest.approx(0.5, abs=1e-6)
    yaw_accel = np.abs(np.diff(s.rpy_dot[:, 2])) / dt
    assert yaw_accel.max() == pytest.approx(0.6, abs=1e-6)


def test_trot_straight_timeline_and_triangular_profile():
    # Settle, two 5 s walks (d / v + v / a), two turns of pi / 0.6 + 1 s, hold.
    expected = 1.0 + 2.0 * (2.0 / 0.5 + 0.5 / 0.5) + 2.0 * (np.pi / 0.6 + 0.6 / 0.6) + 1.0
    assert trot_straight().duration == pytest.approx(expected, abs=1e-12)
    # A short leg never reaches the cruise speed: a triangle with peak sqrt(d a).
    ref = trot_straight(TrotStraightParams(distance=0.2), pause_time=0.5)
    s = _grid_samples(ref)
    assert s.v_WC[:, 0].max() == pytest.approx(np.sqrt(0.2 * 0.5), abs=1e-3)
    assert s.p_WC[:, 0].max() == pytest.approx(0.2, abs=1e-9)
    assert s.p_WC[-1, 0] == pytest.approx(0.0, abs=1e-9)


# --------------------------------------------------------------- derivative consistency


@pytest.mark.parametrize("name", ["trot_straight", "stand_attitude", "trot_circle_attitude"])
def test_velocity_and_rates_are_derivatives(refs, name):
    ref = refs[name]
    h = 0.005
    t = np.random.default_rng(1).uniform(h, ref.duration - h, 400)
    s, sp, sm = ref.eval_many(t), ref.eval_many(t + h), ref.eval_many(t - h)
    np.testing.assert_allclose((sp.p_WC - sm.p_WC) / (2 * h), s.v_WC, atol=2e-3)
    np.testing.assert_allclose((sp.rpy - sm.rpy) / (2 * h), s.rpy_dot, atol=2e-3)


@pytest.mark.parametrize("name", ["trot_straight", "stand_attitude", "trot_circle_attitude"])
def test_angular_velocity_matches_rotation_finite_differences(refs, name):
    ref = refs[name]
    h = 0.002
    t = np.random.default_rng(2).uniform(h, ref.duration - h, 300)
    s, sp, sm = ref.eval_many(t), ref.eval_many(t + h), ref.eval_many(t - h)
    w_fd = np.array(
        [so3.log_so3(Rp @ Rm.T) / (2 * h) for Rp, Rm in zip(sp.R_WB, sm.R_WB, strict=True)]
    )
    np.testing.assert_allclose(w_fd, s.w_WB_W, atol=2e-3)
    # Where roll and pitch are nonzero the world-frame w differs from the rpy rates.
    if name != "trot_straight":
        assert np.abs(s.w_WB_W - s.rpy_dot).max() > 0.1


# ----------------------------------------------------------------------- stand_attitude


@pytest.fixture(scope="module")
def attitude(refs):
    return _grid_samples(refs["stand_attitude"])


def test_stand_attitude_amplitudes_and_order(attitude):
    s = attitude
    eps = 1e-9
    limits = np.array([np.pi / 7, np.pi / 7, np.pi / 6])
    peaks = np.abs(s.rpy).max(axis=0)
    assert np.all(peaks <= limits + eps)
    np.testing.assert_allclose(peaks, limits, atol=1e-5)  # reached on the 1 ms grid
    np.testing.assert_array_equal(s.p_WC, np.tile([0.0, 0.0, H0], (s.t.size, 1)))
    # 1 s settle, then four 7.5 s oscillations with 0.5 s gaps: roll, pitch, yaw, mixed.
    starts = 1.0 + 8.0 * np.arange(4)
    for j, t0 in enumerate(starts[:3]):
        inside = (s.t > t0) & (s.t < t0 + 7.5)
        active = np.abs(s.rpy[inside]) > 1e-12
        assert active[:, j].any() and not np.delete(active, j, axis=1).any()
        # Full amplitude in the middle two periods, attained as a sine of period 2.5 s.
        mid = (s.t >= t0 + 1.25) & (s.t <= t0 + 6.25)
        expected = limits[j] * np.sin(2 * np.pi * (s.t[mid] - t0) / 2.5)
        np.testing.assert_allclose(s.rpy[mid, j], expected, atol=1e-12)
    mixed = (s.t >= starts[3] + 1.25) & (s.t <= starts[3] + 6.25)
    tau = s.t[mixed] - starts[3]
    phases = np.array([0.0, 2 * np.pi / 3, 4 * np.pi / 3])
    expected = limits * np.sin(2 * np.pi * tau[:, None] / 2.5 + phases)
    np.testing.assert_allclose(s.rpy[mixed], expected, atol=1e-12)
    # Standing still before, between and after.
    quiet = (
        (s.t <= 1.0)
        | (s.t >= 32.5)
        | np.any([(s.t >= a + 7.5) & (s.t <= a + 8.0) for a in starts[:3]], axis=0)
    )
    assert np.all(np.abs(s.rpy[quiet]) < 1e-12)


def test_stand_attitude_is_c2(attitude):
    """Angles and rates are C1 (the angles C2): grid differences shrink like dt and dt^2."""
    s = attitude
    dt = s.t[1] - s.t[0]
    d_rate = np.diff(s.rpy_dot, axis=0) / dt  # ~ angular acceleration, bounded
    # |angle''| <= A (|e''| + 2 |e'| w + w^2) <= 0.53 (3.7 + 7.6 + 6.4) = 9.3 rad/s^2 with
    # the quintic window (|e'| <= 1.875 / r, |e''| <= 5.77 / r^2, r = 1.25 s); a rate jump of
    # 0.01 rad/s would show here as 10 rad/s^2.
    assert np.abs(d_rate).max() < 9.5
    # Second differences of the rates: a jump J in acceleration would give J / dt here.
    dd_rate = np.diff(s.rpy_dot, n=2, axis=0) / dt**2
    assert np.abs(dd_rate).max() < 30.0  # ~ jerk, a few tens of rad/s^3 at most
    assert np.abs(np.diff(s.rpy, axis=0)).max() <= np.abs(s.rpy_dot).max() * dt * 1.001


def test_stand_attitude_ramp_shapes_the_start():
    ref = stand_attitude(StandAttitudeParams(ramp_time=2.5), settle_time=0.0, gap_time=0.0)
    s = ref.eval_many(np.array([0.0, 0.05, 2.5]))
    # Quintic ramp: angle ~ A 10 (tau/r)^3 * w tau near the start, so tiny at 50 ms.
    assert abs(s.rpy[1, 0]) < 1e-5 and np.all(s.rpy_dot[0] == 0.0)
    assert ref.duration == pytest.approx(4 * (5.0 + 5.0) + 1.0)


# ----------------------------------------------------------------- trot_circle_attitude


@pytest.fixture(scope="module")
def circle(refs):
    return _grid_samples(refs["trot_circle_attitude"])


def test_circle_geometry_and_heading(circle):
    s = circle
    radius = np.linalg.norm(s.p_WC[:, :2] - [0.0, 1.0], axis=1)
    after_ramp = s.t >= 3.0
    assert np.abs(radius[after_ramp] - 1.0).max() < 1e-2
    assert np.abs(radius - 1.0).max() < 1e-9  # on the circle during the ramps as well
    np.testing.assert_allclose(s.p_WC[0], [0.0, 0.0, H0], atol=1e-15)
    np.testing.assert_allclose(s.p_WC[-1], [0.0, 0.0, H0], atol=1e-9)
    yaw = s.rpy[:, 2]
    assert np.all(np.diff(yaw) >= 0.0)  # counterclockwise
    assert yaw[-1] == pytest.approx(2 * np.pi, abs=1e-9)  # one lap, unwrapped
    moving = np.linalg.norm(s.v_WC, axis=1) > 0.05
    heading = np.arctan2(s.v_WC[moving, 1], s.v_WC[moving, 0])
    assert np.abs(so3.wrap_angle(heading - yaw[moving])).max() < 1e-9
    assert np.linalg.norm(s.v_WC, axis=1).max() == pytest.approx(0.4, abs=1e-9)
    # The left turn: y goes up first, to 2 at half a lap.
    assert s.p_WC[:, 1].max() == pytest.approx(2.0, abs=1e-6)


def test_circle_attitude_oscillation(circle):
    s = circle
    A = np.pi / 10
    assert np.abs(s.rpy[:, :2]).max() <= A + 1e-12
    full = (s.t >= 3.0) & (s.t <= 16.7)  # 1 s settle + 2 s ramp .. ramp out before 18.7 s
    tau = s.t[full] - 1.0
    np.testing.assert_allclose(s.rpy[full, 0], A * np.sin(np.pi * tau), atol=1e-12)
    np.testing.assert_allclose(s.rpy[full, 1], A * np.cos(np.pi * tau), atol=1e-12)
    assert np.all(s.rpy[s.t <= 1.0, :2] == 0.0)
    assert np.abs(s.rpy[-1, :2]).max() < 1e-12


def test_circle_laps_parameter():
    ref = trot_circle_attitude(laps=2.0, speed=0.5)
    s = _grid_samples(ref)
    assert s.rpy[-1, 2] == pytest.approx(4 * np.pi, abs=1e-9)
    assert ref.duration == pytest.approx(1.0 + 4 * np.pi / 0.5 + 2.0 + 1.0, abs=1e-12)


def test_continuity_of_positions_and_velocities(refs):
    for name in ("trot_straight", "trot_circle_attitude"):
        s = _grid_samples(refs[name])
        dt = s.t[1] - s.t[0]
        # Steps bounded by speed * dt and acceleration * dt: no jumps.
        assert np.abs(np.diff(s.p_WC, axis=0)).max() <= 0.5 * dt * 1.001
        assert np.abs(np.diff(s.v_WC, axis=0)).max() <= 0.5 * dt * 1.001
        assert np.abs(np.diff(s.rpy[:, 2])).max() <= 0.6 * dt * 1.001


# --------------------------------------------------------------------- make_reference


def test_make_reference_names_and_errors():
    assert set(REFERENCE_BUILDERS) == {
        "stand",
        "trot_straight",
        "stand_attitude",
        "trot_circle_attitude",
    }
    ref = make_reference("trot_straight", cruise_speed=0.4)
    assert ref.name == "trot_straight"
    assert np.abs(ref.eval_many(ref.times).v_WC).max() == pytest.approx(0.4, abs=1e-9)
    with pytest.raises(ValueError, match="unknown reference name 'gallop'.*trot_straight"):
        make_reference("gallop")
    with pytest.raises(ValueError, match="cruise_sped"):
        make_reference("trot_straight", cruise_sped=0.4)
    with pytest.raises(ValueError, match="cruise_speed must be > 0"):
        make_reference("trot_straight", cruise_speed=-0.4)
    with pytest.raises(ValueError, match="StandParams"):
        stand(TrotStraightParams())
    with pytest.raises(ValueError, match="too short"):
        trot_circle_attitude(laps=0.01)


def test_make_reference_from_parameters():
    ref = make_reference(TrotStraightParams(cruise_speed=0.4))
    assert ref.name == "trot_straight"
    assert np.abs(ref.eval_many(ref.times).v_WC).max() == pytest.approx(0.4, abs=1e-9)
    assert make_reference(StandAttitudeParams(), settle_time=2.0).duration == pytest.approx(
        make_reference("stand_attitude").duration + 1.0)
    with pytest.raises(ValueError, match="cruise_speed must be > 0"):
        make_reference(TrotStraightParams(cruise_speed=0.0))
    with pytest.raises(ValueError, match="must be one of.*got object"):
        make_reference(object())  # type: ignore[arg-type]


def test_references_are_deterministic():
    a, b = make_reference("stand_attitude"), make_reference("stand_attitude")
    np.testing.assert_array_equal(a.eval_many(a.times).rpy, b.eval_many(b.times).rpy)

