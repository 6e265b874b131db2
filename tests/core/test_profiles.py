"""Tests of the time profiles against their closed forms and numerical integrals."""

from __future__ import annotations

import numpy as np
import pytest

from drake_qmpc.core.profiles import (
    envelope,
    quintic_smoothstep,
    smootherstep,
    trapezoid,
    trapezoid_duration,
)


def test_quintic_smoothstep():
    x = np.linspace(0.0, 1.0, 101)
    S, dS = quintic_smoothstep(x)
    np.testing.assert_allclose(S, 10 * x**3 - 15 * x**4 + 6 * x**5, atol=1e-15)
    np.testing.assert_allclose(dS, 30 * x**2 - 60 * x**3 + 30 * x**4, atol=1e-13)
    assert S[0] == 0.0 and S[-1] == 1.0 and dS[0] == 0.0 and dS[-1] == 0.0
    assert S[50] == pytest.approx(0.5)
    # On a float it stays on floats, with the array's numbers.
    for xi, si, dsi in zip(x.tolist(), S, dS):
        f, df = quintic_smoothstep(xi)
        assert type(f) is float and f == si and df == dsi


def test_smootherstep_clips_and_integrates():
    x = np.linspace(-0.5, 1.5, 2001)
    s, ds, integral = smootherstep(x)
    inside = (x >= 0.0) & (x <= 1.0)
    assert np.all(s[x < 0.0] == 0.0) and np.all(s[x > 1.0] == 1.0)
    assert np.all(ds[~inside] == 0.0)
    # The integral of S from 0 to x, against the trapezoidal rule on [0, 1].
    xi, si = x[inside], s[inside]
    numeric = np.concatenate([[0.0], np.cumsum(0.5 * (si[1:] + si[:-1]) * np.diff(xi))])
    np.testing.assert_allclose(integral[inside], numeric, atol=1e-6)
    assert integral[-1] == pytest.approx(0.5)  # held at x = 1 (the clipped S's area)


def test_envelope_is_a_window_with_its_derivative():
    tau = np.linspace(-1.0, 9.0, 10001)
    e, e_dot = envelope(tau, 7.5, 1.25)
    assert np.all(e[(tau <= 0.0) | (tau >= 7.5)] == 0.0)
    assert np.all(e[(tau >= 1.25) & (tau <= 6.25)] == 1.0)
    assert 0.0 <= e.min() and e.max() <= 1.0
    np.testing.assert_allclose(np.gradient(e, tau), e_dot, atol=2e-3)


@pytest.mark.parametrize("distance, v_max, a_max", [(2.0, 0.5, 0.5), (0.2, 0.5, 0.5)])
def test_trapezoid_rest_to_rest(distance, v_max, a_max):
    total = trapezoid_duration(distance, v_max, a_max)
    tau = np.linspace(-0.5, total + 0.5, 20001)
    s, s_dot = trapezoid(tau, distance, v_max, a_max)
    assert s[0] == 0.0 and s[-1] == pytest.approx(distance, abs=1e-12)
    assert s_dot[0] == 0.0 and s_dot[-1] == pytest.approx(0.0, abs=1e-12)
    peak = min(v_max, np.sqrt(distance * a_max))  # triangular when v_max is out of reach
    assert s_dot.max() == pytest.approx(peak, abs=1e-3)
    np.testing.assert_allclose(np.gradient(s, tau), s_dot, atol=2e-3)
    if distance >= v_max**2 / a_max:
        assert total == pytest.approx(distance / v_max + v_max / a_max)
    else:
        assert total == pytest.approx(2.0 * np.sqrt(distance / a_max))
