"""The qmpc command line: list, a short run, and every bad-input path (exit 2, one line)."""

import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest

from drake_qmpc.cli import main
from drake_qmpc.scenario import list_scenarios


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("WARNING:drake")]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


def test_list_prints_one_line_per_scenario_and_robot(capsys):
    from drake_qmpc.robots.spec import list_robots

    assert main(["list"]) == 0
    out = capsys.readouterr().out
    scenarios, robots = out.split("\nrobots")
    robot_lines = robots.splitlines()[1:]
    assert [ln.split()[0] for ln in robot_lines] == sorted(list_robots())
    assert any(ln.startswith("go1 ") and "Unitree" in ln for ln in robot_lines)
    lines = scenarios.splitlines()
    assert len(lines) == len(list_scenarios())
    names = [ln.split()[0] for ln in lines]
    assert names == sorted(list_scenarios())
    assert all(len(ln.split(maxsplit=1)) == 2 for ln in lines)  # name and a description
    assert any("Sec. IV-B" in ln for ln in lines if ln.startswith("trot_straight"))


def test_run_writes_a_fresh_default_folder_and_never_replaces_a_run(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "stand", "--duration", "0.2", "--no-replay", "--no-plots",
                 "--seed", "7"]) == 0
    out = capsys.readouterr().out
    assert "proposed" in out and "x error max/mean" in out and "MPC solves" in out
    parent = tmp_path / "runs" / "stand" / "proposed"
    (first,) = [p for p in parent.iterdir() if p.name != "latest"]
    assert re.fullmatch(r"\d{8}-\d{6}", first.name)
    assert f"wrote runs/stand/proposed/{first.name}/" in out
    assert os.readlink(parent / "latest") == first.name
    metrics = json.loads((first / "metrics.json").read_text())
    assert metrics["seed"] == 7 and metrics["fell"] is False and metrics["scenario"] == "stand"
    assert metrics["tracking"]["source"] == "plant_state"
    assert not (first / "replay.html").exists()
    assert not list(first.glob("*.png"))  # --no-plots (the plots: tests/run/test_runner.py)

    # A second run gets its own folder (a suffix within the same second); latest follows.
    assert main(["run", "stand", "--duration", "0.1", "--no-replay", "--no-plots",
                 "--seed", "8"]) == 0
    capsys.readouterr()
    runs = sorted(p.name for p in parent.iterdir() if p.name != "latest")
    assert len(runs) == 2 and first.name in runs
    second = parent / os.readlink(parent / "latest")
    assert second != first and json.loads((second / "metrics.json").read_text())["seed"] == 8

    # Naming an existing run with --out is refused, without --overwrite.
    assert main(["run", "stand", "--out", str(first), "--no-replay", "--no-plots",
                 "--seed", "9"]) == 2
    line = _one_error_line(capsys)
    assert "holds an earlier run" in line and "--overwrite" in line
    assert json.loads((first / "metrics.json").read_text())["seed"] == 7
    # --overwrite replaces only what a run writes: a file of the user's is refused, kept.
    (first / "notes.txt").write_text("mine")
    assert main(["run", "stand", "--out", str(first), "--overwrite", "--no-replay", "--no-plots",
                 "--duration", "0.1"]) == 2
    assert _one_error_line(capsys) == (
        f"qmpc: error: --out {first} holds notes.txt, which a run does not write; move it "
        "away first (--overwrite replaces a run's own files only)")
    assert (first / "notes.txt").read_text() == "mine"
    (first / "notes.txt").unlink()
    assert main(["run", "stand", "--out", str(first), "--overwrite", "--no-replay", "--no-plots",
                 "--duration", "0.1", "--seed", "9"]) == 0
    assert json.loads((first / "metrics.json").read_text())["seed"] == 9
    assert sorted(p.name for p in parent.iterdir()) == sorted([*runs, "latest"])


def test_version_prints_the_package_version(capsys):
    from importlib.metadata import version

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"qmpc {version('drake_qmpc')}"


@pytest.mark.parametrize("signum, code, line", [
    (signal.SIGTERM, 143, "qmpc: terminated; nothing was written"),
    (signal.SIGINT, 130, "qmpc: interrupted; nothing was written"),  # Ctrl-C
])
def test_a_signal_leaves_nothing_and_exits_with_its_code(tmp_path, signum, code, line):
    # A long run, signalled once its staging folder exists (the handler is in place then):
    # in the diagram build or the simulation.
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "drake_qmpc.cli", "run", "stand", "--out", str(out),
         "--duration", "60", "--no-replay"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".run.partial-*")):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the run never started"
            time.sleep(0.05)
        time.sleep(0.5)  # into the diagram build or the simulation
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=180)  # generous: CI machines may be loaded
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == code, err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("WARNING:drake")]
    assert lines == [line], err
    assert list(tmp_path.iterdir()) == []


BAD_YAML = {
    "malformed.yaml": ("name: x\nreference: [\n", "malformed.yaml"),
    "misspelled.yaml": ("name: x\ngaitt:\n  name: trot\n", "gaitt"),
    "bad_param.yaml": ("reference: !StandParams\n  durration: 2.0\n", "reference.durration"),
    # Gaits and command timelines.
    "unknown_gait.yaml": ("gait:\n  name: canter\n", "gait.name: unknown gait 'canter'; known: "
                          "stand, walk, trot"),
    "bad_duty.yaml": ("gait:\n  name: trot\n  duty_factor: 1.2\n",
                      "gait.duty_factor must be in (0, 1], got 1.2"),
    "timeline_gait.yaml": ("reference: !CommandTimelineParams\n  steps:\n    - {t: 0, gait: skip}\n",
                           "reference.steps[0].gait: unknown gait 'skip'"),
    "timeline_order.yaml": ("reference: !CommandTimelineParams\n  steps:\n    - {t: 1.0}\n"
                            "    - {t: 0.5, v_x: 0.3}\n",
                            "reference.steps[1].t: the timeline is out of order"),
    "timeline_duty.yaml": ("reference: !CommandTimelineParams\n  gaits:\n"
                           "    - {name: pace, duty_factor: 0.0}\n",
                           "reference.gaits[0].duty_factor must be in (0, 1]"),
}


@pytest.mark.parametrize("filename", sorted(BAD_YAML))
def test_bad_scenario_file_exits_2_naming_the_problem(tmp_path, capsys, filename):
    text, expected = BAD_YAML[filename]
    path = tmp_path / filename
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-replay"]) == 2
    line = _one_error_line(capsys)
    assert line.startswith("qmpc: error:") and expected in line
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["nosuch"], "unknown scenario 'nosuch'"),
        (["stand", "--duration", "-1"], "--duration"),
        (["stand", "--duration", "nan"], "--duration"),
        (["stand", "--controller", "cheetah"], "invalid choice: 'cheetah'"),
        (["stand", "--weights", "/nonexistent/best.yaml"], "weights file not found: /nonexistent/best.yaml"),
        (["stand", "--seed", "-2"], "--seed"),
        (["stand", "--duration", "soon"], "invalid float value"),
        (["stand", "--robot", "nosuch"], "unknown robot 'nosuch'; known: a1, anymal_b, anymal_c, b1"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(tmp_path, capsys, args, expected):
    out = tmp_path / "out"
    assert main(["run", *args, "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert expected in line
    assert list(tmp_path.iterdir()) == []


def test_out_under_a_regular_file_exits_2(tmp_path, capsys):
    blocker = tmp_path / "results.txt"
    blocker.write_text("not a folder")
    assert main(["run", "stand", "--out", str(blocker / "run"), "--no-replay"]) == 2
    line = _one_error_line(capsys)
    assert "cannot write --out" in line and "results.txt" in line
    assert blocker.read_text() == "not a folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.txt"]


def test_out_that_is_a_file_or_a_foreign_folder_exits_2(tmp_path, capsys):
    blocker = tmp_path / "results.txt"
    blocker.write_text("x")
    assert main(["run", "stand", "--out", str(blocker), "--no-replay"]) == 2
    assert "not a folder" in _one_error_line(capsys)
    foreign = tmp_path / "home"
    foreign.mkdir()
    (foreign / "notes.md").write_text("mine")
    assert main(["run", "stand", "--out", str(foreign), "--no-replay"]) == 2
    assert "does not hold a qmpc run" in _one_error_line(capsys)
    assert [p.name for p in foreign.iterdir()] == ["notes.md"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_out_in_a_read_only_folder_exits_2(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        assert main(["run", "stand", "--out", str(locked / "run"), "--no-replay"]) == 2
        assert "cannot write --out" in _one_error_line(capsys)
        assert list(locked.iterdir()) == []
        empty_locked = tmp_path / "empty_locked"
        empty_locked.mkdir(mode=0o555)
        assert main(["run", "stand", "--out", str(empty_locked), "--no-replay"]) == 2
        assert "not writable" in _one_error_line(capsys)
    finally:
        locked.chmod(0o755)


def test_console_script_reports_one_line_and_exit_2(tmp_path):
    # A fresh interpreter, as a shell would run it: no traceback, one line, code 2.
    proc = subprocess.run(
        [sys.executable, "-m", "drake_qmpc.cli", "run", "nosuch"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2
    assert (
        proc.stderr.strip().splitlines() == [proc.stderr.strip()]
        and "unknown scenario 'nosuch'" in proc.stderr
    )
    assert list(tmp_path.iterdir()) == []


def test_no_command_prints_usage_and_exits_2(capsys):
    assert main([]) == 2
    assert "usage: qmpc" in capsys.readouterr().err
    assert main(["--help"]) == 0


def test_robot_yaml_naming_a_missing_joint_exits_2_naming_it(tmp_path, capsys):
    from drake_qmpc.robots.spec import list_robots

    text = list_robots()["table1"].read_text().replace(
        "urdf: quadruped.urdf", f"urdf: {list_robots()['table1'].parent / 'quadruped.urdf'}")
    robot = tmp_path / "bad.yaml"
    robot.write_text(text.replace("RL_hip_pitch, RL_knee", "RL_hip_pitch, RL_kne"))
    out = tmp_path / "out"
    assert main(["run", "stand", "--robot", str(robot), "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert "legs.RL.joints[2]: no joint 'RL_kne' in quadruped.urdf" in line
    robot.write_text(text.replace("foot_frame: FR_calf", "foot_frame: FR_shin"))
    assert main(["run", "stand", "--robot", str(robot), "--out", str(out)]) == 2
    assert "legs.FR.foot_frame: no frame 'FR_shin'" in _one_error_line(capsys)
    assert not out.exists()


def test_real_robot_without_the_extra_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    import importlib.metadata

    from drake_qmpc.robots import spec

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.setattr(spec, "distribution", missing)
    out = tmp_path / "out"
    assert main(["run", "stand", "--robot", "go1", "--out", str(out)]) == 2
    assert "pip install -e '.[robots]'" in _one_error_line(capsys)
    assert not out.exists()


def test_a_command_beyond_the_limits_is_clamped_with_one_warning(tmp_path, caplog):
    path = tmp_path / "fast.yaml"
    path.write_text("name: fast\nreference: !CommandTimelineParams\n  duration: 0.1\n"
                    "  steps:\n    - {t: 0.0, gait: stand, v_x: 5.0}\n"
                    "    - {t: 0.05, v_x: 6.0}\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-replay",
                 "--no-plots"]) == 0
    warnings = [r.getMessage() for r in caplog.records if "beyond the robot's limits"
                in r.getMessage()]
    assert warnings == ["command: v_x beyond the robot's limits at t = 0.00 s, clamped to "
                        "v_x=1.5"]


def _robot_copy(folder, name="mine"):
    """models/table1.yaml and its URDF copied into ``folder`` (the robot named ``name``):
    (the YAML, the URDF)."""
    from drake_qmpc.robots.spec import list_robots

    folder.mkdir(exist_ok=True)
    shipped = list_robots()["table1"]
    urdf = folder / "quadruped.urdf"
    urdf.write_bytes((shipped.parent / "quadruped.urdf").read_bytes())
    robot = folder / f"{name}.yaml"
    robot.write_text(shipped.read_text().replace("name: table1", f"name: {name}"))
    return robot, urdf


def _bad_input(tmp_path, case: str) -> tuple[list[str], str]:
    """The arguments of ``qmpc run`` for a bad input, and the message expected."""
    scenario, weights = tmp_path / "s.yaml", tmp_path / "w.yaml"
    robot, urdf = _robot_copy(tmp_path / "robot")
    text = robot.read_text()
    if case == "scenario_not_utf8":
        scenario.write_bytes(b'name: s\ndescription: "caf\xe9"\n')
        return [str(scenario)], f"{scenario}: description: not UTF-8 text (line 2, byte 25"
    if case == "robot_not_utf8":
        robot.write_bytes(text.replace("name: mine", "name: m\u00efne").encode("latin-1"))
        return ["stand", "--robot", str(robot)], f"{robot}: name: not UTF-8 text (line "
    if case == "weights_not_utf8":
        weights.write_bytes(b"mpc:\n  backend: osq\xfe\n")
        return ["stand", "--weights", str(weights)], f"{weights}: mpc.backend: not UTF-8 text"
    if case == "urdf_not_utf8":
        urdf.write_bytes(urdf.read_bytes().replace(b"</robot>", b"<!-- \xe9 --></robot>"))
        return ["stand", "--robot", str(robot)], f"{robot}: urdf: {urdf}: not UTF-8 text (line "
    if case == "joint_on_two_legs":
        robot.write_text(text.replace("FR: {joints: [FR_hip_abad", "FR: {joints: [FL_hip_abad"))
        return (["stand", "--robot", str(robot)],
                f"{robot}: legs.FR.joints: joint 'FL_hip_abad' is named by legs.FL too")
    if case == "duplicate_key_scenario":
        scenario.write_text("name: s\nmpc:\n  horizon: 5\n  horizon: 6\n")
        return [str(scenario)], f"{scenario}: mpc.horizon: duplicate key (lines 3 and 4)"
    if case == "duplicate_key_robot":
        robot.write_text(text.replace("foot_radius: 0.02", "foot_radius: 0.02\nfoot_radius: 0.03"))
        return ["stand", "--robot", str(robot)], f"{robot}: foot_radius: duplicate key (lines "
    if case == "duplicate_key_weights":
        weights.write_text("mpc:\n  variants:\n    mit: {w_f: [1, 1, 1], w_f: [2, 2, 2]}\n")
        return (["stand", "--weights", str(weights)],
                f"{weights}: mpc.variants.mit.w_f: duplicate key (lines 3 and 3)")
    if case == "weights_unknown_variant":
        weights.write_text("mpc: {variants: {mitt: {w_f: [1.0, 1.0, 1.0]}}}\n")
        return (["stand", "--weights", str(weights)],
                f"{weights}: mpc.variants.mitt: unknown variant (known: proposed, convex, mit)")
    periods = {"mpc_period_80hz": "mpc_period: 0.0125", "mpc_period_2khz": "mpc_period: 0.0005",
               "reference_period": "reference_period: 0.0015"}
    if case in periods:
        scenario.write_text(f"name: s\n{periods[case]}\n")
        field = periods[case].split(":")[0]
        return [str(scenario)], (f"{scenario}: {field} must be a whole number of the plant's "
                                 f"steps (plant.multibody.time_step 0.001 s), got "
                                 f"{periods[case].split()[1]}")
    if case == "horizon_1000":
        scenario.write_text("name: s\nmpc: {horizon: 1000}\n")
        return [str(scenario)], f"{scenario}: mpc.horizon must be <= 100 steps"
    assert case == "mu_infinite"
    scenario.write_text("name: s\nmpc: {mu: .inf}\n")
    return [str(scenario)], f"{scenario}: mpc.mu must be finite and >= 0, got inf"


BAD_INPUTS = ["scenario_not_utf8", "robot_not_utf8", "weights_not_utf8", "urdf_not_utf8",
              "joint_on_two_legs", "duplicate_key_scenario", "duplicate_key_robot",
              "duplicate_key_weights", "weights_unknown_variant", "mpc_period_80hz",
              "mpc_period_2khz", "reference_period", "horizon_1000", "mu_infinite"]


@pytest.mark.parametrize("case", BAD_INPUTS)
def test_bad_input_exits_2_with_one_line_naming_the_file_and_field(tmp_path, capsys, case):
    args, expected = _bad_input(tmp_path, case)
    inputs = sorted(tmp_path.rglob("*"))
    assert main(["run", *args, "--out", str(tmp_path / "out"), "--no-replay", "--no-plots"]) == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"qmpc: error: {expected}"), line
    assert sorted(tmp_path.rglob("*")) == inputs  # no output folder, no .partial


def test_list_shows_the_robot_path_and_goes_on_past_a_bad_file(tmp_path, monkeypatch, capsys):
    from drake_qmpc.robots.spec import models_dir

    mine, _ = _robot_copy(tmp_path / "robots")
    own_table1, _ = _robot_copy(tmp_path / "robots", name="table1")
    (tmp_path / "robots" / "broken.yaml").write_bytes(b"name: broken\nurdf: x\xff.urdf\n")
    monkeypatch.setenv("DRAKE_QMPC_ROBOT_PATH", str(tmp_path / "robots"))
    assert main(["list"]) == 2
    captured = capsys.readouterr()
    lines = captured.out.split("\nrobots")[1].splitlines()[1:]
    by_name = {ln.split()[0]: ln for ln in lines}
    assert {"mine", "table1", "broken", "go1"} <= set(by_name)
    assert by_name["mine"].endswith(f"[{mine}]")
    assert by_name["table1"].endswith(f"[{own_table1}; hides {models_dir() / 'table1.yaml'}]")
    assert "error: " in by_name["broken"] and "urdf: not UTF-8 text (line 2" in by_name["broken"]
    assert not by_name["go1"].endswith("]")  # a shipped one: no file shown
    assert captured.err.strip() == ("qmpc: error: 1 of the files above did not load (their "
                                    "lines say why)")


def test_list_into_a_closed_pipe_ends_quietly(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "drake_qmpc.cli", "list"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=tmp_path,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    proc.stdout.close()  # as `qmpc list | head -1` does, before qmpc writes
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141 and "Traceback" not in err and "Error" not in err, err


def test_robot_check_of_table1_prints_its_checks_and_draws_its_stance(tmp_path, capsys,
                                                                       monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["robot", "check", "table1"]) == 0
    out = capsys.readouterr().out
    assert "  OK       stance.hip_to_foot: the feet 0.280 m from the hips" in out
    assert "ERROR" not in out and "WARNING" not in out and "0 errors, 0 warnings" in out
    assert "  mass                             13.16 kg" in out
    assert (tmp_path / "robot_check_table1" / "stance.png").is_file()


@pytest.mark.parametrize("yaml, urdf, field", [
    ([("stance: {hip_to_foot: 0.28}", "stance: {hip_to_foot: 0.75}")], [], "stance.hip_to_foot"),
    ([], [('lower="-2.7" upper="-0.5"', 'lower="0.5" upper="2.7"')], "legs.FL.knee"),
    ([], [('effort="33.5"', 'effort="3.0"')], "actuators.effort_limits"),
], ids=["unreachable stance", "knees against their limits", "too weak to stand"])
def test_a_bad_robot_exits_2_from_robot_check_and_from_run(tmp_path, capsys, yaml, urdf,
                                                            field):
    from tests.table1 import Table1Copy

    robot = Table1Copy(tmp_path, yaml=yaml, urdf=urdf)
    assert main(["robot", "check", str(robot), "--out", str(tmp_path / "check")]) == 2
    out = capsys.readouterr().out
    assert f"  ERROR    {field}: " in out and (tmp_path / "check" / "stance.png").is_file()
    run_out = tmp_path / "run"
    assert main(["run", "stand", "--robot", str(robot), "--out", str(run_out)]) == 2
    assert f"qmpc: error: mine.yaml: robot check: {field}: " in _one_error_line(capsys)
    assert not run_out.exists()
