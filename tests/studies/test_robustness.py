"""The robustness sweep: its specs, a few short runs that write their rows and summary and
resume, a fall as a row, ``qmpc sweep --config``."""

import dataclasses

import pytest

from drake_qmpc.cli import main
from drake_qmpc.errors import ConfigError
from drake_qmpc.studies.robustness import (
    COLUMNS,
    SweepConfig,
    make_specs,
    plan_of,
    run_spec,
    summarize,
    write_summary,
)
from drake_qmpc.studies.rows import read_rows, run_sweep, scenario_of
from tests.conftest import requires_robots_extra
from tests.studies.conftest import InProcess


def tiny_config():
    return SweepConfig(controllers=["proposed"], modes=["standing"], duration=0.6,
                       push_directions=["forward", "lateral"], push_impulses=[3.0],
                       push_start=0.2, payloads=[], frictions=[], noise_seeds=[1])


def test_specs_are_stable_and_unique():
    specs = make_specs(SweepConfig())
    ids = [s["run_id"] for s in specs]
    assert len(ids) == len(set(ids))
    assert ids == [s["run_id"] for s in make_specs(SweepConfig())]
    assert {s["condition"] for s in specs} >= {"nominal", "push_forward", "push_lateral",
                                               "payload", "friction", "noise"}
    with pytest.raises(ConfigError, match="controller"):
        make_specs(SweepConfig(controllers=["nope"]))


@requires_robots_extra  # make_specs loads go1's URDF
def test_a_sweep_config_file_is_checked_as_a_scenario_is(tmp_path):
    from drake_qmpc.studies.robustness import load_sweep_config

    path = tmp_path / "sweep.yaml"
    path.write_text("duration: 1.0\nmodes: [standing]\n")
    assert load_sweep_config(path).duration == 1.0
    for text, expected in [("duration: 1.0\nduration: 2.0\n", "duration: duplicate key"),
                           ("durations: 1.0\n", r"durations: unknown key \(known: robot, "),
                           ("modes: standing\n", "modes: expected a list of strings")]:
        path.write_text(text)
        with pytest.raises(ConfigError, match=f"^{path}: {expected}"):
            load_sweep_config(path)


def test_the_robot_is_part_of_every_spec_and_its_id(make_robot):
    table1 = make_specs(tiny_config())
    other = str(make_robot())  # a robot by path (no extra needed)
    others = make_specs(dataclasses.replace(tiny_config(), robot=other))
    assert {s["robot"] for s in table1} == {"table1"} and {s["robot"] for s in others} == {other}
    assert not {s["run_id"] for s in table1} & {s["run_id"] for s in others}
    assert [dict(s, robot="table1", run_id="") for s in others] == \
        [dict(s, run_id="") for s in table1]
    with pytest.raises(ConfigError, match=r"sweep\.robot: unknown robot 'go7'; known: "):
        make_specs(SweepConfig(robot="go7"))


def test_a_real_robot_without_the_extra_is_a_config_error(monkeypatch):
    import importlib.metadata

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    from drake_qmpc.robots import spec

    monkeypatch.setattr(spec, "distribution", missing)
    with pytest.raises(ConfigError, match=r"sweep\.robot: .*pip install -e '\.\[robots\]'"):
        make_specs(SweepConfig(robot="go1"))


@requires_robots_extra
def test_a_go1_run_uses_go1():
    cfg = dataclasses.replace(tiny_config(), robot="go1", duration=0.3, push_directions=[],
                              noise_seeds=[])
    (spec,) = make_specs(cfg)
    assert scenario_of(plan_of(spec)).robot == "go1"
    row = run_spec(spec)
    assert row["robot"] == "go1" and row["error"] == "" and row["fell"] is False


def test_sweep_writes_rows_summary_and_resumes(tmp_path):
    specs = make_specs(tiny_config())
    assert len(specs) == 4
    ex = InProcess()
    rows = run_sweep(specs, tmp_path, row=run_spec, columns=COLUMNS, executor=ex)
    assert ex.submitted == 4 and len(rows) == 4
    assert all(r["error"] == "" for r in rows), rows
    assert all(r["fell"] == "False" for r in rows)
    assert all(r["robot"] == "table1" for r in rows)
    summary = write_summary(rows, tmp_path)
    assert (tmp_path / "summary.json").is_file() and (tmp_path / "summary.md").is_file()
    nominal = next(c for c in summary["conditions"] if c["condition"] == "nominal")
    assert nominal["survival_rate"] == 1.0
    assert summary["push_impulse"]["table1/proposed/standing/forward"]["max_survived_Ns"] == 3.0
    # Resume: nothing left to run.
    ex2 = InProcess()
    rows2 = run_sweep(specs, tmp_path, row=run_spec, columns=COLUMNS, executor=ex2)
    assert ex2.submitted == 0 and len(rows2) == 4
    assert len(read_rows(tmp_path / "runs.csv")) == 4
    # A runs.csv of other columns (an older version's) is not appended to.
    old = tmp_path / "old"
    old.mkdir()
    (old / "runs.csv").write_text("run_id,controller\nabc,proposed\n")
    with pytest.raises(ConfigError, match="columns"):
        run_sweep(specs, old, row=run_spec, columns=COLUMNS, executor=InProcess())


def test_a_fall_is_a_row_not_a_crash():
    spec = make_specs(SweepConfig(controllers=["convex"], modes=["standing"], duration=1.5,
                                  push_directions=["lateral"], push_impulses=[60.0],
                                  push_start=0.2, push_duration=0.2, payloads=[],
                                  frictions=[], noise_seeds=[]))[1]
    row = run_spec(spec)
    assert row["error"] == "" and row["fell"] is True
    s = summarize([{**row, "fell": str(row["fell"])}])
    assert s["push_impulse"]["table1/convex/standing/lateral"]["min_failed_Ns"] == 60.0


def test_cli_sweep_runs_a_config_and_rejects_bad_input(tmp_path, capsys):
    cfg = tmp_path / "sweep.yaml"
    cfg.write_text("controllers: [convex]\nmodes: [standing]\nduration: 0.4\n"
                   "push_impulses: []\npayloads: []\nfrictions: []\nnoise_seeds: []\n")
    out = tmp_path / "out"
    assert main(["sweep", "--config", str(cfg), "--out", str(out), "--jobs", "1"]) == 0
    assert len(read_rows(out / "runs.csv")) == 1
    assert (out / "summary.md").is_file()
    capsys.readouterr()
    assert main(["sweep", "--config", str(cfg), "--out", str(out), "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err
    cfg.write_text("controlers: [convex]\n")
    assert main(["sweep", "--config", str(cfg), "--out", str(out)]) == 2
    assert "controlers" in capsys.readouterr().err
    cfg.write_text("controllers: [convex]\n")
    assert main(["sweep", "--config", str(cfg), "--robot", "go7", "--out", str(out)]) == 2
    assert "sweep.robot: unknown robot 'go7'" in capsys.readouterr().err
