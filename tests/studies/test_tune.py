"""``qmpc tune``: a tune on Ray, its resume, its best.yaml; the objective; an evaluation that
crashes; bad input exits 2 naming the option.

Tests that run a study need Optuna (the cluster extra) and skip without it; runs are 0.25 s
long.
"""

import sys

import pytest
import yaml

from drake_qmpc.cli import main
from drake_qmpc.errors import ConfigError
from drake_qmpc.studies.tune import (
    FALL_PENALTY,
    PARAMETERS,
    SPACES,
    START_SETS,
    TuneConfig,
    convergence,
    evaluate,
    open_study,
    overlay_of,
    run_tune,
    score,
)
from tests.studies.conftest import InProcess

SHORT = 0.25
CLUSTER = "the cluster extra: pip install -e '.[cluster]'"


def test_a_tune_of_4_trials_on_ray_writes_a_best_yaml_that_qmpc_run_reads(ray_engine,
                                                                          tmp_path):
    pytest.importorskip("optuna", reason=CLUSTER)
    cfg = TuneConfig(scenario="stand", controller="convex", trials=4, seeds=1,
                     duration=SHORT)
    summary = run_tune(cfg, tmp_path, executor=ray_engine)
    assert summary["trials_complete"] == 4
    for name in ("best.yaml", "trials.csv", "study.json", "history.png", "importance.png",
                 "study.db"):
        assert (tmp_path / name).is_file(), name
    best = yaml.safe_load((tmp_path / "best.yaml").read_text())
    assert best == overlay_of(summary["best_params"], "convex")
    assert set(best["mpc"]["variants"]["convex"]) == {"w_p", "w_pdot", "w_theta", "w_omega"}
    # The first trial is the start set (MIT's proportions), the same for every variant.
    assert best["mpc"]["variants"]["convex"]["w_p"] != [None, None, None]
    assert summary["best_value"] <= min(summary["start_set_values"])
    assert [r["seed"] for r in summary["best_runs"]] == [0]
    assert not any(r["error"] for r in summary["best_runs"])


def test_a_stopped_tune_resumes_without_losing_a_trial(tmp_path):
    pytest.importorskip("optuna", reason=CLUSTER)
    cfg = TuneConfig(scenario="stand", controller="proposed", trials=2, seeds=1,
                     duration=SHORT)
    engine = InProcess()
    summary = run_tune(cfg, tmp_path, executor=engine)
    assert engine.submitted == 2
    # The session's throughput: its 2 runs, their wall time, runs per hour.
    rate = summary["throughput"]
    assert rate["runs"] == 2 and rate["wall_s"] > 0
    assert rate["runs_per_hour"] == pytest.approx(3600 * 2 / rate["wall_s"], rel=0.01)
    # A tune stopped with a trial in flight leaves it RUNNING in the storage.
    study = open_study(cfg, tmp_path)
    orphan = study.ask()
    lost = {n: orphan.suggest_float(n, *PARAMETERS[n][3:5], log=True) for n in SPACES["weights"]}
    cfg3 = TuneConfig(**{**cfg.__dict__, "trials": 3})
    summary = run_tune(cfg3, tmp_path, executor=engine)
    assert summary["trials_complete"] == 3 and engine.submitted == 3
    study = open_study(cfg3, tmp_path)
    states = {t.number: t.state.name for t in study.trials}
    assert states[orphan.number] == "FAIL"
    requeued = [t for t in study.trials if t.user_attrs.get("requeued_from") == orphan.number]
    assert len(requeued) == 1 and requeued[0].state.name == "COMPLETE"
    assert requeued[0].params == pytest.approx(lost)
    # Resuming a finished study runs nothing; a smaller budget reads its first trials.
    assert run_tune(cfg3, tmp_path, executor=engine)["throughput"]["runs_per_hour"] is None
    assert engine.submitted == 3
    first2 = run_tune(TuneConfig(**cfg.__dict__), tmp_path, executor=engine)
    assert first2["trials_complete"] == 2 and first2["best_trial"] in (0, 1)
    assert engine.submitted == 3
    with pytest.raises(ConfigError, match="--seeds: the study"):
        run_tune(TuneConfig(**{**cfg3.__dict__, "seeds": 2}), tmp_path, executor=engine)


def test_the_score_is_the_papers_figure_normalized_and_a_fall_is_worse_than_any_run():
    figure = (("x", "mean", 0.1), ("pitch", "max", 0.13))
    errors = {"x": {"max": 0.3, "mean": 0.05}, "pitch": {"max": 0.26, "mean": 0.1}}
    assert score(errors, figure, False, 5.0, 5.0) == pytest.approx((0.5 + 2.0) / 2)
    assert score(errors, figure, True, 1.0, 5.0) > score(errors, figure, True, 4.0, 5.0) > 100


def test_convergence_is_the_best_values_move_over_the_last_third():
    # Best 4 after trial 4 of 6 (2/3), 3 at the end: improved by 25 % over the last third.
    c = convergence([9.0, 5.0, 6.0, 4.0, 3.0, 8.0])
    assert c["running_best"] == [9.0, 5.0, 5.0, 4.0, 3.0, 3.0]
    assert c["best_at_two_thirds"] == 4.0
    assert c["last_third_improvement"] == pytest.approx(0.25)
    assert convergence([2.0, 1.0, 1.0])["last_third_improvement"] == 0.0
    assert convergence([1.0])["last_third_improvement"] is None


def test_every_variant_starts_from_the_same_set_tuned_on_none():
    # MIT's proportions (Q x 100), not the set hand-tuned on the proposed model.
    (start,) = START_SETS
    assert start["theta_yaw"] == 1000.0 and start["p_z"] == 5000.0


def test_an_evaluation_that_crashes_scores_as_the_worst_fall():
    row = evaluate({"scenario": "nosuch", "controller": "proposed", "params": {}, "seed": 1,
                    "trial": 7})
    assert list(row) == ["trial", "seed", "error", "fell", "sim_time_s", "value", "errors",
                         "wall_time_s"]
    assert (row["trial"], row["seed"], row["fell"], row["sim_time_s"], row["errors"]) == \
        (7, 1, True, 0.0, {})
    assert row["value"] == 2 * FALL_PENALTY and "unknown scenario 'nosuch'" in row["error"]


@pytest.mark.parametrize("argv, message", [
    (["--controller", "nope", "--trials", "1"], "--controller: unknown variant 'nope'"),
    (["--trials", "0"], "--trials must be >= 1, got 0"),
    (["--space", "gains"], "--space: unknown space"),
    (["--engine", "spark", "--trials", "1"], "--engine: unknown engine 'spark'"),
])
def test_bad_input_exits_2_naming_the_option(argv, message, tmp_path, capsys):
    if "--engine" in argv:  # checked by run_tune, which needs Optuna
        pytest.importorskip("optuna", reason=CLUSTER)
    assert main(["tune", "stand", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists()


def test_tune_without_optuna_is_one_line(tmp_path, capsys, monkeypatch):
    """Without the cluster extra, `qmpc tune` says how to install it (exit 2, no traceback)."""
    monkeypatch.setitem(sys.modules, "optuna", None)  # import optuna raises ImportError
    monkeypatch.setitem(sys.modules, "optuna.trial", None)
    assert main(["tune", "stand", "--controller", "proposed", "--trials", "1",
                 "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install -e '.[cluster]'" in err[0]


def test_the_driver_waits_for_a_trials_last_seed_instead_of_spinning(tmp_path, monkeypatch):
    pytest.importorskip("optuna", reason=CLUSTER)
    import time
    from concurrent.futures import ThreadPoolExecutor

    from drake_qmpc.studies import tune

    def fake_evaluate(spec):  # seed 0 at once, seed 1 after 0.3 s
        time.sleep(0.3 * spec["seed"])
        return {"trial": spec["trial"], "seed": spec["seed"], "error": "", "fell": False,
                "sim_time_s": 1.0, "value": 1.0, "errors": {}, "wall_time_s": 0.0}

    calls = []
    real_wait = tune.wait
    monkeypatch.setattr(tune, "evaluate", fake_evaluate)
    monkeypatch.setattr(tune, "wait", lambda fs, **kw: calls.append(len(fs)) or
                        real_wait(fs, **kw))
    cfg = TuneConfig(scenario="stand", controller="proposed", trials=1, seeds=2, duration=SHORT)
    with ThreadPoolExecutor(2) as pool:
        run_tune(cfg, tmp_path, executor=pool)
    assert len(calls) <= 3, f"the driver polled {len(calls)} times"


def test_a_study_scored_by_another_objective_is_not_resumed(tmp_path):
    pytest.importorskip("optuna", reason=CLUSTER)
    cfg = TuneConfig(scenario="stand", controller="proposed", trials=1, seeds=1, duration=SHORT)
    study = open_study(cfg, tmp_path)
    study.set_user_attr("objective", 1)  # as the studies before the friction and payload
    with pytest.raises(ConfigError, match="scored by objective version 1"):
        open_study(cfg, tmp_path)


def test_the_tuning_draws_the_comparisons_kind_of_perturbation_on_other_seeds():
    from drake_qmpc.scenario import load_scenario
    from drake_qmpc.studies.compare import draw as evaluation_draw
    from drake_qmpc.studies.tune import perturbed

    sc = load_scenario("stand")
    a = perturbed(sc, 0, 3.0)
    assert a.payload.mass > 0 and a.terrain.friction != sc.terrain.friction
    assert len(a.pushes) == len(sc.pushes) + 1 and a.sensor_noise.seed == 1000
    assert evaluation_draw(0, 13.16, 3.0)["noise_seed"] == 10_000
