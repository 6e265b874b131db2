"""drake_qmpc.run.metrics: tracking errors and solve statistics from logs, metrics.json."""

import json
from types import SimpleNamespace

import numpy as np
import pytest

from drake_qmpc.run.metrics import (
    format_summary,
    run_metrics,
    solve_stats_from_logs,
    tracking_from_logs,
)
from drake_qmpc.scenario import load_scenario
from tests.run.conftest import T


def test_tracking_is_the_true_state_with_its_source_and_units(synthetic_logs):
    tr = tracking_from_logs(synthetic_logs)
    assert tr["source"] == "plant_state" and "true" in tr["state"]
    assert tr["reference"] == "body_reference"
    assert tr["units"] == {"x": "m", "y": "m", "z": "m", "roll": "rad", "pitch": "rad",
                           "yaw": "rad"}
    e = tr["errors"]
    assert list(e) == ["x", "y", "z", "roll", "pitch", "yaw"]
    # x: the true state's +0.02, not the estimate's +0.05.
    assert e["x"]["max"] == pytest.approx(0.02) and e["x"]["mean"] == pytest.approx(0.02)
    assert e["y"]["max"] == pytest.approx(0.1) and e["y"]["mean"] == pytest.approx(0.05)
    assert e["z"]["max"] == pytest.approx(0.0, abs=1e-12)
    assert e["roll"]["max"] == pytest.approx(0.01) and e["roll"]["mean"] == pytest.approx(0.01)
    assert e["pitch"]["max"] == pytest.approx(0.0, abs=1e-9)
    # The 2 pi wrapping jump of the measured yaw is not an error.
    assert e["yaw"]["max"] == pytest.approx(0.03) and e["yaw"]["mean"] == pytest.approx(0.03)


def test_tracking_of_the_estimate_reads_the_estimator(synthetic_logs):
    tr = tracking_from_logs(synthetic_logs, "body_state")
    assert tr["source"] == "body_state" and "estimat" in tr["state"]
    assert tr["errors"]["x"]["max"] == pytest.approx(0.05)
    assert tr["errors"]["z"]["max"] == pytest.approx(0.004)
    assert tr["errors"]["yaw"]["max"] == pytest.approx(0.03)
    with pytest.raises(ValueError, match="source"):
        tracking_from_logs(synthetic_logs, "body_reference")


def test_tracking_interpolates_a_reference_logged_at_other_times(synthetic_logs):
    fine = np.linspace(0.0, 1.0, 1001)
    ref = synthetic_logs["body_reference"]["x"]
    synthetic_logs["body_reference"] = {
        "t": fine,
        "x": np.column_stack([np.interp(fine, T, ref[:, j]) for j in range(12)]),
    }
    e = tracking_from_logs(synthetic_logs)["errors"]
    assert e["x"]["mean"] == pytest.approx(0.02)
    assert e["y"]["max"] == pytest.approx(0.1)
    assert e["yaw"]["max"] == pytest.approx(0.03)


def test_tracking_of_empty_logs_has_no_errors(synthetic_logs):
    for name in ("plant_state", "body_reference"):
        synthetic_logs[name] = {"t": np.zeros(0), "x": np.zeros((0, 37 if name[0] == "p" else 12))}
    tr = tracking_from_logs(synthetic_logs)
    assert tr["errors"] == {} and tr["source"] == "plant_state"


def test_solve_stats_count_each_solve_once(synthetic_logs):
    stats = solve_stats_from_logs(synthetic_logs)
    ms = np.array([0.05, 0.2, 0.08, 1.0, 0.5])
    assert stats["solves"] == 5
    assert stats["mean_ms"] == pytest.approx(ms.mean())
    assert stats["p50_ms"] == pytest.approx(np.median(ms))
    assert stats["max_ms"] == pytest.approx(1.0)
    assert stats["frac_under_0_1ms"] == pytest.approx(2 / 5)
    assert stats["fallbacks"] == 1


def test_run_metrics_is_the_metrics_json_content(synthetic_logs):
    scenario = load_scenario("stand").with_controller("convex")
    result = SimpleNamespace(
        logs=synthetic_logs,
        sim_time_s=1.0,
        wall_time_s=4.0,
        fell=True,
        fall_time_s=0.75,
        mpc_solves=5,
        mpc_fallbacks=1,
        fall_reason={"reason": "tilt", "value": 1.1, "joint_at_limit": None, "text": "tilt"},
    )
    m = run_metrics(result, scenario=scenario, controller="convex")
    json.dumps(m, allow_nan=False)  # plain JSON
    assert m["scenario"] == "stand" and m["controller"] == "convex"
    assert m["fell"] is True and m["fall_time_s"] == 0.75
    assert m["fall_reason"]["reason"] == "tilt"
    assert m["sim_time_s"] == 1.0 and m["wall_time_s"] == 4.0 and m["rtf"] == pytest.approx(0.25)
    assert m["tracking"]["source"] == "plant_state"
    assert m["tracking"]["errors"]["x"]["max"] == pytest.approx(0.02)
    assert m["tracking_estimated"]["source"] == "body_state"
    assert m["tracking_estimated"]["errors"]["x"]["max"] == pytest.approx(0.05)
    assert set(m["mpc"]) == {
        "solves",
        "mean_ms",
        "p50_ms",
        "p99_ms",
        "max_ms",
        "frac_under_0_1ms",
        "fallbacks",
    }
    assert m["mpc"]["solves"] == 5
    assert m["torque_faults"] == 3


def test_summary_shows_the_true_state_errors(synthetic_logs):
    result = SimpleNamespace(logs=synthetic_logs, sim_time_s=1.0, wall_time_s=4.0, fell=False,
                             fall_time_s=None, fall_reason=None)
    m = run_metrics(result, scenario=load_scenario("stand"), controller="proposed")
    table = format_summary({"convex": m, "proposed": m})
    lines = table.splitlines()
    assert "convex" in lines[0] and "proposed" in lines[0]
    x_row = next(ln for ln in lines if ln.startswith("x error max/mean [m]"))
    assert x_row.count("0.020 / 0.020") == 2  # the true state's, not the estimate's 0.050
    assert "0.100 / 0.050" in table  # y max / mean
    assert "true" in lines[-1]
    assert len(lines) < 25  # one screen
