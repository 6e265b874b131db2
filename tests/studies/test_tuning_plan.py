"""qmpc tune-all's reading of its studies: the common budget, the overlays, bad input."""

import csv
import json

import pytest
import yaml

from drake_qmpc.errors import ConfigError
from drake_qmpc.studies.tuning_plan import collect, run_plan, study_dir


def _fake_study(out, robot, exp, variant, values):
    folder = study_dir(out, robot, exp, variant)
    folder.mkdir(parents=True)
    best = [min(values[:i + 1]) for i in range(len(values))]
    (folder / "study.json").write_text(json.dumps({
        "trials_complete": len(values), "seeds": 3, "best_params": {},
        "convergence": {"running_best": best}, "wall_s_total": 60.0, "runs_total": 9}))
    with (folder / "trials.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["number", "state", "value", "falls", "p_xy", "theta_yaw"])
        for i, v in enumerate(values):
            w.writerow([i, "COMPLETE", v, 0, 10.0 * (i + 1), 100.0 * (i + 1)])


def test_collect_reads_every_variant_at_the_common_budget(tmp_path):
    _fake_study(tmp_path, "table1", "trot_straight", "proposed", [3.0, 2.0, 1.0, 0.5])
    _fake_study(tmp_path, "table1", "trot_straight", "convex", [4.0, 1.5, 1.2])
    summary = collect(tmp_path, robots=["table1"], experiments=["trot_straight"],
                      variants=["proposed", "convex"])
    cell = summary["robots"]["table1"]["trot_straight"]
    assert cell["budget_trials"] == 3  # convex has 3: proposed is read at its first 3
    assert cell["variants"]["proposed"]["best_value"] == 1.0  # not 0.5 (trial 3)
    assert cell["variants"]["proposed"]["best_params"] == {"p_xy": 30.0, "theta_yaw": 300.0}
    overlay = yaml.safe_load((tmp_path / "table1" / "trot_straight.yaml").read_text())
    assert overlay["mpc"]["variants"]["convex"]["w_p"][:2] == [30.0, 30.0]  # its trial 2
    assert overlay["mpc"]["variants"]["proposed"]["w_theta"][2] == 300.0
    assert json.loads((tmp_path / "tuned.json").read_text()) == summary


def test_bad_picks_are_refused_naming_the_option(tmp_path):
    with pytest.raises(ConfigError, match="--experiments: unknown 'nosuch'"):
        run_plan(tmp_path, experiments=["nosuch"])
    with pytest.raises(ConfigError, match="--variants: unknown 'fast'"):
        run_plan(tmp_path, variants=["fast"])
