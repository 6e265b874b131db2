"""A sweep of a few short runs writes its rows and summary, and resumes."""

from concurrent.futures import Executor, Future

import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.sweep import (
    SweepConfig,
    make_specs,
    read_rows,
    run_spec,
    run_sweep,
    summarize,
    write_summary,
)


class CountingExecutor(Executor):
    """Runs in-process and counts what it was given (stands in for Ray/Dask)."""

    def __init__(self):
        self.submitted = 0

    def submit(self, fn, *args, **kwargs):
        self.submitted += 1
        fut = Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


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
        make_specs(SweepConfig(controllers=["mit"]))


def test_sweep_writes_rows_summary_and_resumes(tmp_path):
    specs = make_specs(tiny_config())
    assert len(specs) == 4
    ex = CountingExecutor()
    rows = run_sweep(specs, tmp_path, executor=ex)
    assert ex.submitted == 4 and len(rows) == 4
    assert all(r["error"] == "" for r in rows), rows
    assert all(r["fell"] == "False" for r in rows)
    summary = write_summary(rows, tmp_path)
    assert (tmp_path / "summary.json").is_file() and (tmp_path / "summary.md").is_file()
    nominal = [c for c in summary["conditions"] if c["condition"] == "nominal"][0]
    assert nominal["survival_rate"] == 1.0
    assert summary["push_impulse"]["proposed/standing/forward"]["max_survived_Ns"] == 3.0
    # Resume: nothing left to run.
    ex2 = CountingExecutor()
    rows2 = run_sweep(specs, tmp_path, executor=ex2)
    assert ex2.submitted == 0 and len(rows2) == 4
    assert len(read_rows(tmp_path / "runs.csv")) == 4


def test_a_fall_is_a_row_not_a_crash():
    spec = make_specs(SweepConfig(controllers=["convex"], modes=["standing"], duration=1.5,
                                  push_directions=["lateral"], push_impulses=[60.0],
                                  push_start=0.2, push_duration=0.2, payloads=[],
                                  frictions=[], noise_seeds=[]))[1]
    row = run_spec(spec)
    assert row["error"] == "" and row["fell"] is True
    s = summarize([{**row, "fell": str(row["fell"])}])
    assert s["push_impulse"]["convex/standing/lateral"]["min_failed_Ns"] == 60.0


def test_cli_sweep_runs_a_config_and_rejects_bad_input(tmp_path, capsys):
    from drake_qmpc.cli import main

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
