"""``qmpc bench`` smoke run: a few instances, to keep the command working.

A benchmark is not a test: nothing here looks at a timing.
"""

import json
import math

import pytest

from drake_qmpc.cli import main
from tests.conftest import requires_robots_extra

MPC_KEYS = {"variant", "backend", "horizon", "n_vars", "n_constraints", "median_ms", "p99_ms",
            "max_ms", "prediction_ms_median", "assembly_ms_median", "build_ms_median",
            "solve_ms_median", "port_ms_median", "max_force_err_N"}
SIM_KEYS = {"scenario", "variant", "backend", "sim_s", "wall_s", "rtf", "fell"}


def test_tiny_bench_prints_json_rows(capsys):
    code = main(["bench", "--json", "--instances", "4", "--horizons", "5", "--backends", "osqp",
                       "--variants", "proposed", "--sequences", "trot",
                       "--sim-scenarios", "stand", "--sim-duration", "0.1"])
    assert code == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    mpc = [r for r in rows if r["kind"] == "mpc"]
    sim = [r for r in rows if r["kind"] == "sim"]
    plant = [r for r in rows if r["kind"] == "plant"]
    assert len(mpc) == 1 and len(sim) == 1 and len(plant) == 1
    assert plant[0]["scenario"] == "bare_plant" and plant[0]["rtf"] > 0
    row = mpc[0]
    assert MPC_KEYS <= row.keys()
    assert (row["variant"], row["backend"], row["horizon"]) == ("proposed", "osqp", 5)
    assert row["instances"] == 4 and row["ref_samples"] == 4 and row["fallbacks"] == 0
    # The trot sequence starts after the standing start: two feet down, 3 forces each.
    assert row["n_vars"] % 3 == 0 and 6 * 5 <= row["n_vars"] <= 12 * 5
    assert row["n_constraints"] == 2 * row["n_vars"]
    assert row["max_force_err_N"] < 1.0
    assert all(math.isfinite(row[k]) and row[k] > 0 for k in (
        "median_ms", "max_ms", "prediction_ms_median", "assembly_ms_median", "solve_ms_median",
        "port_ms_median"))
    assert row["prediction_ms_median"] + row["assembly_ms_median"] == \
        pytest.approx(row["build_ms_median"], rel=0.5)
    assert SIM_KEYS <= sim[0].keys()
    assert sim[0]["scenario"] == "stand" and sim[0]["sim_s"] > 0 and not sim[0]["fell"]
    assert sim[0]["robot"] == "table1" and plant[0]["robot"] == "table1"
    # Timed interleaved with the bare plant: both advanced over the same turns.
    assert sim[0]["bare_rtf"] > 0
    assert sim[0]["bare_ratio"] == pytest.approx(sim[0]["rtf"] / sim[0]["bare_rtf"])
    assert row["robot"] == "table1"


@requires_robots_extra
def test_sim_robots_time_each_scenario_on_each_robot(capsys):
    code = main(["bench", "--json", "--sequences", "", "--variants", "convex",
                       "--sim-robots", "table1,go1", "--sim-scenarios", "stand",
                       "--sim-duration", "0.05"])
    assert code == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [(r["kind"], r["robot"]) for r in rows] == [
        ("plant", "table1"), ("plant", "go1"), ("sim", "table1"), ("sim", "go1")]
    assert all(r["rtf"] > 0 and not r["fell"] for r in rows)
    assert all(r["scenario"] == "stand" and r["mpc_median_ms"] > 0 for r in rows[2:])


def test_table_output_and_bad_options(capsys, monkeypatch):
    assert main(["bench", "--instances", "2", "--horizons", "5", "--backends", "osqp",
                       "--variants", "convex", "--sequences", "stand",
                       "--sim-scenarios", ""]) == 0
    out = capsys.readouterr().out
    assert "med ms" in out and "stand  table1    convex    osqp" in out
    assert main(["bench", "--backends", "gurobi"]) == 2
    assert "backend" in capsys.readouterr().err
    assert main(["bench", "--instances", "0"]) == 2
    assert main(["bench", "--sequences", "gallop", "--sim-scenarios", ""]) == 2
    assert "gallop" in capsys.readouterr().err
    # An optional backend that is not installed: one clear line, exit code 2.
    from drake_qmpc.core import qp_backends

    monkeypatch.setitem(qp_backends._REQUIRES, "daqp", "no_such_package_xyz")
    assert main(["bench", "--backends", "daqp", "--sim-scenarios", ""]) == 2
    assert "drake_qmpc[fast]" in capsys.readouterr().err
    # Robots: an unknown one, and a real one without the robots extra, before any row.
    assert main(["bench", "--sequences", "", "--sim-robots", "table1,go7"]) == 2
    err = capsys.readouterr()
    assert "unknown robot 'go7'" in err.err and "known:" in err.err and err.out == ""
    assert main(["bench", "--sequences", "", "--sim-robots", ""]) == 2
    assert "--sim-robots" in capsys.readouterr().err
    import importlib.metadata

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    from drake_qmpc.robots import spec

    monkeypatch.setattr(spec, "distribution", missing)
    assert main(["bench", "--sequences", "", "--sim-robots", "table1,go1"]) == 2
    err = capsys.readouterr()
    lines = err.err.strip().splitlines()
    assert len(lines) == 1 and "pip install -e '.[robots]'" in lines[0] and err.out == ""
    assert main(["bench", "--sequences", "trot", "--robot", "a1", "--sim-scenarios", ""]) == 2
    assert "pip install -e '.[robots]'" in capsys.readouterr().err


def test_qmpc_bench_help_and_a_bad_option(capsys):
    assert main(["bench", "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: qmpc bench [-h] [--json]") and "--sim-estimators" in out
    assert main(["bench", "--instancez", "3"]) == 2
    assert capsys.readouterr().err == "qmpc bench: error: unrecognized arguments: --instancez 3\n"
    assert main(["bench", "--horizons", "5,x"]) == 2
    assert "qmpc bench: error: argument --horizons: invalid parse value: '5,x'" in \
        capsys.readouterr().err


def test_qmpc_bench_passes_its_options_through(capsys):
    assert main(["bench", "--json", "--instances", "2", "--horizons", "5", "--backends",
                 "osqp", "--variants", "proposed", "--sequences", "stand",
                 "--sim-scenarios", ""]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(rows) == 1 and rows[0]["kind"] == "mpc"
    assert main(["bench", "--instances", "0"]) == 2
