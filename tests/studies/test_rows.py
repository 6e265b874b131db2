"""The one ``spec -> row`` of every study: the scenario of a plan, a row that means the same
thing in every study, a crash as a row."""

import dataclasses

import pytest

from drake_qmpc.errors import ConfigError
from drake_qmpc.studies import grid, robustness
from drake_qmpc.studies.rows import RESULT_KEYS, RunPlan, run_id, run_row, scenario_of


def test_a_plan_sets_its_fields_around_the_variant_then_duration_perturbation_and_check():
    seen = []

    def perturb(sc):
        seen.append((sc.mpc.horizon, sc.mpc.w_theta, sc.duration))
        return dataclasses.replace(sc, mpc=dataclasses.replace(sc.mpc, horizon=0))

    plan = RunPlan(scenario="stand", controller="mit", duration=0.7, perturb=perturb,
                   fields={"mpc.horizon": 7, "mpc.variants.mit.w_theta": [1.0, 2.0, 3.0]})
    sc = scenario_of(dataclasses.replace(plan, perturb=None))
    assert (sc.mpc.variant, sc.mpc.horizon, sc.mpc.w_theta, sc.duration) == \
        ("mit", 7, [1.0, 2.0, 3.0], 0.7)
    assert scenario_of(plan).mpc.horizon == 0  # unchecked: the perturbation is the last word
    assert seen == [(7, [1.0, 2.0, 3.0], 0.7)]
    with pytest.raises(ConfigError, match=r"^point 9: mpc.horizon must be a positive integer"):
        scenario_of(dataclasses.replace(plan, check="point 9"))


def test_a_row_means_the_same_in_every_study():
    # The robustness sweep's nominal standing run is the stand scenario as a grid runs it.
    cfg = robustness.SweepConfig(controllers=["proposed"], modes=["standing"], duration=0.3,
                                 push_directions=[], payloads=[], frictions=[],
                                 noise_seeds=[])
    (nominal,) = robustness.make_specs(cfg)
    (point,) = grid.make_grid_specs("stand", {}, duration=0.3)
    a, b = robustness.run_spec(nominal), grid.run_spec(point)
    assert a["error"] == b["error"] == "" and a["fell"] is b["fell"] is False
    shared = set(robustness.COLUMNS) & set(grid.COLUMNS) - {"run_id", "wall_time_s"}
    assert {"err_x_max", "err_yaw_max", "err_y_mean", "mpc_fallbacks"} <= shared
    assert {k: a[k] for k in shared} == {k: b[k] for k in shared}
    assert set(robustness.COLUMNS[robustness.COLUMNS.index("fell"):]) <= set(RESULT_KEYS)
    assert set(grid.COLUMNS[grid.COLUMNS.index("duration_s"):]) <= set(RESULT_KEYS)


def test_a_crashed_run_is_a_row_naming_its_error():
    row = run_row({"scenario": "nosuch"}, lambda spec: RunPlan(spec["scenario"], "proposed"))
    assert list(row) == ["fell", "error", "wall_time_s"] and row["fell"] == ""
    assert row["error"].startswith("ConfigError: unknown scenario 'nosuch'")
    row = run_row({}, lambda spec: RunPlan(spec["scenario"], "proposed"))
    assert row["error"] == "KeyError: 'scenario'"


def test_a_run_id_is_the_hash_of_its_spec_without_the_id():
    spec = {"a": 1, "b": [2, 3]}
    assert run_id(spec) == run_id({**spec, "run_id": "x"}) == run_id({"b": [2, 3], "a": 1})
    assert run_id(spec) != run_id({**spec, "a": 2}) and len(run_id(spec)) == 12
