"""drake_qmpc.run: metrics from logs, the staged output folder, and short end-to-end runs."""

import base64
import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.plots import PLOT_FILES
from drake_qmpc.run import (
    OutputDirError,
    RunScenario,
    StagedDir,
    controllers_of,
    format_summary,
    log_columns,
    prepare_scenario,
    run_metrics,
    solve_stats_from_logs,
    tracking_from_logs,
)
from drake_qmpc.scenario import load_scenario

# --------------------------------------------------------------------------------------
# A synthetic log whose errors are known in closed form
# --------------------------------------------------------------------------------------

T = np.linspace(0.0, 1.0, 101)


def synthetic_logs() -> dict:
    """Body reference and estimate with known errors, and a solve_info log.

    Errors (estimate - reference): x +0.02 (constant), y 0.1 t (ramp: max 0.1, time mean
    0.05), z 0, roll +-0.01 alternating, pitch 0, yaw 0.03 with the reference yaw passing
    through pi and the estimate wrapped to [-pi, pi) (a wrapping jump of 2 pi, not an error).
    """
    n = T.size
    ref = np.zeros((n, 12))
    ref[:, 0] = 0.5 * T
    ref[:, 2] = 0.3
    ref[:, 5] = 2.5 + 1.5 * T  # unwrapped yaw: 2.5 -> 4.0 rad, crossing pi
    est = ref.copy()
    est[:, 0] += 0.02
    est[:, 1] += 0.1 * T
    est[:, 3] += 0.01 * np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    est[:, 5] = (ref[:, 5] + 0.03 + np.pi) % (2 * np.pi) - np.pi
    assert est[:, 5].min() < 0  # the estimate really wraps

    # solve_info: a pre-solve row of zeros at t = 0, then 5 solves, one logged twice (the
    # count did not go up: not a new solve), one a fallback.
    times_s = [0.05e-3, 0.2e-3, 0.08e-3, 1.0e-3, 0.5e-3]
    rows = [np.zeros(10)]
    for k, ts in enumerate(times_s):
        row = np.zeros(10)
        row[0], row[1], row[4], row[5] = ts, float(k == 3), k + 1, float(k >= 3)
        row[6:10] = 1.0
        rows.append(row)
        if k == 1:
            rows.append(row.copy())  # sampled again before the next solve
    info = np.array(rows)
    t_info = 0.01 * np.arange(info.shape[0])
    return {
        "body_state": {"t": T.copy(), "x": est},
        "body_reference": {"t": T.copy(), "x": ref},
        "solve_info": {"t": t_info, "x": info},
        "contact_forces": {"t": t_info, "x": np.zeros((info.shape[0], 12))},
        "torque_info": {"t": T.copy(), "x": np.column_stack([np.full(101, 3.0), np.zeros(101)])},
    }


def test_tracking_from_logs_matches_the_known_errors():
    tr = tracking_from_logs(synthetic_logs())
    assert set(tr) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert tr["x"]["max"] == pytest.approx(0.02) and tr["x"]["mean"] == pytest.approx(0.02)
    assert tr["y"]["max"] == pytest.approx(0.1) and tr["y"]["mean"] == pytest.approx(0.05)
    assert tr["z"]["max"] == pytest.approx(0.0, abs=1e-12)
    assert tr["roll"]["max"] == pytest.approx(0.01) and tr["roll"]["mean"] == pytest.approx(0.01)
    assert tr["pitch"]["max"] == pytest.approx(0.0, abs=1e-12)
    # The 2 pi wrapping jump of the estimated yaw is not an error.
    assert tr["yaw"]["max"] == pytest.approx(0.03) and tr["yaw"]["mean"] == pytest.approx(0.03)


def test_tracking_interpolates_a_reference_logged_at_other_times():
    logs = synthetic_logs()
    fine = np.linspace(0.0, 1.0, 1001)
    ref = logs["body_reference"]["x"]
    logs["body_reference"] = {
        "t": fine,
        "x": np.column_stack([np.interp(fine, T, ref[:, j]) for j in range(12)]),
    }
    tr = tracking_from_logs(logs)
    assert tr["x"]["mean"] == pytest.approx(0.02)
    assert tr["y"]["max"] == pytest.approx(0.1)


def test_solve_stats_count_each_solve_once():
    stats = solve_stats_from_logs(synthetic_logs())
    ms = np.array([0.05, 0.2, 0.08, 1.0, 0.5])
    assert stats["solves"] == 5
    assert stats["mean_ms"] == pytest.approx(ms.mean())
    assert stats["p50_ms"] == pytest.approx(np.median(ms))
    assert stats["max_ms"] == pytest.approx(1.0)
    assert stats["frac_under_0_1ms"] == pytest.approx(2 / 5)
    assert stats["fallbacks"] == 1


def test_run_metrics_is_the_metrics_json_content():
    scenario = load_scenario("stand").with_controller("convex")
    result = SimpleNamespace(
        logs=synthetic_logs(),
        sim_time_s=1.0,
        wall_time_s=4.0,
        fell=True,
        fall_time_s=0.75,
        mpc_solves=5,
        mpc_fallbacks=1,
    )
    m = run_metrics(result, scenario=scenario, controller="convex")
    json.dumps(m, allow_nan=False)  # plain JSON
    assert m["scenario"] == "stand" and m["controller"] == "convex"
    assert m["fell"] is True and m["fall_time_s"] == 0.75
    assert m["sim_time_s"] == 1.0 and m["wall_time_s"] == 4.0 and m["rtf"] == pytest.approx(0.25)
    assert m["tracking"]["y"]["mean"] == pytest.approx(0.05)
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
    table = format_summary({"convex": m, "proposed": m})
    assert "convex" in table.splitlines()[0] and "proposed" in table.splitlines()[0]
    assert "0.100 / 0.050" in table  # y max / mean
    assert len(table.splitlines()) < 25  # one screen


def test_log_columns_name_every_column():
    assert log_columns("body_state", 12)[:6] == ["x", "y", "z", "roll", "pitch", "yaw"]
    assert log_columns("plant_state", 37)[:7] == ["qw", "qx", "qy", "qz", "x", "y", "z"]
    assert len(log_columns("leg_reference", 52)) == 52
    assert log_columns("solve_info", 10)[0] == "solve_time_s"
    assert log_columns("unknown", 2) == ["unknown_0", "unknown_1"]


def test_controllers_and_overrides():
    assert controllers_of("both") == ("proposed", "convex")
    assert controllers_of("convex") == ("convex",)
    with pytest.raises(ConfigError, match="controller"):
        controllers_of("mit")
    scenario, label = prepare_scenario("stand", duration=0.5, seed=7)
    assert label == "stand" and scenario.duration == 0.5 and scenario.sensor_noise.seed == 7
    for bad in (-1.0, 0.0, float("nan")):
        with pytest.raises(ConfigError, match="--duration"):
            prepare_scenario("stand", duration=bad)
    with pytest.raises(ConfigError, match="--seed"):
        prepare_scenario("stand", seed=-1)


# --------------------------------------------------------------------------------------
# The staged output folder
# --------------------------------------------------------------------------------------


def test_staged_dir_leaves_nothing_when_not_committed(tmp_path):
    final = tmp_path / "a" / "b" / "out"
    with pytest.raises(RuntimeError), StagedDir(final) as stage:
        (stage.path / "metrics.json").write_text("{}")
        raise RuntimeError("simulation failed")
    assert list(tmp_path.iterdir()) == []  # not even the parents it created


def test_staged_dir_replaces_an_earlier_run_only(tmp_path):
    final = tmp_path / "out"
    final.mkdir()
    (final / "metrics.json").write_text('{"old": true}')
    with StagedDir(final) as stage:
        (stage.path / "metrics.json").write_text('{"new": true}')
        stage.commit()
    assert json.loads((final / "metrics.json").read_text()) == {"new": True}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging leftovers

    foreign = tmp_path / "notes"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("keep me")
    with pytest.raises(OutputDirError, match="does not hold a qmpc run"):
        StagedDir(foreign).__enter__()
    assert (foreign / "thesis.tex").read_text() == "keep me"

    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OutputDirError, match="cannot write"):
        StagedDir(blocker / "out").__enter__()


# --------------------------------------------------------------------------------------
# Short end-to-end runs
# --------------------------------------------------------------------------------------


def _embedded_commands(html: str) -> list[bytes]:
    """The msgpack commands that Meshcat's StaticHtml embeds as base64 data URLs."""
    payloads = re.findall(
        r'fetch\("data:application/octet-[a-z]+;base64,([A-Za-z0-9+/=]+)"\)', html
    )
    return [base64.b64decode(p) for p in payloads]


def _check_common_artefacts(folder: Path, controller: str, duration: float) -> dict:
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["controller"] == controller and metrics["fell"] is False
    assert metrics["sim_time_s"] == pytest.approx(duration)
    assert set(metrics["tracking"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert metrics["mpc"]["solves"] == pytest.approx(duration / 0.01, abs=1)
    assert metrics["mpc"]["mean_ms"] > 0
    with np.load(folder / "log.npz") as log:
        columns = json.loads(str(log["columns"]))
        for name in (
            "plant_state",
            "body_state",
            "body_reference",
            "contact_forces",
            "solve_info",
            "joint_torques",
        ):
            x = log[f"{name}_x"]
            assert x.shape == (log[f"{name}_t"].size, len(columns[name]))
    for key in ("x_y_yaw", "position", "attitude", "solve_times", "contact_forces"):
        assert (folder / PLOT_FILES[key]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rerun = load_scenario(folder / "scenario.yaml")  # the scenario as run, reloadable
    assert rerun.mpc.variant == controller and rerun.duration == pytest.approx(duration)
    return metrics


def test_run_one_controller_writes_every_artefact_and_the_replay(tmp_path):
    out = tmp_path / "run"
    seen = []

    from contextlib import contextmanager

    @contextmanager
    def progress(controller, duration):
        seen.append((controller, duration))
        yield lambda t: seen.append(t)

    outcome = RunScenario(
        "trot_in_place",
        controller="proposed",
        out=out,
        duration=0.6,
        replay=True,
        progress=progress,
    )
    assert outcome.out_dir == out
    assert seen[0] == ("proposed", pytest.approx(0.6)) and seen[-1] == pytest.approx(0.6)
    metrics = _check_common_artefacts(out, "proposed", 0.6)
    assert metrics["scenario"] == "trot_in_place"
    html = (out / "replay.html").read_text()
    assert "<html" in html
    # Self-contained: no script or stylesheet is fetched from a server.
    assert not re.search(r"<script[^>]*\bsrc=|<link[^>]*\bhref=", html)
    commands = _embedded_commands(html)
    assert any(b"set_animation" in c for c in commands), "no recording in replay.html"
    assert any(b"set_object" in c for c in commands)  # the robot's geometry
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # nothing staged is left


def test_run_both_controllers_layout(tmp_path):
    out = tmp_path / "both"
    outcome = RunScenario("stand", controller="both", out=out, duration=0.3, replay=False)
    assert list(outcome.runs) == ["proposed", "convex"]
    for c in ("proposed", "convex"):
        _check_common_artefacts(out / c, c, 0.3)
        assert not (out / c / "replay.html").exists()
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"proposed", "convex"}
    for key in ("x_y_yaw", "attitude", "solve_times", "contact_forces"):
        assert (out / PLOT_FILES[key]).is_file()


def test_a_fall_is_a_result(tmp_path):
    # MPC forces capped at 2 N cannot hold up the robot's ~120 N: it sinks within ~0.2 s.
    weak = tmp_path / "weak.yaml"
    weak.write_text(
        "name: weak\ndescription: forces capped far below the weight\n"
        "reference: !StandParams {duration: 2.0}\n"
        "gait: {name: stand}\nmpc: {f_min: 0.0, f_max: 2.0}\n"
    )
    out = tmp_path / "out"
    RunScenario(weak, out=out, duration=1.0, replay=False)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["fell"] is True
    assert 0.0 < metrics["fall_time_s"] < 1.0
    assert metrics["sim_time_s"] == pytest.approx(metrics["fall_time_s"], abs=0.02)
    assert (out / "log.npz").is_file() and (out / PLOT_FILES["x_y_yaw"]).is_file()
