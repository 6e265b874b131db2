"""The engines (local processes, Ray) give the same rows; `qmpc tune` on Ray, its resume,
its best.yaml; bad input to sweep and tune exits 2 naming the option or field.

One local 2-CPU Ray serves the whole module (starting Ray is slow); runs are 0.3 s long.
"""

import json
import subprocess
import sys
from concurrent.futures import Executor, Future

import pytest

pytest.importorskip("optuna", reason="the cluster extra: pip install -e '.[cluster]'")
pytest.importorskip("ray", reason="the cluster extra: pip install -e '.[cluster]'")

import yaml  # noqa: E402

from drake_qmpc.cli import main  # noqa: E402
from drake_qmpc.engines import RayExecutor, make_engine  # noqa: E402
from drake_qmpc.errors import ConfigError  # noqa: E402
from drake_qmpc.sweep import make_grid_specs, run_sweep  # noqa: E402
from drake_qmpc.tune import (  # noqa: E402
    PARAMETERS,
    SPACES,
    TuneConfig,
    open_study,
    overlay_of,
    run_tune,
    score,
)

SHORT = 0.25


class InProcess(Executor):
    """Runs each task at once in this process and counts them."""

    def __init__(self):
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        fut = Future()
        fut.set_result(fn(*args, **kwargs))
        return fut


@pytest.fixture(scope="module")
def ray_engine():
    engine = RayExecutor(num_cpus=2)
    yield engine
    engine.shutdown()


def _grid_specs():
    return make_grid_specs("stand", {"mpc.horizon": [5, 10], "mpc.w_theta": [[200, 200, 100]]},
                           controllers=("proposed",), duration=SHORT, noise_seeds=(3,))


def _without_wall_time(rows):
    return sorted(({k: v for k, v in r.items() if k != "wall_time_s"} for r in rows),
                  key=lambda r: r["run_id"])


def test_a_sweep_on_ray_and_on_the_local_pool_gives_the_same_rows(ray_engine, tmp_path):
    specs = _grid_specs()
    assert len(specs) == 2 and len({s["run_id"] for s in specs}) == 2
    on_ray = run_sweep(specs, tmp_path / "ray", executor=ray_engine)
    pool = make_engine("local", jobs=2)
    try:
        local = run_sweep(specs, tmp_path / "local", executor=pool)
    finally:
        pool.shutdown()
    assert {r["run_id"] for r in on_ray} == {s["run_id"] for s in specs}
    assert not any(r["error"] for r in on_ray), [r["error"] for r in on_ray]
    assert _without_wall_time(on_ray) == _without_wall_time(local)
    # The grid point is in the row and does change the run (horizon 5 vs 10).
    by_point = {(r["controller"], json.loads(r["point"])["mpc.horizon"]): r for r in on_ray}
    assert by_point[("proposed", 5)]["err_z_max"] != by_point[("proposed", 10)]["err_z_max"]


def test_a_tune_of_4_trials_on_ray_writes_a_best_yaml_that_qmpc_run_reads(ray_engine,
                                                                          tmp_path):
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
    # The first trial is the shared weights, the same for every variant.
    assert best["mpc"]["variants"]["convex"]["w_p"] != [None, None, None]
    assert summary["best_value"] <= min(summary["seed_set_values"])
    assert [r["seed"] for r in summary["best_runs"]] == [0]
    assert not any(r["error"] for r in summary["best_runs"])


def test_a_stopped_tune_resumes_without_losing_a_trial(tmp_path):
    cfg = TuneConfig(scenario="stand", controller="proposed", trials=2, seeds=1,
                     duration=SHORT)
    engine = InProcess()
    run_tune(cfg, tmp_path, executor=engine)
    assert engine.submitted == 2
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
    run_tune(cfg3, tmp_path, executor=engine)
    assert engine.submitted == 3
    first2 = run_tune(TuneConfig(**{**cfg.__dict__}), tmp_path, executor=engine)
    assert first2["trials_complete"] == 2 and first2["best_trial"] in (0, 1)
    assert engine.submitted == 3
    with pytest.raises(ConfigError, match="--seeds: the study"):
        run_tune(TuneConfig(**{**cfg3.__dict__, "seeds": 2}), tmp_path, executor=engine)


def test_the_score_is_the_papers_figure_normalized_and_a_fall_is_worse_than_any_run():
    figure = (("x", "mean", 0.1), ("pitch", "max", 0.13))
    errors = {"x": {"max": 0.3, "mean": 0.05}, "pitch": {"max": 0.26, "mean": 0.1}}
    assert score(errors, figure, False, 5.0, 5.0) == pytest.approx((0.5 + 2.0) / 2)
    assert score(errors, figure, True, 1.0, 5.0) > score(errors, figure, True, 4.0, 5.0) > 100


@pytest.mark.parametrize("argv, message", [
    (["tune", "stand", "--controller", "nope", "--trials", "1", "--out", "{tmp}"],
     "--controller: unknown variant 'nope'"),
    (["tune", "stand", "--trials", "0", "--out", "{tmp}"], "--trials must be >= 1, got 0"),
    (["tune", "stand", "--space", "gains", "--out", "{tmp}"], "--space: unknown space"),
    (["tune", "stand", "--engine", "spark", "--trials", "1", "--out", "{tmp}"],
     "--engine: unknown engine 'spark'"),
    (["sweep", "--scenario", "stand", "--grid", "mpc.horizonn=[1]", "--out", "{tmp}"],
     "grid: mpc.horizonn: unknown key"),
    (["sweep", "--scenario", "stand", "--grid", "mpc.horizon=[ten]", "--out", "{tmp}"],
     "grid: mpc.horizon: expected an integer, got 'ten'"),
    (["sweep", "--scenario", "stand", "--grid", "mpc.horizon=[0]", "--out", "{tmp}"],
     "mpc.horizon must be a positive integer"),
    (["sweep", "--scenario", "stand", "--grid", "mpc.horizon", "--out", "{tmp}"],
     "expected FIELD=[VALUE, ...]"),
    (["sweep", "--grid", "mpc.horizon=[5]", "--out", "{tmp}"], "need --scenario"),
    (["sweep", "--scenario", "stand", "--engine", "spark", "--out", "{tmp}"],
     "--engine: unknown engine 'spark'"),
])
def test_bad_input_exits_2_naming_the_field(argv, message, tmp_path, capsys):
    argv = [a.replace("{tmp}", str(tmp_path / "out")) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "out" / "runs.csv").exists()


def test_an_unreachable_ray_address_exits_2(tmp_path):
    # A subprocess: this module's Ray session would be reused in-process.
    proc = subprocess.run(
        [sys.executable, "-m", "drake_qmpc.cli", "tune", "stand", "--trials", "1",
         "--duration", "0.3", "--engine", "ray", "--address", "127.0.0.1:1",
         "--out", str(tmp_path / "t")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "--address: no Ray cluster answers at 127.0.0.1:1" in proc.stderr


def test_a_weights_overlay_goes_under_every_grid_run_and_into_its_id():
    from drake_qmpc.sweep import grid_scenario

    overlay = {"mpc": {"variants": {"convex": {"w_theta": [25.0, 25.0, 1000.0]}}}}
    plain = make_grid_specs("stand", {"mpc.horizon": [5]}, controllers=("convex",))
    tuned = make_grid_specs("stand", {"mpc.horizon": [5]}, controllers=("convex",),
                            weights=overlay)
    assert plain[0]["run_id"] != tuned[0]["run_id"]
    assert grid_scenario(tuned[0]).mpc.w_theta == [25.0, 25.0, 1000.0]
    assert grid_scenario(plain[0]).mpc.w_theta != [25.0, 25.0, 1000.0]
    assert grid_scenario(tuned[0]).mpc.horizon == 5
