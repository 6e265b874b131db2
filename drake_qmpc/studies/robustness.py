"""Robustness study: many independent, seeded, disturbed runs of both controllers.

A sweep runs on one robot (``robot``: a name in models/ or a robot YAML, default
``table1``; its defaults apply, as in ``qmpc run S --robot R``) and is a list of run
specifications (plain dicts, so any executor can ship them):
pushes of growing impulse forward and sideways while standing and while trotting,
unknown payloads, lower friction, estimator-noise seeds. Each run is a pure function of
its spec (:func:`run_spec`, through :func:`drake_qmpc.studies.rows.run_row`), identified by
a hash of it, so a sweep can be resumed (rows already in ``runs.csv`` are skipped) and its
rows compared across versions. Runs are mapped with a ``concurrent.futures.Executor``:
local processes by default, Ray tasks (:mod:`drake_qmpc.studies.engines`), or any other
(Dask's) without changing any scenario code.

The same over any field of any scenario file is a grid sweep (:mod:`drake_qmpc.studies.grid`).
"""

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump, yaml_load_typed

from drake_qmpc.core.disturbances import Push
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.environment import Payload, Terrain
from drake_qmpc.robots.spec import load_robot_spec, resolve_urdf
from drake_qmpc.scenario import CONTROLLERS
from drake_qmpc.studies.rows import RunPlan, run_id, run_row, sensor_noise
from drake_qmpc.yaml_schema import check_yaml, read_mapping_file

#: Columns of runs.csv, in order; err_* are the tracking errors of the true state [m, rad]
#: (drake_qmpc.run.metrics.tracking_from_logs, as `qmpc run` reports them).
COLUMNS = (
    "run_id", "robot", "controller", "mode", "condition", "push_direction", "push_impulse_Ns",
    "payload_kg", "friction", "noise_seed", "duration_s", "fell", "fall_time_s",
    "err_x_max", "err_y_max", "err_z_max", "err_roll_max", "err_pitch_max", "err_yaw_max",
    "err_x_mean", "err_y_mean", "mpc_fallbacks", "torque_faults", "wall_time_s", "error",
)
DIRECTIONS = {"forward": (1.0, 0.0, 0.0), "lateral": (0.0, 1.0, 0.0)}
MODES = {"standing": "stand", "trotting": "trot_in_place",
         "stepping": "stand_push_recovery"}


@dataclass
class SweepConfig:
    """What a sweep varies. One factor at a time around the nominal run."""

    # The robot (see `qmpc list`) or a robot YAML path; part of every run's spec and id.
    robot: str = "table1"
    controllers: list[str] = field(default_factory=lambda: ["proposed", "convex"])
    # Locomotion modes: "standing" (the stand scenario), "trotting" (trot_in_place) and
    # "stepping" (standing with push recovery by stepping: stand_push_recovery).
    modes: list[str] = field(default_factory=lambda: ["standing", "trotting"])
    # Simulated time of each run [s].
    duration: float = 3.0
    # Pushes: directions ("forward", "lateral"), impulses [N s], push length [s], start [s].
    push_directions: list[str] = field(default_factory=lambda: ["forward", "lateral"])
    push_impulses: list[float] = field(default_factory=lambda: [4.0, 8.0, 12.0, 16.0, 20.0,
                                                                 25.0, 30.0])
    push_duration: float = 0.1
    push_start: float = 1.2
    # Unknown payloads [kg], offset on top of the base.
    payloads: list[float] = field(default_factory=lambda: [2.0, 4.0])
    # Effective ground friction coefficients.
    frictions: list[float] = field(default_factory=lambda: [0.3, 0.2])
    # Estimator noise: seeds, with these noise levels (position [m], orientation [rad],
    # angular velocity [rad/s], linear velocity [m/s]).
    noise_seeds: list[int] = field(default_factory=lambda: [1, 2])
    noise_levels: list[float] = field(default_factory=lambda: [0.002, 0.005, 0.05, 0.02])

    def validate(self) -> None:
        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError(f"sweep.robot: expected a robot name or a robot YAML path, "
                              f"got {self.robot!r}")
        try:
            # Loads before any run starts: unknown robot, bad YAML, missing robots extra.
            resolve_urdf(load_robot_spec(self.robot))
        except ConfigError as err:
            raise ConfigError(f"sweep.robot: {err}") from None
        for c in self.controllers:
            if c not in CONTROLLERS:
                raise ConfigError(f"sweep.controllers: unknown controller {c!r}")
        for m in self.modes:
            if m not in MODES:
                raise ConfigError(f"sweep.modes: unknown mode {m!r}; use {sorted(MODES)}")
        for d in self.push_directions:
            if d not in DIRECTIONS:
                raise ConfigError(f"sweep.push_directions: unknown direction {d!r}")
        if not self.duration > 0 or not self.push_duration > 0:
            raise ConfigError("sweep.duration and push_duration must be > 0")
        if len(self.noise_levels) != 4:
            raise ConfigError("sweep.noise_levels needs 4 values")


def make_specs(cfg: SweepConfig, weights: dict | None = None) -> list[dict]:
    """The sweep's run specifications (plain, JSON-serializable dicts); ``weights``, a
    parsed ``--weights`` overlay, goes under every run (and into its id)."""
    cfg.validate()
    specs = []
    for controller in cfg.controllers:
        for mode in cfg.modes:
            base = {"robot": cfg.robot, "controller": controller, "mode": mode,
                    "duration_s": cfg.duration, "push_direction": "", "push_impulse_Ns": 0.0,
                    "push_duration_s": cfg.push_duration, "push_start_s": cfg.push_start,
                    "payload_kg": 0.0, "friction": 0.5, "noise_seed": -1,
                    "noise_levels": cfg.noise_levels}
            specs.append({**base, "condition": "nominal"})
            for d in cfg.push_directions:
                for J in cfg.push_impulses:
                    specs.append({**base, "condition": f"push_{d}", "push_direction": d,
                                  "push_impulse_Ns": float(J)})
            for m in cfg.payloads:
                specs.append({**base, "condition": "payload", "payload_kg": float(m)})
            for mu in cfg.frictions:
                specs.append({**base, "condition": "friction", "friction": float(mu)})
            for s in cfg.noise_seeds:
                specs.append({**base, "condition": "noise", "noise_seed": int(s)})
    for s in specs:
        if weights:
            s["weights"] = weights
        s["run_id"] = run_id(s)
    return specs


def plan_of(spec: dict) -> RunPlan:
    """A run spec as :func:`drake_qmpc.studies.rows.run_row` runs it: the mode's scenario on
    the spec's robot, its duration, and the spec's disturbance (:func:`disturbed`)."""
    return RunPlan(scenario=MODES[spec["mode"]], controller=spec["controller"],
                   robot=spec.get("robot", "table1"),
                   overlays=(spec["weights"],) if spec.get("weights") else (),
                   duration=float(spec["duration_s"]),
                   perturb=lambda sc: disturbed(sc, spec))


def disturbed(sc, spec: dict):
    """``sc`` under the disturbance of a run spec: its push (replacing the scenario's
    pushes), payload, ground friction and estimator noise."""
    changes = {"terrain": Terrain(friction=spec["friction"])}
    changes["pushes"] = []  # the spec's push only (a mode's scenario may have its own)
    if spec["push_impulse_Ns"] > 0:
        force = np.asarray(DIRECTIONS[spec["push_direction"]]) * \
            spec["push_impulse_Ns"] / spec["push_duration_s"]
        changes["pushes"] = [Push(start=spec["push_start_s"], duration=spec["push_duration_s"],
                                  force=[float(f) for f in force])]
    if spec["payload_kg"] > 0:
        changes["payload"] = Payload(mass=spec["payload_kg"], offset=[0.0, 0.0, 0.08])
    if spec["noise_seed"] >= 0:
        changes["sensor_noise"] = sensor_noise(spec["noise_levels"], spec["noise_seed"])
    return dataclasses.replace(sc, **changes)


#: The columns of a row that are the run's results (the others are its spec's).
RESULTS = COLUMNS[COLUMNS.index("fell"):]


def run_spec(spec: dict) -> dict:
    """Run one spec and return its row (never raises: an error is recorded in the row)."""
    row = {k: spec.get(k, "") for k in COLUMNS}
    row["robot"] = Path(str(spec.get("robot", "table1"))).stem
    run = run_row(spec, plan_of)
    row.update({k: v for k, v in run.items() if k in RESULTS})
    row["wall_time_s"] = round(run["wall_time_s"], 3)
    return row


def summarize(rows: list[dict]) -> dict:
    """Survival rate and tracking error per condition, and the largest survived impulse."""
    def fell(r):
        return str(r["fell"]).lower() == "true"

    valid = [r for r in rows if not r.get("error")]
    groups: dict[tuple, list[dict]] = {}
    for r in valid:
        groups.setdefault((r.get("robot") or "table1", r["controller"], r["mode"],
                           r["condition"]), []).append(r)
    conditions = []
    for (robot, controller, mode, condition), rs in sorted(groups.items()):
        survived = [r for r in rs if not fell(r)]
        conditions.append({
            "robot": robot, "controller": controller, "mode": mode, "condition": condition,
            "runs": len(rs),
            "survival_rate": len(survived) / len(rs),
            "mean_err_x_max": float(np.mean([float(r["err_x_max"]) for r in survived]))
            if survived else None,
            "mean_err_roll_max": float(np.mean([float(r["err_roll_max"]) for r in survived]))
            if survived else None,
        })
    max_impulse = {}
    for r in valid:
        if not r["push_direction"]:
            continue
        robot = r.get("robot") or "table1"
        key = f'{robot}/{r["controller"]}/{r["mode"]}/{r["push_direction"]}'
        J = float(r["push_impulse_Ns"])
        cur = max_impulse.setdefault(key, {"max_survived_Ns": 0.0, "min_failed_Ns": None})
        if fell(r):
            if cur["min_failed_Ns"] is None or J < cur["min_failed_Ns"]:
                cur["min_failed_Ns"] = J
        else:
            cur["max_survived_Ns"] = max(cur["max_survived_Ns"], J)
    return {"runs": len(rows), "errors": len(rows) - len(valid), "conditions": conditions,
            "push_impulse": max_impulse}


def summary_table(summary: dict) -> str:
    """The summary as a Markdown text."""
    lines = ["| robot | controller | mode | condition | runs | survival | mean max x err [m] |",
             "|---|---|---|---|---|---|---|"]
    for c in summary["conditions"]:
        e = "-" if c["mean_err_x_max"] is None else f'{c["mean_err_x_max"]:.3f}'
        lines.append(f'| {c["robot"]} | {c["controller"]} | {c["mode"]} | {c["condition"]} | '
                     f'{c["runs"]} | {100 * c["survival_rate"]:.0f}% | {e} |')
    lines += ["", ("| robot/controller/mode/direction | largest survived push [N s] | smallest "
                   "failed [N s] |"), "|---|---|---|"]
    for k, v in sorted(summary["push_impulse"].items()):
        failed = "-" if v["min_failed_Ns"] is None else f'{v["min_failed_Ns"]:g}'
        lines.append(f'| {k} | {v["max_survived_Ns"]:g} | {failed} |')
    return "\n".join(lines) + "\n"


def write_summary(rows: list[dict], out_dir: Path) -> dict:
    summary = summarize(rows)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    (out_dir / "summary.md").write_text(summary_table(summary))
    return summary


def load_sweep_config(path: str | Path | None) -> SweepConfig:
    if path is None:
        return SweepConfig()
    raw = read_mapping_file(Path(path), "sweep config", "SweepConfig")
    problem = check_yaml(raw, SweepConfig)
    if problem:
        raise ConfigError(f"{path}: {problem}")
    try:
        cfg = yaml_load_typed(schema=SweepConfig, data=yaml_dump(raw), defaults=SweepConfig())
    except Exception as err:  # anything check_yaml lets through
        raise ConfigError(f"{path}: {err}") from err
    cfg.validate()
    return cfg
