"""Grid sweep: the product of values of any fields of any scenario file.

``qmpc sweep --scenario S --grid FIELD=[...]``: the cartesian product of values of any of
the scenario's fields (dotted paths, checked against the schema,
:func:`drake_qmpc.studies.rows.set_field`), controllers and noise seeds (:func:`make_grid_specs`).
Its runs are mapped as the robustness sweep's (:func:`drake_qmpc.studies.rows.run_sweep`);
its rows have the columns :data:`COLUMNS`.
"""

import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import yaml

from drake_qmpc.errors import ConfigError
from drake_qmpc.scenario import list_scenarios, load_scenario
from drake_qmpc.studies.rows import AXES, RunPlan, run_id, run_row, scenario_of, sensor_noise
from drake_qmpc.yaml_schema import read_mapping_file

#: Columns of a grid sweep's runs.csv: the run, its grid point (``point``: the fields set,
#: JSON), then the results as the robustness sweep's.
COLUMNS = (
    "run_id", "scenario", "robot", "controller", "point", "noise_seed", "duration_s", "fell",
    "fall_time_s", "err_x_max", "err_y_max", "err_z_max", "err_roll_max", "err_pitch_max",
    "err_yaw_max", "err_x_mean", "err_y_mean", "err_z_mean", "err_roll_mean",
    "err_pitch_mean", "err_yaw_mean", "mpc_fallbacks", "torque_faults", "wall_time_s", "error",
)


def plan_of(spec: dict) -> RunPlan:
    """A grid run as :func:`drake_qmpc.studies.rows.run_row` runs it: the file, the
    controller, the grid point's fields (a field under ``variants`` before the controller's
    variant settings are resolved, any other after, so it holds for the run whatever the
    variant's own settings say), duration and noise, and the scenario checked."""
    seed = spec["noise_seed"]
    return RunPlan(
        scenario=spec["scenario"], controller=spec["controller"], robot=spec.get("robot"),
        overlays=(spec["weights"],) if spec.get("weights") else (), fields=spec["point"],
        duration=spec.get("duration_s"),
        perturb=None if seed < 0 else lambda sc: dataclasses.replace(
            sc, sensor_noise=sensor_noise(spec["noise_levels"], seed)),
        check=f"grid point {json.dumps(spec['point'])}")


def parse_grid_option(text: str) -> tuple[str, list]:
    """``FIELD=[v1, v2, ...]`` (YAML flow list) -> (FIELD, values)."""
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
    """A grid YAML: a mapping of dotted field paths to lists of values.

    Raises:
        ConfigError: unreadable, not UTF-8, invalid YAML, a key given twice, not a mapping of
            non-empty lists (naming the file and the key).
    """
    raw = read_mapping_file(Path(path), "--grid-file", "grid")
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
    name = str(scenario)
    if Path(name).suffix:  # a file: by absolute path, so every worker finds it
        name = str(Path(name).resolve())
    elif name not in list_scenarios():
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
            scenario_of(plan_of(s))
    return specs


def run_spec(spec: dict) -> dict:
    """Run one grid spec and return its row (never raises)."""
    row = {k: "" for k in COLUMNS}
    row.update(run_id=spec["run_id"], scenario=Path(spec["scenario"]).stem,
               robot=spec.get("robot") or "", controller=spec["controller"],
               point=json.dumps(spec["point"], sort_keys=True), noise_seed=spec["noise_seed"],
               duration_s=spec.get("duration_s") or "")
    run = run_row(spec, plan_of)
    row.update({k: v for k, v in run.items() if k in COLUMNS})
    row["wall_time_s"] = round(run["wall_time_s"], 3)
    return row


def summarize(rows: list[dict]) -> dict:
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
                          for k in AXES}})
    return {"runs": len(rows), "errors": sum(bool(r.get("error")) for r in rows),
            "points": points}


def write_summary(rows: list[dict], out_dir: Path) -> dict:
    summary = summarize(rows)
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    lines = ["| scenario | controller | point | runs | falls | " +
             " | ".join(f"{k} max" for k in AXES) + " |",
             "|---|---|---|---|---|" + "---|" * len(AXES)]
    for p in summary["points"]:
        errs = " | ".join("-" if p[f"mean_err_{k}_max"] is None else f'{p[f"mean_err_{k}_max"]:.4f}'
                          for k in AXES)
        lines.append(f'| {p["scenario"]} | {p["controller"]} | {json.dumps(p["point"])} | '
                     f'{p["runs"]} | {p["falls"]} | {errs} |')
    (out_dir / "summary.md").write_text("\n".join(lines) + "\n")
    return summary
