"""drake_qmpc.run.runner: inputs, SIGTERM, and short end-to-end runs of RunScenario."""

import base64
import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.run import (
    OutputDirError,
    RunScenario,
    controllers_of,
    prepare_scenario,
)
from drake_qmpc.run.plot_files import ESTIMATION_PLOT, PLOT_FILES
from drake_qmpc.scenario import load_scenario, scenarios_dir

# --------------------------------------------------------------------------------------
# Inputs
# --------------------------------------------------------------------------------------


def test_controllers_and_overrides():
    assert controllers_of("both") == ("proposed", "convex")
    assert controllers_of("convex") == ("convex",)
    assert controllers_of("all") == ("proposed", "convex", "mit")
    assert controllers_of("mit") == ("mit",)
    with pytest.raises(ConfigError, match="controller"):
        controllers_of("cheetah")
    scenario = prepare_scenario("stand", duration=0.5, seed=7)
    assert scenario.name == "stand" and scenario.duration == 0.5
    assert scenario.sensor_noise.seed == 7
    for bad in (-1.0, 0.0, float("nan")):
        with pytest.raises(ConfigError, match="--duration"):
            prepare_scenario("stand", duration=bad)
    with pytest.raises(ConfigError, match="--seed"):
        prepare_scenario("stand", seed=-1)
    with pytest.raises(ConfigError, match="name, a path or a Scenario"):
        prepare_scenario(42)


def test_a_scenario_is_named_as_its_folder(tmp_path):
    # A copied file that kept another scenario's name is named after the file.
    copy = tmp_path / "my_trot.yaml"
    copy.write_text((scenarios_dir() / "trot_in_place.yaml").read_text())
    assert load_scenario(copy).name == "trot_in_place"
    assert prepare_scenario(copy).name == "my_trot"
    # A Scenario object keeps its name and is not modified.
    original = load_scenario("stand")
    changed = prepare_scenario(original, duration=0.25, seed=3)
    assert changed.name == "stand" and changed.duration == 0.25
    assert original.duration == load_scenario("stand").duration
    assert original.sensor_noise.seed == load_scenario("stand").sensor_noise.seed
    for bad in ("", "a/b", "..", ".hidden"):
        with pytest.raises(ConfigError, match="cannot name an output folder"):
            prepare_scenario(dataclasses.replace(original, name=bad))


def test_an_earlier_run_is_refused_before_simulating(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "metrics.json").write_text('{"old": true}')
    with pytest.raises(OutputDirError, match="--overwrite"):
        RunScenario("stand", out=out, duration=5.0, replay=False)
    assert [p.name for p in out.iterdir()] == ["metrics.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


# --------------------------------------------------------------------------------------
# Short end-to-end runs
# --------------------------------------------------------------------------------------


def _embedded_commands(html: str) -> list[bytes]:
    """The msgpack commands that Meshcat's StaticHtml embeds as base64 data URLs."""
    payloads = re.findall(
        r'fetch\("data:application/octet-[a-z]+;base64,([A-Za-z0-9+/=]+)"\)', html
    )
    return [base64.b64decode(p) for p in payloads]


def _check_common_artefacts(folder: Path, controller: str, duration: float, *,
                            tracking_plots: bool = True) -> dict:
    metrics = json.loads((folder / "metrics.json").read_text())
    assert metrics["controller"] == controller and metrics["fell"] is False
    assert metrics["sim_time_s"] == pytest.approx(duration)
    for key, source in (("tracking", "plant_state"), ("tracking_estimated", "body_state")):
        assert metrics[key]["source"] == source
        assert set(metrics[key]["errors"]) == {"x", "y", "z", "roll", "pitch", "yaw"}
        assert metrics[key]["errors"]["z"]["max"] < 0.05  # stands or trots at its height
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
        assert (folder / PLOT_FILES[key]).is_file() == tracking_plots
        if tracking_plots:
            assert (folder / PLOT_FILES[key]).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (folder / PLOT_FILES["terrain"]).exists()  # flat ground: no terrain plot
    assert (folder / ESTIMATION_PLOT).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rerun = load_scenario(folder / "scenario.yaml")  # the scenario as run, reloadable
    assert rerun.mpc.variant == controller and rerun.duration == pytest.approx(duration)
    assert rerun.name == metrics["scenario"]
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


def test_run_both_controllers_layout_replacing_an_earlier_run(tmp_path):
    out = tmp_path / "both"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}')
    # A plot of the earlier run that this one does not draw (stand does not travel in x-y).
    (out / PLOT_FILES["xy_plane"]).write_text("")
    outcome = RunScenario(
        "stand", controller="both", out=out, overwrite=True, duration=0.3, replay=True
    )
    assert not (out / PLOT_FILES["xy_plane"]).exists()  # replaced, not merged
    assert list(outcome.runs) == ["proposed", "convex"]
    for c in ("proposed", "convex"):
        # Each its estimation plot; the tracking plots once, both on the same axes, above.
        _check_common_artefacts(out / c, c, 0.3, tracking_plots=False)
        assert any(b"set_animation" in cmd
                   for cmd in _embedded_commands((out / c / "replay.html").read_text()))
    # The top replay shows both robots in one scene, side by side (one recording).
    top = _embedded_commands((out / "replay.html").read_text())
    animation = [c for c in top if b"set_animation" in c]
    assert len(animation) == 1
    assert b"/drake/proposed/" in animation[0] and b"/drake/convex/" in animation[0]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {"proposed", "convex"}
    for key in ("x_y_yaw", "attitude", "solve_times", "contact_forces"):
        assert (out / PLOT_FILES[key]).is_file()


def test_a_fall_of_a_scenario_changed_in_python_is_a_result(tmp_path):
    # MPC forces capped at 2 N cannot hold up the robot's ~120 N: it sinks within ~0.2 s.
    stand = load_scenario("stand")
    weak = dataclasses.replace(
        stand, name="weak", mpc=dataclasses.replace(stand.mpc, f_min=0.0, f_max=2.0)
    )
    out = tmp_path / "out"
    RunScenario(weak, out=out, duration=1.0, replay=False, plots=False)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"] == "weak"
    assert load_scenario(out / "scenario.yaml").mpc.f_max == 2.0
    assert metrics["fell"] is True
    assert 0.0 < metrics["fall_time_s"] < 1.0
    assert metrics["sim_time_s"] == pytest.approx(metrics["fall_time_s"], abs=0.02)
    assert (out / "log.npz").is_file() and not list(out.glob("*.png"))


def test_two_runs_to_one_folder_one_wins(tmp_path):
    # Two processes, as two users' `qmpc run`s would be (two simulations in threads of one
    # process can deadlock in pydrake's Python systems: that is not a user's case).
    out = tmp_path / "same"
    command = [sys.executable, "-c", "import sys; from drake_qmpc.cli import main; "
               "sys.exit(main())", "run", "stand", "--duration", "0.1", "--no-replay",
               "--no-plots", "--out", str(out), "--seed"]
    procs = [subprocess.Popen([*command, str(seed)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for seed in (1, 2)]
    results = [(p.wait(timeout=120), *p.communicate()) for p in procs]
    codes = sorted(code for code, _, _ in results)
    assert codes == [0, 2], results
    loser = next(err for code, _, err in results if code == 2)
    assert "another run" in loser or "earlier run" in loser, loser
    winner = next(seed for seed, (code, _, _) in zip((1, 2), results) if code == 0)
    assert json.loads((out / "metrics.json").read_text())["seed"] == winner
    assert sorted(p.name for p in tmp_path.iterdir()) == ["same"]
