"""The grid sweep: a grid point's fields hold for the run, a row of a grid, and bad input to
``qmpc sweep --scenario S --grid ...`` exits 2 naming the field."""

import json

import pytest

from drake_qmpc.cli import main
from drake_qmpc.errors import ConfigError
from drake_qmpc.studies.grid import (
    COLUMNS,
    load_grid_file,
    make_grid_specs,
    parse_grid_option,
    plan_of,
    summarize,
)
from drake_qmpc.studies.grid import run_spec as run_grid_spec
from drake_qmpc.studies.rows import run_sweep, scenario_of
from tests.studies.conftest import InProcess


def test_a_weights_overlay_goes_under_every_grid_run_and_into_its_id():
    overlay = {"mpc": {"variants": {"convex": {"w_theta": [25.0, 25.0, 1000.0]}}}}
    plain = make_grid_specs("stand", {"mpc.horizon": [5]}, controllers=("convex",))
    tuned = make_grid_specs("stand", {"mpc.horizon": [5]}, controllers=("convex",),
                            weights=overlay)
    assert plain[0]["run_id"] != tuned[0]["run_id"]
    assert scenario_of(plan_of(tuned[0])).mpc.w_theta == [25.0, 25.0, 1000.0]
    assert scenario_of(plan_of(plain[0])).mpc.w_theta != [25.0, 25.0, 1000.0]
    assert scenario_of(plan_of(tuned[0])).mpc.horizon == 5


def test_a_field_under_variants_holds_whatever_the_variants_own_set_says():
    # stand.yaml sets mpc.variants.mit.w_theta; the grid's value wins for the mit run.
    (spec,) = make_grid_specs("stand", {"mpc.variants.mit.w_theta": [[1.0, 2.0, 3.0]]},
                              controllers=("mit",), noise_seeds=(4,), duration=0.5)
    sc = scenario_of(plan_of(spec))
    assert sc.mpc.w_theta == [1.0, 2.0, 3.0]
    assert sc.duration == 0.5 and sc.sensor_noise.seed == 4


def test_a_grid_run_writes_its_point_and_results(tmp_path):
    specs = make_grid_specs("stand", {"mpc.horizon": [5]}, duration=0.2)
    rows = run_sweep(specs, tmp_path, row=run_grid_spec, columns=COLUMNS,
                     executor=InProcess())
    (row,) = rows
    assert row["error"] == "" and row["fell"] == "False", row
    assert json.loads(row["point"]) == {"mpc.horizon": 5}
    assert (row["scenario"], row["robot"], row["controller"], row["duration_s"]) == \
        ("stand", "table1", "proposed", "0.2")
    assert all(float(row[f"err_{k}_{s}"]) >= 0 for k in ("x", "yaw") for s in ("max", "mean"))
    (point,) = summarize(rows)["points"]
    assert point["point"] == {"mpc.horizon": 5} and point["runs"] == 1 and point["falls"] == 0


def test_grid_options_and_files_are_checked(tmp_path):
    assert parse_grid_option("mpc.horizon=[5, 10]") == ("mpc.horizon", [5, 10])
    with pytest.raises(ConfigError, match="expected a non-empty list"):
        parse_grid_option("mpc.horizon=5")
    path = tmp_path / "grid.yaml"
    path.write_text("mpc.horizon: [5]\ngait.duty_factor: 0.5\n")
    with pytest.raises(ConfigError, match="gait.duty_factor: expected a non-empty list"):
        load_grid_file(path)
    path.write_text("mpc.horizon: [5]\nmpc.horizon: [10]\n")
    with pytest.raises(ConfigError, match=f"^{path}: mpc.horizon: duplicate key"):
        load_grid_file(path)


@pytest.mark.parametrize("argv, message", [
    (["--scenario", "stand", "--grid", "mpc.horizonn=[1]"], "grid: mpc.horizonn: unknown key"),
    (["--scenario", "stand", "--grid", "mpc.horizon=[ten]"],
     "grid: mpc.horizon: expected an integer, got 'ten'"),
    (["--scenario", "stand", "--grid", "mpc.horizon=[0]"],
     "mpc.horizon must be a positive integer"),
    (["--scenario", "stand", "--grid", "mpc.horizon"], "expected FIELD=[VALUE, ...]"),
    (["--grid", "mpc.horizon=[5]"], "need --scenario"),
    (["--scenario", "stand", "--engine", "spark"], "--engine: unknown engine 'spark'"),
])
def test_bad_input_exits_2_naming_the_field(argv, message, tmp_path, capsys):
    assert main(["sweep", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "out" / "runs.csv").exists()
