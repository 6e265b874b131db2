"""One run of a study, ``spec -> row``, and the rows of a sweep on disk.

Every study (the robustness sweep, a grid sweep, a tuning trial) is a list of specs: plain,
picklable dicts that an engine (:mod:`drake_qmpc.studies.engines`) maps to rows, so a run is
a pure function of its spec. A study says what its spec means as a :class:`RunPlan` (which
scenario, what to set, how to perturb and score it), and :func:`run_row` does the rest, the
same for every study: load the scenario (with its overlays), set the plan's fields, resolve
the controller's variant, set the duration, perturb, check, build the diagram, simulate,
score. The row it returns means the same thing everywhere: its keys are the runs.csv columns
of both sweeps (:data:`RESULT_KEYS`), and each study takes its columns from it.

A sweep's rows are appended to ``runs.csv`` as they finish (:func:`run_sweep`), and a sweep
run again skips the rows already there (resume).
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import time
import typing
from collections.abc import Callable, Mapping
from concurrent.futures import Executor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.common.yaml import yaml_dump, yaml_load_typed

from drake_qmpc.core.estimation import TruthEstimatorNoise
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.run.metrics import tracking_from_logs
from drake_qmpc.scenario import Scenario, load_scenario
from drake_qmpc.simulate import SimulateQuadruped
from drake_qmpc.studies.engines import make_engine
from drake_qmpc.yaml_schema import check_yaml, fields_of

#: The axes of the tracking errors in a row (``err_<axis>_max``, ``err_<axis>_mean``).
AXES = ("x", "y", "z", "roll", "pitch", "yaw")
#: The keys of a row of :func:`run_row`: the run's robot (its file stem) and simulated time
#: [s], its outcome, the max and mean tracking errors of the true state [m, rad]
#: (drake_qmpc.run.metrics.tracking_from_logs, as `qmpc run` reports them; ``errors`` holds
#: them unrounded), the plan's score (``value``, if it has one), the error of a run that
#: crashed and the wall time [s]. A crashed run's row has only ``fell`` (``""``), ``error``
#: and ``wall_time_s``.
RESULT_KEYS = (
    "robot", "duration_s", "fell", "fall_time_s", "sim_time_s", "mpc_fallbacks",
    "torque_faults", *(f"err_{k}_{s}" for s in ("max", "mean") for k in AXES), "errors",
    "value", "error", "wall_time_s",
)


@dataclass(frozen=True)
class RunPlan:
    """One run in the terms of :func:`run_row`, as a study reads its spec."""

    # A scenario name (see `qmpc list`) or a scenario YAML file.
    scenario: str
    # The MPC variant (Scenario.with_controller).
    controller: str
    # A robot name or a robot YAML replacing the file's; None: the file's.
    robot: str | None = None
    # Partial scenarios (a parsed --weights file) deep-merged over the file, in turn.
    overlays: tuple[Mapping, ...] = ()
    # Dotted field paths and their values (set_field); a path under ``variants`` is set
    # before the variant is resolved, any other after, so it holds whatever the variant's
    # own set says.
    fields: Mapping[str, object] = field(default_factory=dict)
    # Simulated time [s]; None or 0: the scenario's.
    duration: float | None = None
    # The study's perturbations (pushes, payload, terrain, estimator noise, ...), applied
    # last, to the scenario with its variant and duration.
    perturb: Callable[[Scenario], Scenario] | None = None
    # If set, the scenario is validated and its error prefixed by this.
    check: str | None = None
    # The study's objective, ``score(scenario, row) -> value``, of a run that did not crash.
    score: Callable[[Scenario, dict], float] | None = None


def run_id(spec: dict) -> str:
    """A stable id of a run: the hash of its spec (without the id itself)."""
    payload = json.dumps({k: v for k, v in spec.items() if k != "run_id"}, sort_keys=True)
    return hashlib.sha1(payload.encode()).hexdigest()[:12]


def sensor_noise(levels, seed: int) -> TruthEstimatorNoise:
    """Estimator noise of ``levels`` (position [m], orientation [rad], angular velocity
    [rad/s], linear velocity [m/s]) and ``seed``."""
    p, o, w, v = levels
    return TruthEstimatorNoise(position=p, orientation=o, angular_velocity=w,
                               linear_velocity=v, seed=seed)


def set_field(obj, path: str, value, *, where: str = "grid"):
    """``obj`` (a scenario or one of its sections) with the field at dotted ``path`` set to
    ``value`` (a parsed YAML value), checked against the field's type.

    Raises:
        ConfigError: ``grid: PATH: unknown key (known: ...)`` or the type problem, naming
            the field.
    """
    def go(node, schema, parts, done):
        key, rest = parts[0], parts[1:]
        here = f"{done}.{key}" if done else key
        if isinstance(node, dict):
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
        fields = fields_of(type(node)) or {}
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


def scenario_of(plan: RunPlan) -> Scenario:
    """The scenario of a plan: the file (with the plan's robot and overlays), the fields
    under ``variants``, the controller's variant, the other fields, the duration, the
    perturbations, then the check.

    Raises:
        ConfigError: an unknown scenario, robot or controller, a bad field or value.
    """
    sc = load_scenario(plan.scenario, robot=plan.robot, overlays=list(plan.overlays))
    for path, value in plan.fields.items():
        if _under_variants(path):
            sc = set_field(sc, path, value)
    sc = sc.with_controller(plan.controller)
    for path, value in plan.fields.items():
        if not _under_variants(path):
            sc = set_field(sc, path, value)
    if plan.duration:
        sc = dataclasses.replace(sc, duration=float(plan.duration))
    if plan.perturb is not None:
        sc = plan.perturb(sc)
    if plan.check is not None:
        try:
            sc.validate()
        except ConfigError as err:
            raise ConfigError(f"{plan.check}: {err}") from None
    return sc


def _under_variants(path: str) -> bool:
    return ".variants." in f".{path}."


def run_row(spec: dict, plan_of: Callable[[dict], RunPlan]) -> dict:
    """Run one spec of a study (``plan_of`` reads it) and return its row (keys in
    :data:`RESULT_KEYS`). Never raises: a crashed run is a row of the study, not its end.
    """
    t0 = time.perf_counter()
    try:
        plan = plan_of(spec)
        sc = scenario_of(plan)
        # Scored from its logs, never plotted: no measured foot forces (about 8 % faster).
        res = SimulateQuadruped(MakeQuadrupedDiagram(sc, log_measured_forces=False))
        # The true state against the reference: the definition `qmpc run` reports too.
        errors = {k: {s: float(v) for s, v in e.items()}
                  for k, e in tracking_from_logs(res.logs)["errors"].items()}
        row = {"robot": Path(sc.robot).stem, "duration_s": round(sc.sim_duration(), 4),
               "fell": bool(res.fell),
               "fall_time_s": "" if res.fall_time_s is None else round(res.fall_time_s, 4),
               "sim_time_s": float(res.sim_time_s), "mpc_fallbacks": res.mpc_fallbacks,
               "torque_faults": int(res.logs["torque_info"]["x"][-1, 0])}
        for stat in ("max", "mean"):
            for k in AXES:
                row[f"err_{k}_{stat}"] = round(errors[k][stat], 5)
        row["errors"] = errors
        if plan.score is not None:
            row["value"] = plan.score(sc, row)
        row["error"] = ""
    except Exception as e:  # noqa: BLE001  a crashed run is a row, not the end
        row = {"fell": "", "error": f"{type(e).__name__}: {e}"[:200]}
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def read_rows(path: Path) -> list[dict]:
    """The rows of a runs.csv (none if it does not exist)."""
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def run_sweep(specs: list[dict], out_dir: Path, *, row: Callable[[dict], dict],
              columns: tuple[str, ...], executor: Executor | None = None, jobs: int = 2,
              progress=None) -> list[dict]:
    """Run the specs not yet in ``out_dir/runs.csv``, appending a row as each finishes.

    Args:
        specs: a sweep's specs (:func:`drake_qmpc.studies.robustness.make_specs`,
            :func:`drake_qmpc.studies.grid.make_grid_specs`).
        out_dir: output folder (created).
        row: the study's ``spec -> row`` (a module-level function, so that it pickles).
        columns: the study's runs.csv columns.
        executor: any ``concurrent.futures.Executor`` (:func:`drake_qmpc.studies.engines.
            make_engine`: local processes or Ray; Dask's); local processes (``jobs`` of
            them) if None.
        progress: optional callable(done, total).

    Returns:
        All rows of runs.csv (old and new).

    Raises:
        ConfigError: runs.csv holds other columns (another kind of sweep, an older version).
    """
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
        executor = make_engine("local", jobs=max(1, jobs))
    try:
        with csv_path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            if new_file:
                writer.writeheader()
            futures = [executor.submit(row, s) for s in todo] if todo else []
            for i, fut in enumerate(as_completed(futures), 1):
                writer.writerow(fut.result())
                f.flush()
                if progress:
                    progress(i, len(todo))
    finally:
        if own and todo:
            executor.shutdown()
    return read_rows(csv_path)
