"""The tuning study of the comparison (``qmpc tune-all``): every variant on every experiment
and robot, at one budget.

Each of :data:`VARIANTS` is tuned by :func:`drake_qmpc.studies.tune.run_tune` on each of the
paper's three experiments (:data:`EXPERIMENTS`, each as tuned: ``stand_attitude`` compressed
to half a period per oscillation, ``trot_straight`` to its first leg and turn, the circle to
its first half) on each robot of :data:`ROBOTS`, with the same sampler seed, the same start
set (MIT's proportions) and the same seeded perturbations for all. The studies advance in
rounds of ``step`` trials, every study to the round's total before any goes further, so a
plan stopped at any time leaves every variant of an experiment within one round of the others
(and :func:`collect` reads each at the common budget). Rerunning the same command resumes.

Layout of ``OUT``: ``<robot>/<experiment>-<variant>/`` (each a ``qmpc tune`` folder) and
``<robot>/<experiment>.yaml`` and ``tuned.json`` (:func:`collect`).
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import CONTROLLERS
from drake_qmpc.studies.tune import SPACES, TuneConfig, convergence, overlay_of, run_tune

#: The study's folder in the repository (``docs/tuning/study``).
DOCS_STUDY = Path(__file__).resolve().parents[2] / "docs" / "tuning" / "study"


@dataclass(frozen=True)
class TunedExperiment:
    """An experiment as tuned: the scenario (a name or a file under ``docs/tuning``) and the
    simulated time of each evaluation [s] (None: the scenario's)."""

    name: str
    scenario: str
    duration: float | None


#: The paper's three experiments, each compressed for tuning (the full runs are the
#: comparison's). Half a period at full amplitude per oscillation (13.3 s of 33.5 s); the
#: first 2 m and the first turn around (12.5 s of 24.5 s); the first half of the circle (10 s
#: of 19.7 s, both attitude oscillations).
EXPERIMENTS = (
    TunedExperiment("stand_attitude", str(DOCS_STUDY.parent / "stand_attitude_short.yaml"),
                    None),
    TunedExperiment("trot_straight", "trot_straight", 12.5),
    TunedExperiment("trot_circle_attitude", "trot_circle_attitude", 10.0),
)
ROBOTS = ("table1", "go1")
VARIANTS = tuple(CONTROLLERS)


def study_dir(out: Path, robot: str, experiment: str, variant: str) -> Path:
    return Path(out) / robot / f"{experiment}-{variant}"


def _pick(given, allowed, option):
    names = list(allowed) if given is None else list(given)
    bad = [n for n in names if n not in allowed]
    if bad:
        raise ConfigError(f"{option}: unknown {', '.join(map(repr, bad))}; use "
                          f"{', '.join(allowed)}")
    return names


def run_plan(out: Path, *, trials: int = 60, step: int = 20, seeds: int = 3,
             robots=None, experiments=None, variants=None, engine: str = "local",
             jobs: int = 2, address: str | None = None, log=print) -> dict:
    """Run (or resume) every study to ``trials`` in rounds of ``step``; returns
    :func:`collect`'s summary.

    Args:
        robots, experiments, variants: subsets of :data:`ROBOTS`, the names of
            :data:`EXPERIMENTS` and :data:`VARIANTS` (None: all).
    """
    if trials < 1 or step < 1:
        raise ConfigError(f"--trials and --step must be >= 1, got {trials} and {step}")
    robots = list(robots or ROBOTS)  # any robot: a name or a robot YAML
    names = _pick(experiments, [e.name for e in EXPERIMENTS], "--experiments")
    variants = _pick(variants, VARIANTS, "--variants")
    plan = [e for e in EXPERIMENTS if e.name in names]
    for total in range(min(step, trials), trials + step, step):
        total = min(total, trials)
        for robot in robots:
            for exp in plan:
                for variant in variants:
                    cfg = TuneConfig(scenario=exp.scenario, controller=variant, trials=total,
                                     seeds=seeds, robot=robot, duration=exp.duration)
                    folder = study_dir(out, robot, exp.name, variant)
                    t0 = time.perf_counter()
                    summary = run_tune(cfg, folder, engine=engine, jobs=jobs, address=address)
                    log(f"[{time.strftime('%H:%M:%S')}] {robot} {exp.name} {variant}: "
                        f"{summary['trials_complete']}/{total} trials, best "
                        f"{summary['best_value']:.4f} ({time.perf_counter() - t0:.0f} s)")
        if total == trials:
            break
    return collect(out, robots=robots, experiments=names, variants=variants)


def collect(out: Path, *, robots=None, experiments=None, variants=None) -> dict:
    """Every study read at the common budget of its experiment and robot (the fewest complete
    trials among the variants): ``OUT/tuned.json`` and ``OUT/<robot>/<experiment>.yaml``, the
    variants' tuned sets as one ``--weights`` overlay (``{mpc: {variants: {V: ...}}}``)."""
    out = Path(out)
    robots = list(robots or ROBOTS)
    experiments = list(experiments or [e.name for e in EXPERIMENTS])
    variants = list(variants or VARIANTS)
    summary: dict = {"robots": {}}
    for robot in robots:
        sets: dict = {}
        cells: dict = {}
        for exp in experiments:
            studies = {v: _read(study_dir(out, robot, exp, v)) for v in variants}
            studies = {v: s for v, s in studies.items() if s is not None}
            if not studies:
                continue
            budget = min(s["trials_complete"] for s in studies.values())
            cells[exp] = {"budget_trials": budget, "variants": {}}
            for v, s in studies.items():
                value, params = _best_within(study_dir(out, robot, exp, v), budget)
                moved = convergence(s["convergence"]["running_best"][:budget])
                cells[exp]["variants"][v] = {
                    "best_value": value, "best_params": params, "trials": s["trials_complete"],
                    "seeds": s["seeds"], "last_third_improvement": moved["last_third_improvement"],
                    "wall_s_total": s.get("wall_s_total"), "runs_total": s.get("runs_total")}
                _merge(sets.setdefault(exp, {}), overlay_of(params, v))
        summary["robots"][robot] = cells
        for exp, overlay in sets.items():
            (out / robot / f"{exp}.yaml").write_text(
                f"# {robot} on {exp}: each variant's tuned set, at the common budget of "
                f"{cells[exp]['budget_trials']} trials (qmpc tune-all). Use: qmpc run {exp} "
                f"--robot {robot} --controller all --weights THIS_FILE\n"
                + yaml.safe_dump(overlay, sort_keys=True, default_flow_style=None))
    (out / "tuned.json").write_text(json.dumps(summary, indent=2))
    return summary


def _read(folder: Path) -> dict | None:
    path = folder / "study.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _best_within(folder: Path, budget: int) -> tuple[float, dict[str, float]]:
    """The best value and parameters among a study's first ``budget`` complete trials (its
    trials.csv)."""
    with (folder / "trials.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["state"] == "COMPLETE"]
    rows = sorted(rows, key=lambda r: int(r["number"]))[:budget]
    best = min(rows, key=lambda r: float(r["value"]))
    names = [n for n in SPACES["all"] if best.get(n)]
    return float(best["value"]), {n: float(best[n]) for n in names}


def _merge(into: dict, overlay: dict) -> None:
    for key, value in overlay.items():
        if isinstance(value, dict):
            _merge(into.setdefault(key, {}), value)
        else:
            into[key] = value
