"""Tuning one controller on one experiment with Optuna (``qmpc tune``).

A trial is a set of MPC weights (and optionally the force weight and the swing and stance
gains), sampled on log scales by Optuna's TPE sampler (seeded, multivariate). Its
objective is the experiment's own figure of merit (:data:`FIGURES`): the tracking errors
the paper reports for that figure, of the TRUE state (:func:`drake_qmpc.run.metrics.
tracking_from_logs`, the one definition), each divided by the paper's value, averaged over
the axes; a fall scores :data:`FALL_PENALTY` plus the share of the run it missed. A trial is
scored on ``seeds`` seeded perturbations of the experiment (:func:`perturbed`: estimator
noise, a push, the ground's friction and a payload, as the comparison draws them on other
seeds) and the mean is its value, so a set
that only works on one noiseless run loses. An evaluation is a run of
:func:`drake_qmpc.studies.rows.run_row`, as a sweep's.

The study lives in Optuna RDB storage (SQLite ``DIR/study.db`` by default, or any
``--storage`` URL, e.g. PostgreSQL); ``--trials N`` is the study's total, so running the same
command again resumes it (and a study with more trials is read at the first N, so that
studies can be compared at one budget): trials left running by a stopped tune are re-queued
with their parameters (none is lost), and only the missing ones run. Only this process (the driver)
talks to the storage; evaluations are specs mapped by an engine
(:mod:`drake_qmpc.studies.engines`: local processes or Ray tasks), so SQLite is fine on a cluster.

The first trial of every fresh study is the same for every variant and tuned on none of them:
the MIT Cheetah's own proportions (``START_SETS``); the sampler's seed is the same for all, so
its first random trials are too. ``study.json`` records how far the best value still moved
over the last third of the trials (:func:`convergence`).

Writes ``DIR/best.yaml`` (a partial scenario, ``{mpc: {variants: {V: {...}}}}``, which
``qmpc run ... --weights DIR/best.yaml`` accepts), ``DIR/trials.csv``, ``DIR/history.png``,
``DIR/importance.png`` and ``DIR/study.json``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import sys
import time
import warnings
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
import yaml
from matplotlib import pyplot as plt

from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import CONTROLLERS, load_scenario
from drake_qmpc.studies.engines import engine_width, make_engine
from drake_qmpc.studies.perturbations import TUNING_OFFSET, apply, draw, robot_mass
from drake_qmpc.studies.rows import RunPlan, run_row

#: Per experiment (the reference's name): the paper's reported errors of its figure, as
#: (coordinate, "max" | "mean", the paper's value). Sec. IV-B, Fig. 4: max x 0.109 m, y 0.068 m,
#: yaw 4.5 deg, mean x 0.035 m, y 0.023 m. Sec. IV-C, Fig. 5: the paper gives one number, the
#: yaw error at the valley, 0.088 rad; it is the scale of all three angles. Sec. IV-D, Figs.
#: 6-7: mean x and y errors around 0.1 m, max pitch 0.13 rad (roll has the same amplitude).
FIGURES: dict[str, tuple[tuple[str, str, float], ...]] = {
    "trot_straight": (("x", "max", 0.109), ("y", "max", 0.068), ("yaw", "max", 0.0785),
                      ("x", "mean", 0.035), ("y", "mean", 0.023)),
    "stand_attitude": (("roll", "max", 0.088), ("pitch", "max", 0.088), ("yaw", "max", 0.088)),
    "trot_circle_attitude": (("x", "mean", 0.1), ("y", "mean", 0.1), ("roll", "max", 0.13),
                             ("pitch", "max", 0.13)),
}
#: Any other experiment: every coordinate's max error over 5 cm / 0.05 rad.
DEFAULT_FIGURE = tuple((k, "max", 0.05) for k in ("x", "y", "z", "roll", "pitch", "yaw"))
#: The score of a fall (plus the share of the run that was not simulated).
FALL_PENALTY = 100.0

#: The search spaces: name -> the parameters it adds (see :data:`PARAMETERS`).
SPACES = {
    "weights": ("p_xy", "p_z", "pdot_xy", "pdot_z", "theta_rp", "theta_yaw", "omega_rp",
                "omega_yaw"),
    "weights+force": ("p_xy", "p_z", "pdot_xy", "pdot_z", "theta_rp", "theta_yaw",
                      "omega_rp", "omega_yaw", "f"),
    "all": ("p_xy", "p_z", "pdot_xy", "pdot_z", "theta_rp", "theta_yaw", "omega_rp",
            "omega_yaw", "f", "kp_cartesian", "kd_cartesian", "kd_stance"),
}
#: A parameter: (section, field, indices it sets, log-uniform low, high).
PARAMETERS = {
    "p_xy": ("mpc", "w_p", (0, 1), 1.0, 1e4),
    "p_z": ("mpc", "w_p", (2,), 1.0, 1e5),
    "pdot_xy": ("mpc", "w_pdot", (0, 1), 0.01, 1e3),
    "pdot_z": ("mpc", "w_pdot", (2,), 0.01, 1e3),
    "theta_rp": ("mpc", "w_theta", (0, 1), 1.0, 1e4),
    "theta_yaw": ("mpc", "w_theta", (2,), 1.0, 1e4),
    "omega_rp": ("mpc", "w_omega", (0, 1), 1e-3, 1e2),
    "omega_yaw": ("mpc", "w_omega", (2,), 1e-3, 1e2),
    "f": ("mpc", "w_f", (0, 1, 2), 1e-6, 1e-2),
    "kp_cartesian": ("torque", "kp_cartesian", (0, 1, 2), 50.0, 3000.0),
    "kd_cartesian": ("torque", "kd_cartesian", (0, 1, 2), 1.0, 100.0),
    "kd_stance": ("torque", "kd_stance", (0, 1, 2), 0.05, 5.0),
}
#: Trials enqueued first in every fresh study, the same for every variant and tuned on none:
#: MIT Cheetah-Software's proportions (ConvexMPCLocomotion.cpp's Q x 100; its zero roll and
#: pitch rate weights at the range's floor).
START_SETS = (
    {"p_xy": 200.0, "p_z": 5000.0, "pdot_xy": 20.0, "pdot_z": 10.0, "theta_rp": 25.0,
     "theta_yaw": 1000.0, "omega_rp": 1e-3, "omega_yaw": 30.0},
)
#: The objective's version, kept in a study: a study scored by another objective is not
#: resumed. 2: the perturbations of :mod:`drake_qmpc.studies.perturbations` (noise, a push
#: per kg, friction, payload); 1 (before 2026-12-21): noise and a 3 N s push only.
OBJECTIVE_VERSION = 2


@dataclass
class TuneConfig:
    """One study: a controller on an experiment, with its budget."""

    scenario: str
    controller: str = "proposed"
    trials: int = 60
    seeds: int = 3
    space: str = "weights"
    robot: str | None = None
    # Simulated time of each evaluation [s]; None: the scenario's.
    duration: float | None = None
    sampler_seed: int = 0

    def validate(self) -> None:
        if self.controller not in CONTROLLERS:
            raise ConfigError(f"--controller: unknown variant {self.controller!r}; use one of "
                              f"{', '.join(CONTROLLERS)}")
        if not isinstance(self.trials, int) or self.trials < 1:
            raise ConfigError(f"--trials must be >= 1, got {self.trials}")
        if not isinstance(self.seeds, int) or self.seeds < 1:
            raise ConfigError(f"--seeds must be >= 1, got {self.seeds}")
        if self.space not in SPACES:
            raise ConfigError(f"--space: unknown space {self.space!r}; use one of "
                              f"{', '.join(SPACES)}")
        if self.duration is not None and not self.duration > 0:
            raise ConfigError(f"--duration must be > 0, got {self.duration}")


def figure_of(scenario) -> tuple[tuple[str, str, float], ...]:
    """The figure of merit of a scenario (by its reference's name)."""
    return FIGURES.get(getattr(scenario.reference, "name", ""), DEFAULT_FIGURE)


def score(errors: dict, figure, fell: bool, sim_time: float, duration: float) -> float:
    """The objective of one run: mean over ``figure`` of error / the paper's value; a fall
    (or a run without errors) scores FALL_PENALTY plus the share of the run it missed."""
    if fell or not errors:
        missed = 1.0 - min(max(sim_time / duration, 0.0), 1.0) if duration > 0 else 1.0
        return FALL_PENALTY * (1.0 + missed)
    return float(np.mean([errors[k][stat] / scale for k, stat, scale in figure]))


def overlay_of(params: dict[str, float], controller: str) -> dict:
    """A parameter set as the partial scenario ``qmpc run --weights`` takes:
    ``{mpc: {variants: {V: {w_p: [..], ...}}}, torque: {variants: {V: {...}}}}``; fields
    not in ``params`` keep the scenario's values (filled from its shared section)."""
    out: dict[str, dict[str, list[float]]] = {}
    for name, value in params.items():
        section, fld, idx, _, _ = PARAMETERS[name]
        vec = out.setdefault(section, {}).setdefault(fld, [None, None, None])
        for i in idx:
            vec[i] = float(value)
    return {section: {"variants": {controller: fields}} for section, fields in out.items()}


def apply_params(sc, params: dict[str, float]):
    """The scenario with a parameter set laid over its (resolved) mpc and torque sections."""
    sections = {"mpc": dataclasses.asdict(sc.mpc), "torque": dataclasses.asdict(sc.torque)}
    for name, value in params.items():
        section, fld, idx, _, _ = PARAMETERS[name]
        vec = list(sections[section][fld])
        for i in idx:
            vec[i] = float(value)
        sections[section][fld] = vec
    mpc = dataclasses.replace(sc.mpc, **{k: sections["mpc"][k] for k in
                                         ("w_p", "w_pdot", "w_theta", "w_omega", "w_f")})
    torque = dataclasses.replace(sc.torque, **{k: sections["torque"][k] for k in
                                               ("kp_cartesian", "kd_cartesian", "kd_stance")})
    return dataclasses.replace(sc, mpc=mpc, torque=torque)


def perturbed(sc, seed: int, duration: float):
    """The scenario under the tuning's perturbation ``seed`` (:mod:`drake_qmpc.studies.
    perturbations`: estimator noise, a push per kg of the robot, the ground's friction and an
    unknown payload, on the tuning's seeds, disjoint from the comparison's)."""
    d = draw(int(seed), robot_mass(sc.robot), duration, TUNING_OFFSET)
    return apply(sc, d)


def plan_of(spec: dict) -> RunPlan:
    """An evaluation as :func:`drake_qmpc.studies.rows.run_row` runs it: the experiment as
    the controller runs it, with the trial's parameters, perturbed by the seed, scored by
    its figure of merit."""
    params, seed = spec["params"], int(spec["seed"])

    def trial(sc):
        duration = sc.sim_duration()
        sc = dataclasses.replace(sc, duration=duration)
        return perturbed(apply_params(sc, params), seed, duration)

    return RunPlan(scenario=spec["scenario"], controller=spec["controller"],
                   robot=spec.get("robot"), duration=spec.get("duration"), perturb=trial,
                   score=_objective)


def _objective(sc, row: dict) -> float:
    return score(row["errors"], figure_of(sc), row["fell"], row["sim_time_s"],
                 sc.sim_duration())


def evaluate(spec: dict) -> dict:
    """One evaluation (a pure function of its spec; never raises: an error scores as a
    fall and is recorded). ``spec``: scenario, robot, controller, params, seed, duration,
    trial (only carried)."""
    run = run_row(spec, plan_of)
    row = {"trial": spec.get("trial"), "seed": spec["seed"], "error": run["error"]}
    if run["error"]:  # a failed evaluation is a bad trial, not the end
        row.update(fell=True, sim_time_s=0.0, value=FALL_PENALTY * 2.0, errors={})
    else:
        row.update(fell=run["fell"], sim_time_s=run["sim_time_s"], value=run["value"],
                   errors=run["errors"])
    row["wall_time_s"] = run["wall_time_s"]
    return row


# --------------------------------------------------------------------------------------


def study_name(cfg: TuneConfig) -> str:
    return f"{Path(str(cfg.scenario)).stem}-{cfg.controller}-{cfg.space}"


def _sample(trial, space: str) -> dict[str, float]:
    return {name: trial.suggest_float(name, PARAMETERS[name][3], PARAMETERS[name][4], log=True)
            for name in SPACES[space]}


def _start_sets(space: str) -> list[dict[str, float]]:
    """START_SETS completed for ``space`` (extra parameters at their defaults)."""
    extra = {"f": 1e-4, "kp_cartesian": 500.0, "kd_cartesian": 10.0, "kd_stance": 1.0}
    return [{n: s.get(n, extra.get(n)) for n in SPACES[space]} for s in START_SETS]


def open_study(cfg: TuneConfig, out: Path, storage: str | None = None):
    """Create or load the study (in ``out/study.db`` unless ``storage`` is a URL), with
    trials a stopped tune left running re-queued (their parameters enqueued again)."""
    import optuna
    from optuna.trial import TrialState

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    url = storage or f"sqlite:///{(out / 'study.db').resolve()}"
    try:
        store = optuna.storages.RDBStorage(url)
    except Exception as err:  # noqa: BLE001  a bad URL, an unreachable server
        raise ConfigError(f"--storage: cannot open {url!r}: "
                          f"{' '.join(str(err).split())[:200]}") from None
    name = study_name(cfg)
    fresh = name not in [s.study_name for s in optuna.get_all_study_summaries(store)]
    sampler = optuna.samplers.TPESampler(seed=cfg.sampler_seed, multivariate=True,
                                         n_startup_trials=8, constant_liar=True)
    study = optuna.create_study(study_name=name, storage=store, sampler=sampler,
                                direction="minimize", load_if_exists=True)
    if fresh:
        study.set_user_attr("config", dataclasses.asdict(cfg))
        study.set_user_attr("objective", OBJECTIVE_VERSION)
        for params in _start_sets(cfg.space):
            study.enqueue_trial(params)
    else:
        version = study.user_attrs.get("objective", 1)
        if version != OBJECTIVE_VERSION:
            raise ConfigError(f"--out: the study in {out} was scored by objective version "
                              f"{version}, not this one's {OBJECTIVE_VERSION} (its trials "
                              f"are not comparable; use another --out)")
        old = study.user_attrs.get("config", {})
        for key in ("seeds", "space", "duration", "robot"):
            if key in old and old[key] != getattr(cfg, key):
                raise ConfigError(f"--{key}: the study in {out} was run with {key} = "
                                  f"{old[key]!r}, not {getattr(cfg, key)!r} (use another --out)")
        # Re-seed the sampler, so a resumed study does not repeat the first run's draws.
        study.sampler = optuna.samplers.TPESampler(
            seed=cfg.sampler_seed + len(study.trials), multivariate=True, n_startup_trials=8,
            constant_liar=True)
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        study._storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
        study.enqueue_trial(t.params, user_attrs={"requeued_from": t.number})
    return study


def run_tune(cfg: TuneConfig, out: Path, *, engine: str = "local", jobs: int = 2,
             address: str | None = None, storage: str | None = None, progress=None,
             executor=None) -> dict:
    """Run (or resume) a study until it has ``cfg.trials`` complete trials; write the
    artefacts. Returns ``study.json``'s content.

    Args:
        executor: an engine (:func:`drake_qmpc.studies.engines.make_engine`) to use and leave open
            (tests share one Ray); else one is made from ``engine``, ``jobs``, ``address``.
        progress: optional callable(done, total) after each finished trial.
    """
    try:
        import optuna  # noqa: F401  (the extra's check, before anything runs)
    except ImportError:
        raise ConfigError("qmpc tune needs Optuna: pip install -e '.[cluster]'") from None

    cfg.validate()
    # Fails early on a bad scenario or robot, with its own message.
    load_scenario(cfg.scenario, robot=cfg.robot).with_controller(cfg.controller)
    own = executor is None
    if own:  # before anything is written: a bad engine or address is an error at once
        executor = make_engine(engine, jobs=jobs, address=address)
    study, started, count = None, time.perf_counter(), [0]
    try:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise ConfigError(f"cannot create --out {out}: {err.strerror}") from err
        study = open_study(cfg, out, storage)
        started = time.perf_counter()
        _run_trials(study, cfg, executor, engine_width(executor, jobs), progress, count)
    except BaseException:
        # Stopped (Ctrl-C, SIGTERM): trials in flight stay RUNNING in the storage and are
        # re-queued by the next `qmpc tune`; do not wait for their runs. The session's runs
        # so far count in the study's wall time.
        if own:
            executor.shutdown(wait=False, cancel_futures=True)
            own = False
        if study is not None:
            try:
                _record_session(study, throughput(count[0], time.perf_counter() - started,
                                                  engine_width(executor, jobs)))
            except Exception as err:  # noqa: BLE001  the storage itself may be what failed
                print(f"qmpc tune: this session's runs are not in the study's wall time "
                      f"({' '.join(str(err).split())[:120]})", file=sys.stderr)
        raise
    finally:
        if own:
            executor.shutdown()
    rate = throughput(count[0], time.perf_counter() - started, engine_width(executor, jobs))
    _record_session(study, rate)
    return write_artifacts(study, cfg, out, throughput=rate)


def _run_trials(study, cfg: TuneConfig, executor, width: int, progress, count: list) -> None:
    """Ask, evaluate and tell trials until the study has ``cfg.trials`` complete ones;
    ``count[0]`` counts the runs made (as they finish)."""
    from optuna.trial import TrialState

    def n_complete():
        return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))

    todo = cfg.trials - n_complete()
    # A file by its absolute path, so that every worker finds it.
    scenario = str(Path(cfg.scenario).resolve()) if Path(str(cfg.scenario)).suffix \
        else str(cfg.scenario)
    # Enough trials in flight that no worker waits for a trial's last seed (the constant
    # liar keeps the sampler from proposing the same set twice).
    parallel = math.ceil(width / cfg.seeds) + (width > 1 and width % cfg.seeds > 0)
    running: dict[int, tuple[object, dict, list[Future]]] = {}
    asked = 0
    while todo > 0 or running:
        while asked < todo and len(running) < parallel:
            trial = study.ask()
            params = _sample(trial, cfg.space)
            specs = [{"scenario": scenario, "robot": cfg.robot, "controller": cfg.controller,
                      "params": params, "seed": s, "duration": cfg.duration,
                      "trial": trial.number} for s in range(cfg.seeds)]
            running[trial.number] = (trial, params, [executor.submit(evaluate, s) for s in specs])
            asked += 1
        # Wait for a run still going (a finished seed of an unfinished trial would return
        # at once: the driver would spin on a core of its own).
        wait([f for _, _, fs in running.values() for f in fs if not f.done()],
             return_when=FIRST_COMPLETED)
        for number in [n for n, (_, _, fs) in running.items() if all(f.done() for f in fs)]:
            trial, params, fs = running.pop(number)
            rows = [f.result() for f in fs]
            count[0] += len(rows)
            trial.set_user_attr("runs", rows)
            study.tell(trial, float(np.mean([r["value"] for r in rows])))
            todo -= 1
            asked -= 1
            if progress:
                progress(n_complete(), cfg.trials)


def _record_session(study, rate: dict) -> None:
    """Keep this session's throughput in the storage, beside the earlier sessions' (the
    study's wall time in total)."""
    if rate["runs"]:
        study.set_user_attr("sessions", [*study.user_attrs.get("sessions", []),
                                         {**rate, "ended": time.strftime("%Y-%m-%d %H:%M:%S")}])


def throughput(runs: int, wall_s: float, workers: int) -> dict:
    """This session's runs, its wall time [s], the workers that ran them and the runs per
    hour (None when no run was made)."""
    return {"runs": int(runs), "wall_s": round(float(wall_s), 2), "workers": int(workers),
            "runs_per_hour": round(3600.0 * runs / wall_s, 1) if runs and wall_s > 0 else None}


def write_artifacts(study, cfg: TuneConfig, out: Path, throughput: dict | None = None) -> dict:
    """best.yaml, trials.csv, study.json, history.png, importance.png; ``throughput``
    (:func:`throughput`) is this session's, kept in study.json."""
    from optuna.trial import TrialState

    # The budget: the first `trials` complete trials (a study run further, or one variant's
    # that got further than another's, is read at the same budget).
    complete = sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)),
                      key=lambda t: t.number)[:cfg.trials]
    best = min(complete, key=lambda t: t.value)
    sessions = study.user_attrs.get("sessions", [])
    runs = best.user_attrs.get("runs", [])
    overlay = overlay_of(best.params, cfg.controller)
    header = (f"# qmpc tune {cfg.scenario} --controller {cfg.controller}: best of "
              f"{len(complete)} trials (trial {best.number}), objective {best.value:.4f}\n"
              f"# (mean over {cfg.seeds} seeded perturbations of the figure of merit / the "
              f"paper's value; drake_qmpc.studies.tune). Use: qmpc run SCENARIO --weights "
              f"THIS_FILE\n")
    (out / "best.yaml").write_text(header + yaml.safe_dump(overlay, sort_keys=False,
                                                           default_flow_style=None))
    names = SPACES[cfg.space]
    with (out / "trials.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["number", "state", "value", "falls", *names, "requeued_from"])
        for t in study.get_trials(deepcopy=False):
            falls = sum(bool(r.get("fell")) for r in t.user_attrs.get("runs", []))
            w.writerow([t.number, t.state.name, "" if t.value is None else f"{t.value:.6g}",
                        falls, *(f"{t.params[n]:.6g}" if n in t.params else "" for n in names),
                        t.user_attrs.get("requeued_from", "")])
    summary = {
        "study": study.study_name, "scenario": str(cfg.scenario), "controller": cfg.controller,
        "robot": cfg.robot, "space": cfg.space, "seeds": cfg.seeds, "duration": cfg.duration,
        "trials_complete": len(complete), "best_trial": best.number, "best_value": best.value,
        "best_params": best.params, "best_runs": runs,
        "figure": [list(x) for x in FIGURES.get(_ref_name(cfg), DEFAULT_FIGURE)],
        "first_value": complete[0].value if complete else None,
        "start_set_values": [t.value for t in complete if t.number < len(START_SETS)],
        "convergence": convergence([t.value for t in complete]),
        "throughput": throughput,
        "sessions": sessions,
        "wall_s_total": round(sum(x["wall_s"] for x in sessions), 1),
        "runs_total": sum(x["runs"] for x in sessions),
    }
    (out / "study.json").write_text(json.dumps(summary, indent=2))
    _plots(study, out)
    return summary


def convergence(values: list[float]) -> dict:
    """How the best value moved: the running best after each trial, and its relative
    improvement over the last third of the trials (0: flat since trial 2n/3).

    Args:
        values: the objective of the complete trials, in trial order.
    """
    best = np.minimum.accumulate(np.asarray(values, dtype=float)) if values else np.array([])
    out = {"running_best": [float(b) for b in best], "last_third_improvement": None,
           "best_at_two_thirds": None}
    if len(best) >= 3:
        at = float(best[(2 * len(best)) // 3 - 1])
        out["best_at_two_thirds"] = at
        out["last_third_improvement"] = float((at - best[-1]) / at) if at > 0 else 0.0
    return out


def _ref_name(cfg: TuneConfig) -> str:
    return getattr(load_scenario(cfg.scenario, robot=cfg.robot).reference, "name", "")


def _plots(study, out: Path) -> None:
    from optuna.visualization import matplotlib as ovm

    matplotlib.use("Agg")

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna's ExperimentalWarning
        ax = ovm.plot_optimization_history(study)
        ax.set_yscale("log")
        ax.figure.tight_layout()
        ax.figure.savefig(out / "history.png", dpi=110)
        plt.close(ax.figure)
        try:
            ax = ovm.plot_param_importances(study)
            ax.figure.tight_layout()
            ax.figure.savefig(out / "importance.png", dpi=110)
            plt.close(ax.figure)
        except (RuntimeError, ValueError, ZeroDivisionError) as err:
            # Fewer than two complete trials, or no variance: nothing to rank.
            (out / "importance.png").unlink(missing_ok=True)
            print(f"qmpc tune: no importance plot ({err})", file=sys.stderr)
