#!/usr/bin/env python3
"""Rerun the runs behind a results table of docs/ and print the table as markdown.

    python scripts/results_tables.py comparison                 # the full runs (minutes)
    python scripts/results_tables.py robots --out runs/tables   # + each run's metrics.json
    python scripts/results_tables.py kinematic_inertial --duration 0.5   # a quick check

Each table is rerun as ``qmpc run`` runs it (the same scenario loading, diagram, simulation
and ``metrics.json``; no plots, no replay) and printed in the columns of its table in docs/,
one row per run; progress goes to stderr. ``--duration`` shortens every run (the numbers
then mean nothing: it checks that the table still builds). The tables of ``qmpc sweep``,
``qmpc tune`` and ``qmpc bench`` are made by those commands: asking for one prints the
command.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from drake_qmpc.core.command import timeline_at
from drake_qmpc.core.metrics import time_mean
from drake_qmpc.core.sensors import LatencyConfig
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.run import controllers_of, prepare_scenario, run_metrics
from drake_qmpc.run.logs import body_pose, select_columns
from drake_qmpc.scenario import Scenario, load_scenario
from drake_qmpc.simulate import SimulateQuadruped
from drake_qmpc.studies.tune import FIGURES

ROOT = Path(__file__).resolve().parent.parent
#: The shared weight set (proposed, convex) and MIT's proportions (mit), as a --weights
#: overlay: the weights every variant ran with before the tuning study.
SHARED_WEIGHTS = ROOT / "docs" / "results" / "shared_weights.yaml"
#: The tuning studies read at one budget (best and shared-set objective per variant).
TUNING_FINAL = ROOT / "docs" / "tuning" / "study" / "final.json"

PAPER = ("trot_straight", "stand_attitude", "trot_circle_attitude")
ROBOT_SCENARIOS = ("stand", "trot_in_place", "trot_straight", "stand_attitude")
ROBOTS = ("table1", "go1", "a1", "go2", "solo12", "anymal_c", "b1", "laikago", "anymal_b",
          "hyq")
GAITS = ("gait_walk", "gait_trot", "gait_trot_turn", "gait_pace", "gait_bound", "gait_pronk")
LATENCIES = (("none", 0.0, 0.0), ("sensing 1 ms", 0.001, 0.0), ("actuation 1 ms", 0.0, 0.001),
             ("sensing 2 ms", 0.002, 0.0), ("actuation 2 ms", 0.0, 0.002))
POSE = ("x", "y", "roll", "pitch", "yaw")

#: Tables another command makes: name -> (where, the command).
ELSEWHERE = {
    "robustness": ("docs/studies.md", "qmpc sweep --out runs/sweep"),
    "tuning": ("docs/studies.md, docs/tuning/README.md",
               "qmpc tune SCENARIO --controller V --trials N --seeds 2 --out DIR"),
    "performance": ("docs/performance.md", "qmpc bench --json"),
    "estimator_cost": ("docs/performance.md",
                       "qmpc bench --sim-estimators truth,mocap_imu,kinematic_inertial"),
}


@dataclasses.dataclass
class Run:
    """One controller's run of one scenario: its metrics.json and its logs."""

    scenario: Scenario
    controller: str
    metrics: dict
    logs: dict


class Runner:
    """Runs scenarios as ``qmpc run`` does, and keeps each metrics.json under ``out``."""

    def __init__(self, duration: float | None, out: Path | None):
        self.duration, self.out = duration, out

    def __call__(self, scenario: str | Scenario, controllers: str, *, robot: str | None = None,
                 estimator: str | None = None, weights: Path | None = None,
                 tag: str = "") -> list[Run]:
        """Run ``scenario`` (a name, a file or a Scenario) for each of ``controllers`` (a
        ``--controller`` value); ``tag`` tells apart runs of one scenario name in ``out``."""
        sc = prepare_scenario(scenario, duration=self.duration, robot=robot,
                              estimator=estimator, weights=weights)
        runs = []
        for c in controllers_of(controllers):
            vsc = sc.with_controller(c)
            print(f"run {sc.name}{tag} {c} ({vsc.sim_duration():g} s)", file=sys.stderr,
                  flush=True)
            result = SimulateQuadruped(MakeQuadrupedDiagram(vsc))
            metrics = run_metrics(result, scenario=vsc, controller=c)
            if self.out is not None:
                folder = self.out / f"{sc.name}{tag}" / c
                folder.mkdir(parents=True, exist_ok=True)
                (folder / "metrics.json").write_text(json.dumps(metrics, indent=2))
            runs.append(Run(vsc, c, metrics, result.logs))
        return runs


# --------------------------------------------------------------------------------------
# Cells


def markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def label(sc: Scenario) -> str:
    """The scenario as the tables name it: its horizon when it is not the usual 10."""
    return sc.name if sc.mpc.horizon == 10 else f"{sc.name} (K = {sc.mpc.horizon})"


def tracked(run: Run, key: str, bold: set[tuple[str, str]] = frozenset()) -> str:
    """``max (mean)`` of the true state's error of one coordinate; bold where asked."""
    err = run.metrics["tracking"]["errors"].get(key)
    if err is None:
        return "-"
    mx, mean = f"{err['max']:.3f}", f"{err['mean']:.3f}"
    mx = f"**{mx}**" if (key, "max") in bold else mx
    mean = f"**{mean}**" if (key, "mean") in bold else mean
    return f"{mx} ({mean})"


def estimated(run: Run, keys: Sequence[str], stat: str) -> float:
    """The worst of one statistic of the estimate's error over ``keys``."""
    errors = run.metrics["estimation_error"]["errors"]
    return max(errors[k][stat] for k in keys) if errors else float("nan")


def fell(run: Run) -> str:
    return "no" if not run.metrics["fell"] else f"yes, {run.metrics['fall_time_s']:.1f} s"


# --------------------------------------------------------------------------------------
# The tables


def comparison(runner: Runner) -> str:
    """docs/results.md: each variant with its own tuned weights (the shipped files)."""
    final = json.loads(TUNING_FINAL.read_text())
    rows = []
    for name in ("stand_attitude", "trot_circle_attitude"):
        bold = {(k, s) for k, s, _ in FIGURES[name]}
        for run in runner(name, "all"):
            study = final[name]["variants"][run.controller]
            shared = study["seed_set_values"][0]
            shared_text = f"{shared:.1f}: falls" if shared >= 10 else f"{shared:.3f}"
            rows.append([label(run.scenario), run.controller,
                         *(tracked(run, k, bold) for k in POSE),
                         f"{study['best_value']:.3f} ({shared_text})"])
    return markdown(["scenario", "variant", "x [m]", "y [m]", "roll [rad]", "pitch [rad]",
                     "yaw [rad]", "tuning objective (shared set's)"], rows)


def shared(runner: Runner) -> str:
    """docs/results.md: every variant on the shared weights (mit: MIT's proportions)."""
    rows = [[label(run.scenario), run.controller, *(tracked(run, k) for k in POSE)]
            for name in PAPER for run in runner(name, "all", weights=SHARED_WEIGHTS)]
    return markdown(["scenario", "controller", "x [m]", "y [m]", "roll [rad]", "pitch [rad]",
                     "yaw [rad]"], rows)


def mocap_imu(runner: Runner) -> str:
    """docs/estimation.md: the paper's experiments with motion capture and the IMU."""
    rows = [[label(run.scenario), run.controller, *(tracked(run, k) for k in POSE),
             f"{estimated(run, ('roll', 'pitch'), 'max'):.3f}",
             f"{estimated(run, ('vx', 'vy', 'vz'), 'mean'):.3f}"]
            for name in PAPER for run in runner(name, "all", estimator="mocap_imu")]
    return markdown(["scenario", "controller", "x [m]", "y [m]", "roll [rad]", "pitch [rad]",
                     "yaw [rad]", "est. roll/pitch", "est. v mean"], rows)


def kinematic_inertial(runner: Runner) -> str:
    """docs/estimation.md: onboard sensing only."""
    scenarios = ("stand", "trot_in_place", "stand_attitude", "trot_straight",
                 "trot_circle_attitude")
    rows = [[label(run.scenario), run.controller, fell(run), *(tracked(run, k) for k in POSE),
             f"{estimated(run, ('roll', 'pitch'), 'max'):.3f}",
             f"{estimated(run, ('vx', 'vy', 'vz'), 'mean'):.3f}",
             f"{estimated(run, ('x', 'y'), 'max'):.3f}"]
            for name in scenarios for run in runner(name, "all", estimator="kinematic_inertial")]
    return markdown(["scenario", "controller", "fell", "x [m]", "y [m]", "roll [rad]",
                     "pitch [rad]", "yaw [rad]", "est. roll/pitch", "est. v mean", "est. x-y"],
                    rows)


def robots(runner: Runner) -> str:
    """docs/robots.md: every robot under both MPCs, the summary and then every run."""
    summary, every = [], []
    for robot in ROBOTS:
        scenarios = ROBOT_SCENARIOS + (("trot_circle_attitude",) if robot in ("table1", "go1")
                                       else ())
        by_controller: dict[str, list[Run]] = {}
        for name in scenarios:
            for run in runner(name, "both", robot=robot):
                by_controller.setdefault(run.controller, []).append(run)
        for c, runs in by_controller.items():
            for run in runs:
                every.append([robot, c, run.scenario.name.removesuffix(f"-{robot}"),
                              *(tracked(run, k) for k in ("x", "y", "z", "roll", "pitch",
                                                          "yaw")),
                              f"{run.metrics['mpc']['p50_ms'] or float('nan'):.2f}",
                              f"{run.metrics['rtf']:.2f}"])
            summary.append([robot, c, *robot_summary(runs[:len(ROBOT_SCENARIOS)])])
    return (markdown(["robot", "controller", "worst x, y [m]", "worst roll, pitch, yaw [rad]",
                      "MPC median [ms]"], summary) + "\n\n"
            + markdown(["robot", "controller", "scenario", "x [m]", "y [m]", "z [m]",
                        "roll [rad]", "pitch [rad]", "yaw [rad]", "MPC median [ms]", "rtf"],
                       every))


def robot_summary(runs: list[Run]) -> list[str]:
    """The worst errors over a robot's runs of :data:`ROBOT_SCENARIOS`, and its MPC medians."""
    def worst(key: str) -> float:
        return max(r.metrics["tracking"]["errors"][key]["max"] for r in runs)

    medians = [r.metrics["mpc"]["p50_ms"] or float("nan") for r in runs]
    return [f"{max(worst('x'), worst('y')):.3f}",
            ", ".join(f"{worst(k):.3f}" for k in ("roll", "pitch", "yaw")),
            f"{min(medians):.2f}-{max(medians):.2f}"]


def gaits(runner: Runner) -> str:
    """docs/results.md: every gait at its command (table1: every variant; go1: the pair)."""
    rows = []
    for robot, controllers in (("table1", "all"), ("go1", "both")):
        for name in GAITS:
            for run in runner(name, controllers, robot=robot):
                rows.append([robot, *gait_cells(run)])
    return markdown(["robot", "gait, command", "controller", "fell", "mean over the 5 s hold",
                     "speed, yaw rate within 10 %"], rows)


def gait_cells(run: Run) -> list[str]:
    """The gait and command of a gait scenario, and the true mean velocity over its hold.

    The hold is the time after the timeline's last ramp ends; the velocity is
    ``[v_x, v_y, yaw rate]`` in the heading frame [m/s, m/s, rad/s]. "Within 10 %": the
    speed and the yaw rate each within 10 % of the command's (within 0.05 m/s and 0.1
    rad/s of a zero command).
    """
    params = run.scenario.reference
    last = params.steps[-1]
    command = timeline_at(params, params.duration)[0][:3]
    gait = [s.gait for s in params.steps if s.gait][-1]
    speed, yaw_rate = float(np.hypot(command[0], command[1])), float(command[2])
    what = f"{gait} {speed:.1f} m/s" if speed else f"{gait} in place"
    what += f" + {yaw_rate:g} rad/s" if yaw_rate else ""
    t, v = select_columns(run.logs, "plant_state", ["vx", "vy", "wz"])
    _, _, rpy = body_pose(run.logs, "plant_state")
    hold = t >= last.t + last.ramp
    if not hold.any():
        return [what, run.controller, fell(run), "-", "-"]
    c, s = np.cos(rpy[hold, 2]), np.sin(rpy[hold, 2])
    vh = np.stack([c * v[hold, 0] + s * v[hold, 1], -s * v[hold, 0] + c * v[hold, 1],
                   v[hold, 2]], axis=1)
    mean = time_mean(t[hold], vh)
    ok = (abs(np.hypot(mean[0], mean[1]) - speed) <= max(0.1 * speed, 0.05)
          and abs(mean[2] - yaw_rate) <= max(0.1 * abs(yaw_rate), 0.1))
    cells = ", ".join(f"{m:.2f}" for m in mean)
    return [what, run.controller, fell(run), f"[{cells}]", "yes" if ok and not
            run.metrics["fell"] else "no"]


def latency(runner: Runner) -> str:
    """docs/results.md: sensing and actuation delays on the circle (shared weights)."""
    base = load_scenario("trot_circle_attitude")
    cells: dict[str, dict[str, str]] = {}
    for name, sensing, actuation in LATENCIES:
        sc = dataclasses.replace(base, latency=LatencyConfig(sensing=sensing,
                                                              actuation=actuation))
        for run in runner(sc, "both", weights=SHARED_WEIGHTS, tag="-" + name.replace(" ", "_")):
            roll = run.metrics["tracking"]["errors"]["roll"]["max"]
            fall = f", F {run.metrics['fall_time_s']:.1f} s" if run.metrics["fell"] else ""
            cells.setdefault(name, {})[run.controller] = f"{roll:.3f}{fall}"
    return markdown(["delay", "proposed", "convex"],
                    [[name, row["proposed"], row["convex"]] for name, row in cells.items()])


TABLES: dict[str, Callable[[Runner], str]] = {
    "comparison": comparison, "shared": shared, "mocap_imu": mocap_imu,
    "kinematic_inertial": kinematic_inertial, "robots": robots, "gaits": gaits,
    "latency": latency,
}


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("table", choices=[*TABLES, *ELSEWHERE],
                   help="the table: " + "; ".join(f"{k}: {f.__doc__.split(':')[0]}"
                                                   for k, f in TABLES.items()))
    p.add_argument("--duration", type=float, default=None,
                   help="simulated time of every run [s] (default: each scenario's own)")
    p.add_argument("--out", type=Path, default=None,
                   help="keep each run's metrics.json and the table (TABLE.md) here")
    return p


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    if args.table in ELSEWHERE:
        where, command = ELSEWHERE[args.table]
        print(f"the {args.table} table ({where}) is made by: {command}")
        return 0
    out = None if args.out is None else args.out / args.table
    try:
        table = TABLES[args.table](Runner(args.duration, out))
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(table)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / f"{args.table}.md").write_text(table + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
