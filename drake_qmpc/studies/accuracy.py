"""``qmpc accuracy``: each linearization's prediction error against the nonlinear rigid body.

Two kinds of cases, every variant on the same ones (:mod:`drake_qmpc.core.accuracy`):

- **Random feasible plans** at a grid of initial states: the base tilted in roll or pitch
  (0-45 deg, feet on the ground), spinning about its horizontal diagonal (0-3 rad/s), turning
  about the vertical (0-3 rad/s), the horizon K and its step dt varied about the paper's
  K = 10, dt = 0.05 s, and the plans' CoM acceleration (0-1 m/s^2; the CoM's lever over
  the feet is what the convex model leaves out). ``samples`` plans per grid point, seeded,
  the same for every variant.
- **The MPC's own plans at states recorded in closed loop**: the proposed MPC runs the
  paper's standing and trotting attitude experiments; at every ``every`` seconds each
  variant solves the QP (30) at the recorded state and command with its own weights, and its
  predicted states are compared with the rigid body driven by its plan's forces.

The rigid body is the MPC's own (its mass, inertia and CoM): the error is the linearization's
alone, not the single-rigid-body model's against the multibody plant.

Writes ``DIR/accuracy.json``, ``DIR/accuracy.md`` (the tables) and per robot
``DIR/<robot>_sweeps.png`` (error at the horizon's end against each swept quantity) and
``DIR/<robot>_horizon.png`` (error against the prediction step).
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib import pyplot as plt

from drake_qmpc.core.accuracy import (
    MEASURES,
    UNITS,
    Body,
    Condition,
    errors,
    random_case_errors,
    states_of,
    truth,
)
from drake_qmpc.core.centroidal import VARIANTS
from drake_qmpc.core.leg_kinematics import foothold_centers_base
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.diagram.control import MakeMpcConfig
from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import PrepareSimulator
from drake_qmpc.studies.report import to_markdown

#: The swept quantities: name -> (values, axis label). Tilts in degrees.
SWEEPS = {
    "tilt_roll": ((0, 5, 10, 15, 20, 25, 30, 35, 40, 45), "roll [deg]"),
    "tilt_pitch": ((0, 5, 10, 15, 20, 25, 30, 35, 40, 45), "pitch [deg]"),
    "spin": ((0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0), "roll-pitch rate [rad/s]"),
    "yaw_rate": ((0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0), "yaw rate [rad/s]"),
    "horizon": ((2, 4, 6, 8, 10, 12, 15, 20), "horizon K"),
    "dt": ((0.01, 0.02, 0.03, 0.04, 0.05, 0.075, 0.1), "dt [s]"),
    "accel": ((0.0, 0.1, 0.2, 0.3, 0.5, 1.0), "plans' CoM acceleration [m/s^2]"),
}
QUICK_SWEEPS = {name: (values[::3], label) for name, (values, label) in SWEEPS.items()}
#: Where each sweep starts from: level, at rest, K = 10, dt = 0.05 s, and plans that hold the
#: CoM (no net acceleration), so that a sweep shows its own quantity's effect alone.
SWEEP_BASE = Condition(accel=0.0)
#: The initial states whose error is plotted against the prediction step.
HORIZON_CASES = {
    "level, CoM held": Condition(accel=0.0),
    "roll 30 deg, spin 2 rad/s, CoM held": Condition(roll=30.0, spin=2.0, accel=0.0),
    "level, CoM moving (0.3 m/s^2)": Condition(),
}
#: The closed-loop experiments whose states and commands are recorded.
EXPERIMENTS = ("stand_attitude", "trot_circle_attitude")
#: Line styles: convex and mit share their angular velocity model (their omega lines
#: coincide), so they are drawn dashed and dotted over each other.
STYLES = {"proposed": "-", "convex": "--", "mit": ":"}


@dataclass
class AccuracyConfig:
    """``qmpc accuracy``'s options."""

    robots: list[str] = field(default_factory=lambda: ["table1", "go1"])
    samples: int = 32  # random plans per grid point
    seed: int = 0
    duration: float = 6.0  # of each closed-loop experiment [s]
    every: float = 0.1  # closed-loop sampling period [s]
    quick: bool = False

    def validate(self) -> None:
        if not self.robots:
            raise ConfigError("--robots: give at least one robot")
        if self.samples < 1:
            raise ConfigError(f"--samples must be >= 1, got {self.samples}")
        if not self.duration > 0.5:
            raise ConfigError(f"--duration must be > 0.5 s, got {self.duration}")
        if not self.every > 0:
            raise ConfigError(f"--every must be > 0, got {self.every}")


def body_of(scenario, model) -> Body:
    """The rigid body the MPC of ``scenario`` models on ``model``: its mass, inertia, force
    bounds, and the stance feet at the scenario's height (of the CoM)."""
    cfg = MakeMpcConfig(scenario, model)
    height = float(getattr(scenario.reference, "base_height", 0.3)) + float(cfg.com_B[2])
    feet = foothold_centers_base(model.geometry) - np.asarray(cfg.com_B)
    return Body(mass=float(cfg.mass), inertia=tuple(map(float, cfg.inertia)), mu=float(cfg.mu),
                f_min=float(cfg.f_min), f_max=float(cfg.f_max),
                feet_B=tuple(map(tuple, feet.tolist())), height=height)


def _summary(per_case: list[dict[str, np.ndarray]]) -> dict:
    """Per measure: the mean and 90th percentile of the error at the last step, and the
    mean error per step, over the cases."""
    out = {}
    for m in MEASURES:
        stack = np.array([c[m] for c in per_case])
        out[m] = {"final_mean": float(stack[:, -1].mean()),
                  "final_p90": float(np.percentile(stack[:, -1], 90)),
                  "per_step_mean": stack.mean(axis=0).tolist()}
    return out


def random_study(body: Body, cfg: AccuracyConfig) -> dict:
    """Every sweep of :data:`SWEEPS` (quick: :data:`QUICK_SWEEPS`) and the
    :data:`HORIZON_CASES`, ``cfg.samples`` random plans each."""
    sweeps = QUICK_SWEEPS if cfg.quick else SWEEPS
    out: dict = {"sweeps": {}, "horizon_cases": {}}
    for name, (values, label) in sweeps.items():
        rows = {v: {m: {"final_mean": [], "final_p90": []} for m in MEASURES} for v in VARIANTS}
        for value in values:
            summary = _random_cases(body, SWEEP_BASE.with_(name, value), cfg)
            for v in VARIANTS:
                for m in MEASURES:
                    for stat in ("final_mean", "final_p90"):
                        rows[v][m][stat].append(summary[v][m][stat])
        out["sweeps"][name] = {"label": label, "values": list(values), "variants": rows}
    for name, cond in HORIZON_CASES.items():
        out["horizon_cases"][name] = {"condition": dataclasses.asdict(cond),
                                      "variants": _random_cases(body, cond, cfg)}
    return out


def _random_cases(body: Body, cond: Condition, cfg: AccuracyConfig) -> dict:
    rng = np.random.default_rng(cfg.seed)
    cases = [random_case_errors(body, cond, rng) for _ in range(cfg.samples)]
    return {v: _summary([c[v] for c in cases]) for v in VARIANTS}


def closed_loop_study(scenario_name: str, robot: str, cfg: AccuracyConfig) -> dict:
    """The proposed MPC's closed loop on ``scenario_name``; at every ``cfg.every`` s each
    variant's own plan at the recorded state and command, against the rigid body."""
    sc = load_scenario(scenario_name, robot=robot)
    duration = min(cfg.duration, sc.sim_duration())
    sc = dataclasses.replace(sc, duration=duration)
    qd = MakeQuadrupedDiagram(sc.with_controller("proposed"), log_measured_forces=False)
    solvers = {v: CentroidalMpcSolver(MakeMpcConfig(sc.with_controller(v), qd.model))
               for v in VARIANTS}
    mass, I_B = qd.mpc.config.mass, np.diag(qd.mpc.config.inertia)
    dt = qd.mpc.config.dt
    sim = PrepareSimulator(qd)
    cases: dict[str, list] = {v: [] for v in VARIANTS}
    states, fallbacks = [], {v: 0 for v in VARIANTS}
    for t in np.arange(0.5, duration + 1e-9, cfg.every):
        sim.AdvanceTo(float(t))
        if qd.monitor.GetFall(qd.monitor.GetMyContextFromRoot(sim.get_context()))[0]:
            break
        inputs = qd.mpc.SolverInputs(qd.mpc.GetMyContextFromRoot(sim.get_context()))
        if not np.all(np.isfinite(inputs["R0"])):
            continue
        R0 = inputs["R0"]
        states.append({"t": float(t), "tilt_deg": float(np.degrees(np.arccos(np.clip(
            R0[2, 2], -1, 1)))), "rate": float(np.linalg.norm(inputs["w0"]))})
        feet_k = np.broadcast_to(inputs["feet"], (solvers["proposed"].config.horizon, 4, 3)) \
            if np.ndim(inputs["feet"]) == 2 else np.asarray(inputs["feet"])
        for v, solver in solvers.items():
            sol = solver.solve(**inputs)
            if sol.fallback:
                fallbacks[v] += 1
                continue
            true = truth(mass, I_B, inputs["p0"], inputs["v0"], R0, inputs["w0"], feet_k,
                         sol.forces, dt)
            cases[v].append(errors(states_of(v, sol.states, R0), true))
    return {"scenario": scenario_name, "duration": duration, "samples": len(states),
            "fallbacks": fallbacks, "horizon": int(solvers["proposed"].config.horizon),
            "dt": float(dt),
            "max_tilt_deg": max((s["tilt_deg"] for s in states), default=0.0),
            "max_rate": max((s["rate"] for s in states), default=0.0),
            "variants": {v: _summary(c) for v, c in cases.items() if c}}


def run_accuracy(cfg: AccuracyConfig, out: Path, log=print) -> dict:
    """The whole study; writes the files of the module's docstring and returns
    ``accuracy.json``'s content."""
    cfg.validate()
    for robot in cfg.robots:  # a bad robot is an error before anything runs
        load_scenario("stand", robot=robot)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ConfigError(f"cannot create --out {out}: {err.strerror}") from err
    started = time.perf_counter()
    result: dict = {"config": dataclasses.asdict(cfg), "variants": list(VARIANTS),
                    "measures": {m: UNITS[m] for m in MEASURES}, "robots": {}}
    for robot in cfg.robots:
        t0 = time.perf_counter()
        sc = load_scenario("stand", robot=robot)
        qd = MakeQuadrupedDiagram(sc, log_measured_forces=False)
        body = body_of(sc, qd.model)
        entry = {"body": dataclasses.asdict(body), "random": random_study(body, cfg),
                 "closed_loop": {}}
        for name in EXPERIMENTS:
            entry["closed_loop"][name] = closed_loop_study(
                name, robot, dataclasses.replace(cfg, duration=1.0 if cfg.quick
                                                 else cfg.duration))
        result["robots"][robot] = entry
        log(f"accuracy {robot}: {time.perf_counter() - t0:.0f} s")
        _plots(robot, entry, out)
    result["wall_time_s"] = round(time.perf_counter() - started, 1)
    (out / "accuracy.json").write_text(json.dumps(result, indent=1))
    (out / "accuracy.md").write_text(tables(result))
    return result


def table_blocks(result: dict) -> list[tuple]:
    """The tables as report blocks (:mod:`drake_qmpc.studies.report`): per robot, the error
    at the horizon's end (mean, and 90th percentile in parentheses) in the random cases and
    the closed-loop plans."""
    blocks: list[tuple] = []
    variants = result["variants"]
    for robot, entry in result["robots"].items():
        cases = {name: case["variants"] for name, case in entry["random"]["horizon_cases"].items()}
        for name, case in entry["closed_loop"].items():
            if case["variants"]:
                cases[f"closed loop: {name} ({case['samples']} states, tilt <= "
                      f"{case['max_tilt_deg']:.0f} deg)"] = case["variants"]
        rows = []
        for name, case in cases.items():
            for m in ("attitude", "omega"):
                rows.append([name, f"{m} [{UNITS[m]}]", *(
                    f"{case[v][m]['final_mean']:.3g} ({case[v][m]['final_p90']:.3g})"
                    if v in case else "-" for v in variants)])
        blocks += [("h3", f"{robot}"),
                   ("p", ("Error at the horizon's end (step K = 10, 0.5 s) against the rigid "
                         "body: mean over the cases, 90th percentile in parentheses. "
                         "Position and velocity are exact in all three (< 1e-14).")),
                   ("table", ["case", "measure", *variants], rows)]
    return blocks


def tables(result: dict) -> str:
    """:func:`table_blocks` as markdown (``accuracy.md``)."""
    return to_markdown([("h1", "Prediction error against the rigid body (`qmpc accuracy`)"),
                        *table_blocks(result)], Path("."))


def _plots(robot: str, entry: dict, out: Path) -> None:
    matplotlib.use("Agg")
    sweeps = entry["random"]["sweeps"]
    measures = ("attitude", "omega")
    fig, axes = plt.subplots(len(measures), len(sweeps), figsize=(3.2 * len(sweeps), 5.5),
                             squeeze=False)
    for j, (name, sweep) in enumerate(sweeps.items()):
        for i, m in enumerate(measures):
            ax = axes[i, j]
            for v in VARIANTS:
                ax.plot(sweep["values"], sweep["variants"][v][m]["final_mean"], marker="o",
                        ms=3, ls=STYLES[v], label=v)
            ax.set_xlabel(sweep["label"])
            ax.set_yscale("log")
            if j == 0:
                ax.set_ylabel(f"{m} error at step K [{UNITS[m]}]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{robot}: prediction error against the rigid body (random feasible plans)")
    fig.tight_layout()
    fig.savefig(out / f"{robot}_sweeps.png", dpi=100)
    plt.close(fig)

    cases = {name: c["variants"] for name, c in entry["random"]["horizon_cases"].items()}
    cases.update({f"closed loop: {n}": c["variants"] for n, c in entry["closed_loop"].items()
                  if c["variants"]})
    # The linear motion, Eqs. (9)-(11), is exact in every variant (its error is rounding,
    # < 1e-14 m): only the angular errors are drawn.
    fig, axes = plt.subplots(2, len(cases), figsize=(3.6 * len(cases), 5.5), squeeze=False)
    for j, (name, case) in enumerate(cases.items()):
        for i, m in enumerate(("attitude", "omega")):
            ax = axes[i, j]
            for v in VARIANTS:
                if v in case:
                    y = case[v][m]["per_step_mean"]
                    ax.plot(range(1, len(y) + 1), y, marker="o", ms=3, ls=STYLES[v], label=v)
            ax.set_yscale("log")
            ax.set_xlabel("prediction step k")
            if j == 0:
                ax.set_ylabel(f"{m} error [{UNITS[m]}]")
            if i == 0:
                ax.set_title(name, fontsize=9)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"{robot}: prediction error against the prediction step (position and "
                 f"velocity: exact in all three)")
    fig.tight_layout()
    fig.savefig(out / f"{robot}_horizon.png", dpi=100)
    plt.close(fig)
