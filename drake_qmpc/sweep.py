"""Robustness study: many independent, seeded, disturbed runs of both controllers.

A sweep runs on one robot (``robot``: a name in models/ or a robot YAML, default
``table1``; its defaults apply, as in ``qmpc run S --robot R``) and is a list of run
specifications (plain dicts, so any executor can ship them):
pushes of growing impulse forward and sideways while standing and while trotting,
unknown payloads, lower friction, estimator-noise seeds. Each run is a pure function of
its spec (:func:`run_spec`), identified by a hash of it, so a sweep can be resumed (rows
already in ``runs.csv`` are skipped) and its rows compared across versions. Runs are
mapped with a ``concurrent.futures.Executor``: local processes by default, Ray tasks
(:mod:`drake_qmpc.engines`), or any other (Dask's) without changing any scenario code.

A grid sweep (:func:`make_grid_specs`, ``qmpc sweep --scenario S --grid FIELD=[...]``) is
the same over any scenario file: the product of values of any of its fields (dotted paths,
checked against the schema, :func:`set_field`), controllers and noise seeds; its rows have
the columns :data:`GRID_COLUMNS`.
"""


import csv
import dataclasses
import hashlib
import json
import multiprocessing
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_qmpc.errors import ConfigError

#: Columns of runs.csv, in order; err_* are the tracking errors of the true state [m, rad]
#: (drake_qmpc.run.metrics.tracking_from_logs, as `qmpc run` reports them).
COLUMNS = (
    "run_id", "robot", "controller", "mode", "condition", "push_direction", "push_impulse_Ns",
    "payload_kg", "friction", "noise_seed", "duration_s", "fell", "fall_time_s",
    "err_x_max", "err_y_max", "err_z_max", "err_roll_max", "err_pitch_max", "err_yaw_max",
    "err_x_mean", "err_y_mean", "mpc_fallbacks", "torque_faults", "wall_time_s", "error",
)
DIRECTIONS = {"forward": (1.0, 0.0, 0.0), "lateral": (0.0, 1.0, 0.0)}
MODES = {"standing": "stand", "trotting": "trot_in_place"}


@dataclass
class SweepConfig:
    """What a sweep varies. One factor at a time around the nominal run."""

    # The robot (see `qmpc list`) or a robot YAML path; part of every run's spec and id.
    robot: str = "table1"
    controllers: list[str] = field(default_factory=lambda: ["proposed", "convex"])
    # Locomotion modes: "standing" (the stand scenario) and/or "trotting" (trot_in_place).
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
        from drake_qmpc.robots.spec import load_robot_spec, resolve_urdf

        if not isinstance(self.robot, str) or not self.robot:
            raise ConfigError(f"sweep.robot: expected a robot name or a robot YAML path, "
                              f"got {self.robot!r}")
        try:
            # Loads before any run starts: unknown robot, bad YAML, missing robots extra.
            resolve_urdf(load_robot_spec(self.robot))
        except ConfigError as err:
            raise ConfigError(f"sweep.robot: {err}") from None
        from drake_qmpc.scenario import CONTROLLERS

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
            base = {"robot": cfg.robot, "controller": controller, "mode": mode, "duration_s": cfg.duration,
                    "push_direction": "", "push_impulse_Ns": 0.0, "push_duration_s":
                    cfg.push_duration, "push_start_s": cfg.push_start, "payload_kg": 0.0,
                    "friction": 0.5, "noise_seed": -1, "noise_levels": cfg.noise_levels}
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


def run_id(spec: dict) -> str:
    """A stable id of a run: the hash of its spec (without the id itself)."""
    payload = json.dumps({k: v for k, v in spec.items() if k != "run_id"}, sort_keys=True)
    return hashlib.sha1(payload.encode()).hexdigest()[:12]


def scenario_for(spec: dict):
    """The disturbed scenario of a run spec."""
    from drake_qmpc.core.disturbances import Push
    from drake_qmpc.core.estimation import SensorNoise
    from drake_qmpc.robots.environment import Payload, Terrain
    from drake_qmpc.scenario import load_scenario

    robot = spec.get("robot", "table1")
    overlays = [spec["weights"]] if spec.get("weights") else []
    sc = load_scenario(MODES[spec["mode"]], robot=robot, overlays=overlays)
    sc = sc.with_controller(spec["controller"])
    sc = dataclasses.replace(sc, duration=float(spec["duration_s"]))
    if spec["push_impulse_Ns"] > 0:
        force = np.asarray(DIRECTIONS[spec["push_direction"]]) * \
            spec["push_impulse_Ns"] / spec["push_duration_s"]
        sc.pushes = [Push(start=spec["push_start_s"], duration=spec["push_duration_s"],
                          force=[float(f) for f in force])]
    if spec["payload_kg"] > 0:
        sc.payload = Payload(mass=spec["payload_kg"], offset=[0.0, 0.0, 0.08])
    sc.terrain = Terrain(friction=spec["friction"])
    if spec["noise_seed"] >= 0:
        p, o, w, v = spec["noise_levels"]
        sc.sensor_noise = SensorNoise(position=p, orientation=o, angular_velocity=w,
                                      linear_velocity=v, seed=spec["noise_seed"])
    return sc


def run_spec(spec: dict) -> dict:
    """Run one spec and return its row (never raises: an error is recorded in the row)."""
    from drake_qmpc.diagram import MakeQuadrupedDiagram, SimulateQuadruped
    from drake_qmpc.run.metrics import tracking_from_logs

    row = {k: spec.get(k, "") for k in COLUMNS}
    row["robot"] = Path(str(spec.get("robot", "table1"))).stem
    t0 = time.perf_counter()
    try:
        qd = MakeQuadrupedDiagram(scenario_for(spec))
        res = SimulateQuadruped(qd)
        # The true state against the reference: the definition `qmpc run` reports too.
        err = tracking_from_logs(res.logs)["errors"]
        row.update({
            "fell": bool(res.fell),
            "fall_time_s": "" if res.fall_time_s is None else round(res.fall_time_s, 4),
            "mpc_fallbacks": res.mpc_fallbacks,
            "torque_faults": int(res.logs["torque_info"]["x"][-1, 0]),
            "error": "",
        })
        for k in ("x", "y", "z", "roll", "pitch", "yaw"):
            row[f"err_{k}_max"] = round(err[k]["max"], 5)
        row["err_x_mean"] = round(err["x"]["mean"], 5)
        row["err_y_mean"] = round(err["y"]["mean"], 5)
    except Exception as e:  # a crashed run is a result of the sweep, not its end
        row.update({"fell": "", "error": f"{type(e).__name__}: {e}"[:200]})
    row["wall_time_s"] = round(time.perf_counter() - t0, 3)
    return row


def read_rows(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def run_sweep(specs: list[dict], out_dir: Path, *, executor: Executor | None = None,
              jobs: int = 2, progress=None) -> list[dict]:
    """Run the specs not yet in ``out_dir/runs.csv``, appending a row as each finishes.

    Args:
        specs: from :func:`make_specs`.
        out_dir: output folder (created).
        executor: any ``concurrent.futures.Executor`` (:func:`drake_qmpc.engines.make_engine`:
            local processes or Ray; Dask's); local processes (``jobs`` of them) if None.
        progress: optional callable(done, total).

    Returns:
        All rows of runs.csv (old and new).
    """
    columns = GRID_COLUMNS if specs and specs[0].get("kind") == "grid" else COLUMNS
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "runs.csv"
    done = {r["run_id"] for r in read_rows(csv_path) if not r.get("error")}
    todo = [s for s in specs if s["run_id"] not in done]
    new_file = not csv_path.is_file()
    if not new_file:
        with csv_path.open(newline="") as f:
            header = next(csv.reader(f), None)
        if header is not None and tuple(header) != columns:
            raise ConfigError(f"{csv_path}: its columns are not this sweep's (another kind "
                              f"of sweep, or an older version?); choose another --out folder")
        new_file = header is None
    own = executor is None
    if own and todo:
        # Spawned, not forked: forking a process that holds threads can deadlock the child
        # (Python 3.12+ warns; 3.14 no longer forks by default).
        executor = ProcessPoolExecutor(max_workers=max(1, jobs),
                                       mp_context=multiprocessing.get_context("spawn"))
    try:
        with csv_path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            if new_file:
                writer.writeheader()
            futures = [executor.submit(run_any_spec, s) for s in todo] if todo else []
            for i, fut in enumerate(as_completed(futures), 1):
                writer.writerow(fut.result())
                f.flush()
                if progress:
                    progress(i, len(todo))
    finally:
        if own and todo:
            executor.shutdown()
    return read_rows(csv_path)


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
            "robot": robot, "controller": controller, "mode": mode, "condition": condition, "runs": len(rs),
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
        lines.append(f'| {c["robot"]} | {c["controller"]} | {c["mode"]} | {c["condition"]} | {c["runs"]} | '
                     f'{100 * c["survival_rate"]:.0f}% | {e} |')
    lines += ["", "| robot/controller/mode/direction | largest survived push [N s] | smallest "
              "failed [N s] |", "|---|---|---|"]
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
    from pydrake.common.yaml import yaml_load_typed

    try:
        cfg = yaml_load_typed(schema=SweepConfig, filename=str(path), defaults=SweepConfig())
    except Exception as err:
        raise ConfigError(f"{path}: {err}") from err
    cfg.validate()
    return cfg


# --------------------------------------------------------------------------------------
# A grid over any field of any scenario file
# --------------------------------------------------------------------------------------

#: Columns of a grid sweep's runs.csv: the run, its grid point (``point``: the fields set,
#: JSON), then the results as the built-in sweep's.
GRID_COLUMNS = (
    "run_id", "scenario", "robot", "controller", "point", "noise_seed", "duration_s", "fell",
    "fall_time_s", "err_x_max", "err_y_max", "err_z_max", "err_roll_max", "err_pitch_max",
    "err_yaw_max", "err_x_mean", "err_y_mean", "err_z_mean", "err_roll_mean",
    "err_pitch_mean", "err_yaw_mean", "mpc_fallbacks", "torque_faults", "wall_time_s", "error",
)


def _field_types(obj) -> dict[str, object]:
    from drake_qmpc.yaml_schema import fields_of

    return fields_of(type(obj)) or {}


def set_field(obj, path: str, value, *, where: str = "grid"):
    """``obj`` (a scenario or one of its sections) with the field at dotted ``path`` set to
    ``value`` (a parsed YAML value), checked against the field's type.

    Raises:
        ConfigError: ``grid: PATH: unknown key (known: ...)`` or the type problem, naming
            the field.
    """
    from pydrake.common.yaml import yaml_dump, yaml_load_typed

    from drake_qmpc.yaml_schema import check_yaml, fields_of

    def go(node, schema, parts, done):
        key, rest = parts[0], parts[1:]
        here = f"{done}.{key}" if done else key
        if isinstance(node, dict):
            import typing

            args = typing.get_args(schema)
            child_schema = args[1] if len(args) == 2 else object
            child = node.get(key)
            if rest:
                if child is None:
                    raise ConfigError(f"{where}: {here}: no such entry (known: "
                                      f"{', '.join(map(str, node)) or '(none)'})")
                new = go(child, child_schema, rest, here)
            else:
                problem = check_yaml(value, child_schema, here) if child_schema is not object \
                    else None
                if problem:
                    raise ConfigError(f"{where}: {problem}")
                new = value
            return {**node, key: new}
        fields = _field_types(node)
        if key not in fields:
            raise ConfigError(f"{where}: {here}: unknown key (known: {', '.join(fields)})")
        if rest:
            return dataclasses.replace(node, **{key: go(getattr(node, key), fields[key], rest,
                                                        here)})
        problem = check_yaml(value, fields[key], here)
        if problem:
            raise ConfigError(f"{where}: {problem}")
        old = getattr(node, key)
        if fields_of(type(old)) is not None and isinstance(value, dict):
            new = yaml_load_typed(schema=type(old), data=yaml_dump(value), defaults=old)
        elif fields[key] is float and isinstance(value, int):
            new = float(value)
        else:
            new = value
        return dataclasses.replace(node, **{key: new})

    return go(obj, type(obj), path.split("."), "")


def grid_scenario(spec: dict):
    """The scenario of a grid run: the file, the controller, the grid point's fields (a
    field under ``variants`` before the controller's overlay is resolved, any other after,
    so it holds for the run whatever the variant's own set says), duration and noise."""
    from drake_qmpc.core.estimation import SensorNoise
    from drake_qmpc.scenario import load_scenario

    overlays = [spec["weights"]] if spec.get("weights") else []
    sc = load_scenario(spec["scenario"], robot=spec.get("robot"), overlays=overlays)
    point = spec["point"]
    for path, value in point.items():
        if ".variants." in f".{path}.":
            sc = set_field(sc, path, value)
    sc = sc.with_controller(spec["controller"])
    for path, value in point.items():
        if ".variants." not in f".{path}.":
            sc = set_field(sc, path, value)
    if spec.get("duration_s"):
        sc = dataclasses.replace(sc, duration=float(spec["duration_s"]))
    if spec["noise_seed"] >= 0:
        p, o, w, v = spec["noise_levels"]
        sc = dataclasses.replace(sc, sensor_noise=SensorNoise(
            position=p, orientation=o, angular_velocity=w, linear_velocity=v,
            seed=spec["noise_seed"]))
    try:
        sc.validate()
    except ConfigError as err:
        raise ConfigError(f"grid point {json.dumps(point)}: {err}") from None
    return sc


def parse_grid_option(text: str) -> tuple[str, list]:
    """``FIELD=[v1, v2, ...]`` (YAML flow list) -> (FIELD, values)."""
    import yaml

    field_, eq, values = text.partition("=")
    if not eq or not field_.strip():
        raise ConfigError(f"--grid {text!r}: expected FIELD=[VALUE, ...], e.g. "
                          f"mpc.horizon=[5,10]")
    try:
        parsed = yaml.safe_load(values)
    except yaml.YAMLError:
        raise ConfigError(f"--grid {field_}: the values are not valid YAML: {values!r}") from None
    if not isinstance(parsed, list) or not parsed:
        raise ConfigError(f"--grid {field_}: expected a non-empty list of values, got {values!r}")
    return field_.strip(), parsed


def load_grid_file(path: str | Path) -> dict[str, list]:
    """A grid YAML: a mapping of dotted field paths to lists of values."""
    import yaml

    try:
        raw = yaml.safe_load(Path(path).read_text())
    except OSError as err:
        raise ConfigError(f"--grid-file {path}: cannot read it ({err.strerror})") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"--grid-file {path}: invalid YAML ({str(err).splitlines()[0]})") \
            from None
    if not isinstance(raw, dict):
        raise ConfigError(f"--grid-file {path}: expected a mapping of FIELD: [values]")
    for k, v in raw.items():
        if not isinstance(v, list) or not v:
            raise ConfigError(f"--grid-file {path}: {k}: expected a non-empty list of values")
    return {str(k): v for k, v in raw.items()}


def make_grid_specs(scenario: str, grid: dict[str, list], *, controllers=("proposed",),
                    robot: str | None = None, duration: float | None = None,
                    noise_seeds=(-1,), noise_levels=(0.002, 0.005, 0.05, 0.02),
                    weights: dict | None = None) -> list[dict]:
    """The runs of a grid (the cartesian product of ``grid``'s values) x controllers x
    noise seeds (-1: no noise) on one scenario file; every point is built (not run) here,
    so a bad field or value is a ConfigError before anything runs. ``weights``: a parsed
    ``--weights`` overlay (:func:`drake_qmpc.scenario.read_overlay`) under every run."""
    import itertools

    from drake_qmpc.scenario import list_scenarios

    name = str(scenario)
    if Path(name).suffix:  # a file: by absolute path, so every worker finds it
        name = str(Path(name).resolve())
    elif name not in list_scenarios():
        from drake_qmpc.scenario import load_scenario

        load_scenario(name)  # the unknown-scenario message
    if duration is not None and not duration > 0:
        raise ConfigError(f"--duration must be > 0, got {duration}")
    keys = list(grid)
    specs = []
    for controller in controllers:
        for values in itertools.product(*(grid[k] for k in keys)) if keys else [()]:
            point = dict(zip(keys, values))
            for seed in noise_seeds:
                spec = {"kind": "grid", "scenario": name, "robot": robot,
                        "controller": controller, "point": point, "duration_s": duration,
                        "noise_seed": int(seed), "noise_levels": list(noise_levels)}
                if weights:  # a --weights overlay is part of the run (and of its id)
                    spec["weights"] = weights
                spec["run_id"] = run_id(spec)
                specs.append(spec)
    checked = set()
    for s in specs:  # each point and controller once
        key = (s["controller"], json.dumps(s["point"], sort_keys=True))
        if key not in checked:
            checked.add(key)
            grid_scenario(s)
    return specs


def run_grid_spec(spec: dict) -> dict:
    """Run one grid spec and return its row (never raises)."""
    from drake_qmpc.diagram import MakeQuadrupedDiagram, SimulateQuadruped
    from drake_qmpc.run.metrics import tracking_from_logs

    row = {k: "" for k in GRID_COLUMNS}
    row.update(run_id=spec["run_id"], scenario=Path(spec["scenario"]).stem,
               robot=spec.get("robot") or "", controller=spec["controller"],
               point=json.dumps(spec["point"], sort_keys=True), noise_seed=spec["noise_seed"],
               duration_s=spec.get("duration_s") or "")
    t0 = time.perf_counter()
    try:
        sc = grid_scenario(spec)
        res = SimulateQuadruped(MakeQuadrupedDiagram(sc))
        err = tracking_from_logs(res.logs)["errors"]
        row.update(robot=Path(sc.robot).stem, duration_s=round(sc.sim_duration(), 4),
                   fell=bool(res.fell),
                   fall_time_s="" if res.fall_time_s is None else round(res.fall_time_s, 4),
                   mpc_fallbacks=res.mpc_fallbacks,
                   torque_faults=int(res.logs["torque_info"]["x"][-1, 0]))
        for k in ("x", "y", "z", "roll", "pitch", "yaw"):
            row[f"err_{k}_max"] = round(err[k]["max"], 5)
            row[f"err_{k}_mean"] = round(err[k]["mean"], 5)
    except Exception as e:  # noqa: BLE001  a crashed run is a row, not the end
        row.update(fell="", error=f"{type(e).__name__}: {e}"[:200])
    row["wall_time_s"] = round(time.perf_counter() - t0, 3)
    return row


def run_any_spec(spec: dict) -> dict:
    """A built-in sweep's spec or a grid's."""
    return run_grid_spec(spec) if spec.get("kind") == "grid" else run_spec(spec)


def summarize_grid(rows: list[dict]) -> dict:
    """Per controller and grid point: runs, falls, mean of each max error over the runs."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if not r.get("error"):
            groups.setdefault((r["scenario"], r["controller"], r["point"]), []).append(r)
    points = []
    for (scenario, controller, point), rs in sorted(groups.items()):
        ok = [r for r in rs if str(r["fell"]).lower() != "true"]
        points.append({"scenario": scenario, "controller": controller, "point": json.loads(point),
                       "runs": len(rs), "falls": len(rs) - len(ok),
                       **{f"mean_err_{k}_max": float(np.mean([float(r[f"err_{k}_max"])
                                                              for r in ok])) if ok else None
                          for k in ("x", "y", "z", "roll", "pitch", "yaw")}})
    return {"runs": len(rows), "errors": sum(bool(r.get("error")) for r in rows),
            "points": points}


def write_grid_summary(rows: list[dict], out_dir: Path) -> dict:
    summary = summarize_grid(rows)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    keys = ("x", "y", "z", "roll", "pitch", "yaw")
    lines = ["| scenario | controller | point | runs | falls | " +
             " | ".join(f"{k} max" for k in keys) + " |",
             "|---|---|---|---|---|" + "---|" * len(keys)]
    for p in summary["points"]:
        errs = " | ".join("-" if p[f"mean_err_{k}_max"] is None else f'{p[f"mean_err_{k}_max"]:.4f}'
                          for k in keys)
        lines.append(f'| {p["scenario"]} | {p["controller"]} | {json.dumps(p["point"])} | '
                     f'{p["runs"]} | {p["falls"]} | {errs} |')
    (out_dir / "summary.md").write_text("\n".join(lines) + "\n")
    return summary
