"""The plots' numbers: push windows, stance agreement, the solve-time cut; every plot written."""

import numpy as np
import pytest

from drake_qmpc.run.plots import (
    CONTACT_THRESHOLD_N,
    PLOT_FILES,
    ForceBounds,
    push_windows_of,
    solve_time_axis_limit,
    stance_agreement,
    write_plots,
)
from tests.run.conftest import make_synthetic_logs


def _with_contacts(logs: dict) -> dict:
    """Add measured foot forces (every 0.01 s over [0, 1] s): FL lifts off in [0.5, 0.7)
    while its plan keeps it in stance; the others agree with their plan (all stance)."""
    t = np.round(np.arange(0.0, 1.0 + 1e-9, 0.01), 6)
    f = np.zeros((t.size, 12))
    f[:, 2::3] = 30.0
    f[(t >= 0.5) & (t < 0.7), 2] = 0.2 * CONTACT_THRESHOLD_N
    logs["foot_forces"] = {"t": t, "x": f}
    # A plan that covers [0.01, 1] s: all four feet in stance, solved every 0.01 s.
    info = np.zeros((t.size, 10))
    info[:, 0] = 0.5e-3
    info[:, 4] = np.arange(t.size)  # n_solves: 0 before the first solve at t = 0
    info[:, 6:10] = 1.0
    logs["solve_info"] = {"t": t, "x": info}
    logs["contact_forces"] = {"t": t, "x": f.copy()}
    wrench = np.zeros((t.size, 6))
    wrench[(t >= 0.30 - 1e-9) & (t < 0.40 - 1e-9), 4] = 50.0  # f_y push, 0.1 s
    logs["push_wrench"] = {"t": t, "x": wrench}
    return logs


def test_push_windows_from_the_wrench_log():
    logs = _with_contacts(make_synthetic_logs())
    (window,) = push_windows_of(logs)
    # Samples 0.30 ... 0.39 are on; each holds half a sample either side.
    assert window == pytest.approx((0.295, 0.395))
    assert push_windows_of(make_synthetic_logs()) == []


def test_stance_agreement_counts_the_lift_off_against_the_plan():
    logs = _with_contacts(make_synthetic_logs())
    share = stance_agreement(logs)
    # Plan from t = 0.01 (first solve): 100 samples; FL disagrees on 0.50 ... 0.69 (20).
    np.testing.assert_allclose(share, [0.8, 1.0, 1.0, 1.0])
    assert stance_agreement(make_synthetic_logs()) is None  # no measured forces logged


def test_solve_time_cut_ignores_one_outlier():
    rng = np.random.default_rng(0)
    ms = 0.5 + 0.05 * rng.random(1000)
    ms[10] = 80.0  # one slow first solve
    top = solve_time_axis_limit([ms])
    assert 0.55 < top < 1.0
    assert np.count_nonzero(ms > top) == 1
    assert solve_time_axis_limit([]) == 1.0


def test_write_plots_writes_every_plot(tmp_path):
    controllers = ("proposed", "convex")
    runs = {c: _with_contacts(make_synthetic_logs()) for c in controllers}
    paths = write_plots(runs, tmp_path, scenario="synthetic",
                        fall_times={controllers[-1]: 0.8},
                        bounds={c: ForceBounds(1.0, 160.0, 0.5) for c in controllers})
    names = {p.name for p in paths}
    for key in ("gait", "velocity", "tracking_error", "contact_forces", "solve_times"):
        assert PLOT_FILES[key] in names
        assert (tmp_path / PLOT_FILES[key]).read_bytes()[:4] == b"\x89PNG"
