"""``qmpc accuracy`` on its quick grid: the files, the closed-loop plans, bad input."""

import json

import pytest

from drake_qmpc.cli import main


def test_qmpc_accuracy_quick_writes_the_study_and_the_proposed_plans_predict_better(tmp_path,
                                                                                    capsys):
    out = tmp_path / "acc"
    assert main(["accuracy", "--quick", "--robots", "table1", "--out", str(out)]) == 0
    for name in ("accuracy.json", "accuracy.md", "table1_sweeps.png", "table1_horizon.png"):
        assert (out / name).is_file(), name
    result = json.loads((out / "accuracy.json").read_text())
    entry = result["robots"]["table1"]
    assert set(entry["random"]["sweeps"]) >= {"tilt_roll", "tilt_pitch", "spin", "yaw_rate",
                                              "horizon", "dt"}
    for name, case in entry["closed_loop"].items():
        assert case["samples"] >= 5, name
        v = case["variants"]
        assert set(v) == {"proposed", "convex", "mit"}
        # Its own plans at the recorded states: the proposed model's attitude prediction
        # is the closest to the rigid body's, and the linear motion is exact in all.
        assert v["proposed"]["attitude"]["final_mean"] < v["convex"]["attitude"]["final_mean"]
        assert all(v[x]["position"]["final_mean"] < 1e-9 for x in v)
    assert "| closed loop: stand_attitude" in capsys.readouterr().out


@pytest.mark.parametrize("argv, message", [
    (["--robots", "nosuch"], "nosuch"),
    (["--samples", "0"], "--samples must be >= 1"),
    (["--every", "0"], "--every must be > 0"),
])
def test_bad_input_exits_2_naming_the_option(argv, message, tmp_path, capsys):
    assert main(["accuracy", *argv, "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
