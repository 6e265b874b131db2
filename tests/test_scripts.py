"""Every example in scripts/ runs, prints finite numbers and writes its files.

Each script is run as a user runs it (``python scripts/NAME.py --duration D --out DIR``, in
a subprocess), so a new script is tested as soon as it exists: it must accept
``--duration`` and ``--out DIR``. ``render_diagram.py`` rewrites committed files and is
tested by tests/test_diagram.py instead; ``results_tables.py`` takes a table's name and has
its own test here; ``structure.py`` draws the package's imports and is tested by
tests/test_layers.py; ``make_robot.py`` writes a robot and is tested by
tests/test_own_robot.py. Script-specific checks are in ``CHECKS``.
"""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from drake_qmpc.core.layout import LOG_LAYOUTS
from drake_qmpc.scenario import CONTROLLERS

SCRIPTS_DIR = Path(__file__).resolve().parent.parent / "scripts"
NOT_EXAMPLES = {"render_diagram.py", "results_tables.py", "structure.py", "make_robot.py"}
SCRIPTS = sorted(p.name for p in SCRIPTS_DIR.glob("*.py") if p.name not in NOT_EXAMPLES)
DURATION = {"mpc_step.py": "0.5"}  # the horizon's length there; simulated time elsewhere
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def run_script(name: str, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(SCRIPTS_DIR.parent), MPLBACKEND="Agg")
    return subprocess.run([sys.executable, str(SCRIPTS_DIR / name), *args], env=env,
                          capture_output=True, text=True, timeout=300)


def _finite_json(value) -> bool:
    if isinstance(value, dict):
        return all(_finite_json(v) for v in value.values())
    if isinstance(value, list):
        return all(_finite_json(v) for v in value)
    return not isinstance(value, float) or np.isfinite(value)


def check_simulate_scenario(out: str, folder: Path) -> None:
    assert "fell: no" in out
    errors = dict(re.findall(r"^\s+(x|y|z|roll|pitch|yaw)\s+(\S+) /", out, re.M))
    assert set(errors) == {"x", "y", "z", "roll", "pitch", "yaw"}
    assert all(0.0 <= float(e) < 0.05 for e in errors.values()), errors  # it tracks
    logs = np.load(folder / "logs.npz")
    for name, layout in LOG_LAYOUTS.items():
        if f"{name}.x" in logs:
            assert logs[f"{name}.x"].shape == (len(logs[f"{name}.t"]), layout.size)
            assert tuple(logs[f"{name}.columns"]) == layout.columns
    assert logs["plant_state.t"][-1] == pytest.approx(1.0)


def check_change_a_gain(out: str, folder: Path) -> None:
    result = json.loads((folder / "comparison.json").read_text())
    runs = {(r["controller"], r["config"]): r for r in result["runs"]}
    assert set(runs) == {(c, k) for c in ("proposed", "convex", "mit") for k in ("baseline", "changed")}
    assert result["changes"] and "w_theta" in result["changes"][0]
    for r in runs.values():
        assert not r["fell"]
        assert 0.0 <= r["roll"]["mean"] <= r["roll"]["max"] < 0.1
        assert 0.0 <= r["pitch"]["mean"] <= r["pitch"]["max"] < 0.1


def check_plot_run(out: str, folder: Path) -> None:
    import matplotlib.image

    (png,) = folder.glob("*.png")
    assert png.name == "trot_in_place_proposed.png" and str(png) in out
    image = matplotlib.image.imread(png)
    assert image.shape[0] > 400 and image.shape[1] > 600
    assert image[..., :3].std() > 0.05  # drawn on, not a blank canvas


def check_mpc_step(out: str, folder: Path) -> None:
    result = json.loads((folder / "mpc_step.json").read_text())
    forces = np.array(result["standing_forces_N"])
    # Standing level: the weight, evenly over the four feet, no tangential force.
    assert forces[:, 2].sum() == pytest.approx(result["weight_N"], rel=0.02)
    np.testing.assert_allclose(forces[:, 2], forces[0, 2], atol=0.5)
    np.testing.assert_allclose(forces[:, :2], 0.0, atol=0.5)
    tilted = result["tilted"]
    assert tilted["max_attitude_gap_rad"] > 1e-3  # the linearizations differ when tilted
    errors = tilted["max_attitude_error_vs_rollout_rad"]
    assert errors["proposed"] < errors["convex"]


CHECKS = {"simulate_scenario.py": check_simulate_scenario,
          "change_a_gain.py": check_change_a_gain, "plot_run.py": check_plot_run,
          "mpc_step.py": check_mpc_step}


def test_the_examples_are_found():
    assert set(CHECKS) <= set(SCRIPTS)


@pytest.mark.parametrize("name", SCRIPTS)
def test_script_runs_and_prints_finite_numbers(name, tmp_path):
    folder = tmp_path / "out"
    proc = run_script(name, "--duration", DURATION.get(name, "1.0"), "--out", str(folder))
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert not re.search(r"\b(nan|inf)\b", out, re.I), out
    numbers = [float(n) for n in NUMBER.findall(out)]
    assert len(numbers) >= 3 and all(np.isfinite(numbers)), out
    files = [p for p in folder.iterdir() if p.is_file()]
    assert files and all(p.stat().st_size > 100 for p in files), files
    for path in folder.glob("*.json"):
        assert _finite_json(json.loads(path.read_text())), path
    for path in folder.glob("*.png"):
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000
    if name in CHECKS:
        CHECKS[name](out, folder)


def test_bad_input_is_one_clear_line():
    proc = run_script("change_a_gain.py", "--horizon", "0", "--duration", "0.1")
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: mpc.horizon must be a positive integer, got 0"
    proc = run_script("simulate_scenario.py", "no_such_scenario")
    assert proc.returncode == 2 and "unknown scenario 'no_such_scenario'" in proc.stderr


def test_results_tables_reruns_a_table_and_prints_it_as_markdown(tmp_path):
    proc = run_script("results_tables.py", "comparison", "--duration", "0.3",
                      "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    header = ["scenario", "variant", "x [m]", "y [m]", "roll [rad]", "pitch [rad]",
              "yaw [rad]", "tuning objective (shared set's)"]
    assert lines[0] == "| " + " | ".join(header) + " |"
    assert lines[1] == "|" + "---|" * len(header)
    rows = [line.strip("| ").split(" | ") for line in lines[2:]]
    assert all(len(r) == len(header) for r in rows), rows
    # One row per experiment and controller, in the table's order.
    assert [(r[0], r[1]) for r in rows] == [
        (s, c) for s in ("stand_attitude", "trot_circle_attitude") for c in CONTROLLERS]
    for r in rows:
        numbers = [float(n) for n in NUMBER.findall(" ".join(r[2:]))]
        assert len(numbers) == 12 and all(np.isfinite(numbers)), r
    # The table and every run's metrics are kept under --out.
    assert (tmp_path / "comparison" / "comparison.md").read_text() == proc.stdout
    runs = sorted((tmp_path / "comparison").glob("*/*/metrics.json"))
    assert len(runs) == len(rows)
    assert json.loads(runs[0].read_text())["sim_time_s"] == pytest.approx(0.3)


def test_results_tables_names_the_command_of_a_study_table_and_rejects_bad_input():
    proc = run_script("results_tables.py", "robustness")
    assert proc.returncode == 0 and "qmpc sweep" in proc.stdout
    proc = run_script("results_tables.py", "comparison", "--duration", "0")
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: --duration must be a positive number of seconds, got 0.0"
