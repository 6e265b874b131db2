"""``qmpc compare``: every variant, with its tuned set, over seeded perturbations of the paper's
experiments and of the conditions where the linearizations differ most; statistics per cell.

A **cell** is a condition (:data:`CONDITIONS`) on a robot under a variant. Its runs are
seeds 0..N-1, and seed s is the same perturbation for every variant (so the variants are
compared paired, :mod:`drake_qmpc.studies.statistics`), drawn as the tuning's are but on
other seeds (out of sample, :mod:`drake_qmpc.studies.perturbations`): estimator noise, a
horizontal push per kg of the robot at a random time and heading, the ground's friction,
and an unknown payload at a random place on the base.

Each variant runs with its own tuned set (``--tuned DIR``: ``DIR/<robot>/<experiment>.yaml``
as ``qmpc tune-all`` writes them; a condition uses the set of the experiment it is closest
to, :attr:`Condition.tuned_on`), or with the scenario's own weights (``--tuned none``).

Runs go through the sweep engine (:func:`drake_qmpc.studies.rows.run_sweep`: local
processes or Ray; ``runs.csv`` resumes). :func:`summarize` gives every metric's mean and
95 % interval per cell and the paired comparison of ``proposed`` against ``convex`` and
``mit``; :mod:`drake_qmpc.studies.report` writes the report.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import CONTROLLERS, load_scenario
from drake_qmpc.studies import perturbations as P
from drake_qmpc.studies.rows import AXES, RunPlan, run_id, run_row
from drake_qmpc.studies.statistics import holm, mean_ci, paired, verdict
from drake_qmpc.studies.tune import FIGURES, score


@dataclass(frozen=True)
class Condition:
    """One row of the report: a scenario, the experiment whose tuned set it runs with, its
    figure of merit ((coordinate, "max" | "mean", scale), as :data:`FIGURES`), the loop's
    latency (sensing, actuation) [s] and its group in the report."""

    scenario: str
    tuned_on: str
    figure: tuple[tuple[str, str, float], ...]
    latency: tuple[float, float] = (0.0, 0.0)
    group: str = "paper"


_TILT = (("roll", "max", 0.088), ("pitch", "max", 0.088), ("roll", "mean", 0.02),
         ("pitch", "mean", 0.02))
_TROT_TILT = (("x", "mean", 0.1), ("y", "mean", 0.1), ("roll", "max", 0.13),
              ("pitch", "max", 0.13))
_TURN = (("x", "mean", 0.1), ("y", "mean", 0.1), ("yaw", "max", 0.0785), ("roll", "max", 0.13))
_BASE = {
    "stand_attitude": Condition("stand_attitude", "stand_attitude", FIGURES["stand_attitude"]),
    "trot_straight": Condition("trot_straight", "trot_straight", FIGURES["trot_straight"]),
    "trot_circle_attitude": Condition("trot_circle_attitude", "trot_circle_attitude",
                                      FIGURES["trot_circle_attitude"]),
    "stand_tilt_hold": Condition("stand_tilt_hold", "stand_attitude", _TILT, group="tilt"),
    "trot_tilt_hold": Condition("trot_tilt_hold", "trot_circle_attitude", _TROT_TILT,
                                group="tilt"),
    "trot_fast_turn": Condition("trot_fast_turn", "trot_straight", _TURN, group="turning"),
}
#: The loop's latency of the latency conditions: 1 ms sensing and 1 ms actuation.
LATENCY = (0.001, 0.001)
#: Every condition: the paper's three experiments, a sustained tilt standing and trotting,
#: fast turning (2 rad/s), and each of them again with :data:`LATENCY`.
CONDITIONS = {**_BASE, **{f"{name}+latency": dataclasses.replace(c, latency=LATENCY,
                                                                 group="latency")
                          for name, c in _BASE.items()}}
#: ``--quick``: two conditions of 1 s.
QUICK = ("stand_attitude", "trot_circle_attitude")
QUICK_DURATION = 1.0
ROBOTS = ("table1", "go1")

#: runs.csv's columns.
COLUMNS = (
    "run_id", "condition", "robot", "controller", "seed", "friction", "payload_kg",
    "push_Ns", "push_heading", "push_start_s", "duration_s", "fell", "fall_time_s",
    "sim_time_s", *(f"err_{k}_{s}" for s in ("max", "mean") for k in AXES), "score",
    "mpc_fallbacks", "torque_faults", "wall_time_s", "error",
)


def tuned_overlay(tuned: str | Path | None, robot: str, experiment: str) -> dict | None:
    """The tuned sets of ``robot`` on ``experiment`` (a ``--weights`` overlay), or None for
    ``--tuned none``.

    Raises:
        ConfigError: the file is missing (naming it, and how to make it).
    """
    if tuned is None or str(tuned) == "none":
        return None
    path = Path(tuned) / robot / f"{experiment}.yaml"
    if not path.is_file():
        raise ConfigError(f"--tuned: no tuned sets for {robot} on {experiment} ({path}); run "
                          f"`qmpc tune-all --out {tuned}` first, or give --tuned none")
    return yaml.safe_load(path.read_text())


def draw(seed: int, mass: float, duration: float) -> dict:
    """The evaluation's perturbation of ``seed`` (:func:`drake_qmpc.studies.perturbations.
    draw` on the comparison's seeds)."""
    return P.draw(seed, mass, duration, P.EVALUATION_OFFSET)


def make_specs(conditions, robots, seeds: int, *, tuned=None, quick: bool = False,
               variants=CONTROLLERS) -> list[dict]:
    """Every run of the comparison (conditions x robots x variants x seeds)."""
    specs = []
    for robot in robots:
        mass = P.robot_mass(robot)
        for name in conditions:
            cond = CONDITIONS[name]
            overlay = tuned_overlay(tuned, robot, cond.tuned_on)
            duration = QUICK_DURATION if quick else load_scenario(
                cond.scenario, robot=robot).sim_duration()
            for seed in range(seeds):
                for v in variants:
                    spec = {"condition": name, "scenario": cond.scenario, "robot": robot,
                            "controller": v, "seed": seed, "duration_s": float(duration),
                            "weights": overlay, **draw(seed, mass, duration)}
                    spec["run_id"] = run_id(spec)
                    specs.append(spec)
    return specs


def perturbed(sc, spec: dict):
    """``sc`` under the spec's seed (noise, push, friction, payload) and the latency."""
    cond = CONDITIONS[spec["condition"]]
    latency = dataclasses.replace(sc.latency, sensing=cond.latency[0],
                                  actuation=cond.latency[1])
    return P.apply(dataclasses.replace(sc, latency=latency), spec)


def plan_of(spec: dict) -> RunPlan:
    cond = CONDITIONS[spec["condition"]]
    return RunPlan(scenario=spec["scenario"], controller=spec["controller"],
                   robot=spec["robot"], overlays=(spec["weights"],) if spec["weights"] else (),
                   duration=spec["duration_s"], perturb=lambda sc: perturbed(sc, spec),
                   score=lambda sc, row: score(row["errors"], cond.figure, row["fell"],
                                               row["sim_time_s"], spec["duration_s"]))


def run_spec(spec: dict) -> dict:
    """One run's row of runs.csv (never raises: an error is recorded in the row)."""
    row = {k: spec.get(k, "") for k in COLUMNS}
    run = run_row(spec, plan_of)
    row.update({k: v for k, v in run.items() if k in COLUMNS})
    row["score"] = run.get("value", "")
    row["wall_time_s"] = round(run["wall_time_s"], 3)
    return row


def _float(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def metrics_of(cond: Condition) -> list[str]:
    """The report's metrics of a condition: its score and the errors of its figure."""
    return ["score", *dict.fromkeys(f"err_{k}_{s}" for k, s, _ in cond.figure)]



def summarize(rows: list[dict], conditions, robots, variants=CONTROLLERS,
              reference: str = "proposed") -> dict:
    """Per cell and metric, the mean and 95 % interval (a fallen run's errors are left out,
    its score kept: it is the penalty); per condition, robot and metric, ``reference``
    paired against every other variant, significant after Holm over all of them."""
    by: dict = {}
    for r in rows:
        if r.get("error"):
            continue
        by.setdefault((r["condition"], r["robot"], r["controller"]), {})[int(r["seed"])] = r
    cells: dict = {}
    comparisons = []
    for name in conditions:
        cond = CONDITIONS[name]
        for robot in robots:
            for v in variants:
                runs = by.get((name, robot, v), {})
                cell = {"runs": len(runs),
                        "falls": sum(str(r["fell"]).lower() == "true" for r in runs.values()),
                        "wall_s": round(sum(_float(r["wall_time_s"]) for r in runs.values()), 1)}
                for m in metrics_of(cond):
                    cell[m] = mean_ci([_value(r, m) for r in runs.values()])
                cells.setdefault(name, {}).setdefault(robot, {})[v] = cell
            ref = by.get((name, robot, reference), {})
            for other in variants:
                if other == reference:
                    continue
                theirs = by.get((name, robot, other), {})
                seeds = sorted(set(ref) & set(theirs))
                for m in metrics_of(cond):
                    comparisons.append({
                        "condition": name, "robot": robot, "metric": m, "other": other,
                        **paired([_value(ref[s], m) for s in seeds],
                                 [_value(theirs[s], m) for s in seeds])})
    for c, sig in zip(comparisons, holm([c["p_t"] for c in comparisons])):
        c["significant"] = sig
        c["verdict"] = verdict(c, sig)
    return {"cells": cells, "comparisons": comparisons, "reference": reference,
            "variants": list(variants)}


def _value(row: dict, metric: str) -> float:
    """A metric of a run; a fallen run has no tracking error (its score is the penalty)."""
    if metric != "score" and str(row["fell"]).lower() == "true":
        return math.nan
    return _float(row[metric])
