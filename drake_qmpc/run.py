"""Run one scenario for one or both controllers and write its artefacts.

The artefacts of a run (``RunScenario``) in its output folder ``DIR``:

- ``metrics.json``: what the paper reports in Sec. IV (maximum and mean tracking errors of
  x, y, z, roll, pitch, yaw; MPC solve-time statistics), whether and when the robot fell,
  the simulated and wall-clock times (see :func:`run_metrics`);
- ``log.npz``: every logged signal as ``<name>_t`` (N,) and ``<name>_x`` (N, n) arrays, and
  ``columns``, a JSON string naming the columns of each ``<name>_x``;
- ``scenario.yaml``: the scenario exactly as run (controller, duration, seed applied);
- PNG plots in the style of the paper's Figs. 4-7 (:mod:`drake_qmpc.plots`);
- ``replay.html``: a self-contained Meshcat recording of the run (unless ``replay=False``).

With ``controller="both"`` the folder holds ``proposed/`` and ``convex/`` (each as above), the
plots of both controllers on the same axes, and ``summary.json`` (both metrics).

Output is staged: everything is written into a hidden sibling folder that is renamed to
``DIR`` only when complete, so an interrupted or failed run never leaves a partial result that
looks real. A run in which the robot falls is a result, and is written with ``fell: true``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager, nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Self

import numpy as np

from drake_qmpc.core.leg_kinematics import LEG_NAMES
from drake_qmpc.core.metrics import solve_time_stats, tracking_errors
from drake_qmpc.errors import ConfigError, QmpcError
from drake_qmpc.plots import new_solve_rows, write_plots
from drake_qmpc.robot import JOINT_NAMES
from drake_qmpc.scenario import CONTROLLERS, Scenario, load_scenario

__all__ = [
    "CONTROLLER_CHOICES",
    "ControllerRun",
    "OutputDirError",
    "RunOutcome",
    "RunScenario",
    "StagedDir",
    "controllers_of",
    "default_out_dir",
    "format_summary",
    "log_columns",
    "prepare_scenario",
    "run_metrics",
    "solve_stats_from_logs",
    "tracking_from_logs",
]

#: Values of ``--controller``: one of the two MPC variants, or both one after the other.
CONTROLLER_CHOICES = (*CONTROLLERS, "both")

#: A progress reporter: called with (controller, duration [s]) before a simulation, it
#: returns a context manager that yields the callback SimulateQuadruped calls with t [s].
ProgressFactory = Callable[[str, float], AbstractContextManager[Callable[[float], None]]]

# Files that mark a folder as the output of an earlier run (so it may be replaced).
_RUN_MARKERS = ("metrics.json", "summary.json")


class OutputDirError(QmpcError):
    """The output folder cannot be created or written, or holds something else."""


# --------------------------------------------------------------------------------------
# Inputs
# --------------------------------------------------------------------------------------


def controllers_of(choice: str) -> tuple[str, ...]:
    """``"proposed"``, ``"convex"`` or ``"both"`` -> the controllers to run, in order.

    Raises:
        ConfigError: for any other value.
    """
    if choice == "both":
        return CONTROLLERS
    if choice in CONTROLLERS:
        return (choice,)
    raise ConfigError(
        f"unknown controller {choice!r}; choose one of {', '.join(CONTROLLER_CHOICES)}"
    )


def prepare_scenario(
    name_or_path: str | Path, *, duration: float | None = None, seed: int | None = None
) -> tuple[Scenario, str]:
    """Load a scenario and apply the command-line overrides.

    Args:
        name_or_path: a scenario name from ``diagrams/`` or a path to a YAML file.
        duration: simulated time [s] replacing the scenario's, > 0; None keeps it.
        seed: the seed of the estimator noise (``sensor_noise.seed``), >= 0; None keeps it.

    Returns:
        The validated scenario (its reference built once to check its parameters), and the
        label naming its output folder: the name, or the file's stem for a path (so a copied
        file that kept another scenario's ``name`` does not overwrite that one's results).

    Raises:
        ConfigError: unknown scenario, bad file or key, bad duration or seed.
    """
    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        raise ConfigError(f"--duration must be a positive number of seconds, got {duration}")
    if seed is not None and (int(seed) != seed or seed < 0):
        raise ConfigError(f"--seed must be a nonnegative integer, got {seed}")
    scenario = load_scenario(name_or_path)
    if duration is not None:
        scenario = dataclasses.replace(scenario, duration=float(duration))
    if seed is not None:
        scenario = dataclasses.replace(
            scenario, sensor_noise=dataclasses.replace(scenario.sensor_noise, seed=int(seed))
        )
    scenario.validate()
    scenario.make_reference()  # fail now, not after the output folder exists
    label = Path(name_or_path).stem if Path(name_or_path).suffix else str(name_or_path)
    return scenario, label


def default_out_dir(label: str, choice: str) -> Path:
    """``runs/<scenario>/<controller>`` (``runs/<scenario>/both`` for both), relative to cwd."""
    return Path("runs") / label / choice


# --------------------------------------------------------------------------------------
# Metrics
# --------------------------------------------------------------------------------------


def tracking_from_logs(logs: dict[str, dict[str, np.ndarray]]) -> dict[str, dict[str, float]]:
    """Max and mean absolute errors of the estimated body state against the reference.

    Uses the estimator's ``body_state`` (as the paper plots the estimated state) and the
    ``body_reference`` interpolated at its sample times; angles are compared wrapped
    (:func:`drake_qmpc.core.metrics.tracking_errors`).

    Returns:
        ``{"x": {"max", "mean"}, ..., "yaw": {...}}`` [m, rad]; empty if nothing was logged.
    """
    t = np.asarray(logs["body_state"]["t"], dtype=float)
    x = np.asarray(logs["body_state"]["x"], dtype=float)
    ref_t = np.asarray(logs["body_reference"]["t"], dtype=float)
    ref_x = np.asarray(logs["body_reference"]["x"], dtype=float)
    if t.size == 0 or ref_t.size == 0:
        return {}
    if ref_t.shape == t.shape and np.array_equal(ref_t, t):
        ref = ref_x
    else:  # the reference's yaw is continuous, so interpolating it is safe
        ref = np.column_stack([np.interp(t, ref_t, ref_x[:, j]) for j in range(6)])
    return tracking_errors(t, x[:, 0:3], x[:, 3:6], ref[:, 0:3], ref[:, 3:6])


def solve_stats_from_logs(logs: dict[str, dict[str, np.ndarray]]) -> dict:
    """MPC solve-time statistics (:func:`~drake_qmpc.core.metrics.solve_time_stats`) from
    the ``solve_info`` log: one entry per logged solve, fallbacks counted from its flags."""
    info = np.asarray(logs["solve_info"]["x"], dtype=float).reshape(-1, 10)
    new = new_solve_rows(info)
    return solve_time_stats(info[new, 0], int(np.count_nonzero(info[new, 1] > 0.5)))


def run_metrics(result, *, scenario: Scenario, controller: str) -> dict:
    """The content of ``metrics.json`` for one simulated controller.

    Args:
        result: a :class:`drake_qmpc.diagram.SimulationResult` (only its fields are read).
        scenario: the scenario as simulated.
        controller: ``"proposed"`` or ``"convex"``.

    Returns:
        A JSON-ready dict: ``scenario``, ``controller``, ``fell``, ``fall_time_s``,
        ``sim_time_s``, ``wall_time_s``, ``rtf`` (real-time factor, sim / wall),
        ``tracking`` (:func:`tracking_from_logs`), ``mpc`` (:func:`solve_stats_from_logs`),
        and the settings that matter to compare runs (horizon, dt, seed, duration).
    """
    wall = float(result.wall_time_s)
    torque_info = np.asarray(result.logs.get("torque_info", {}).get("x", np.zeros((0, 2))))
    return {
        "scenario": scenario.name,
        "controller": controller,
        "fell": bool(result.fell),
        "fall_time_s": None if result.fall_time_s is None else float(result.fall_time_s),
        "duration_s": float(scenario.sim_duration()),
        "sim_time_s": float(result.sim_time_s),
        "wall_time_s": wall,
        "rtf": float(result.sim_time_s) / wall if wall > 0 else None,
        "tracking": tracking_from_logs(result.logs),
        "mpc": solve_stats_from_logs(result.logs),
        "torque_faults": int(torque_info[-1, 0]) if torque_info.size else 0,
        "horizon": int(scenario.mpc.horizon),
        "mpc_dt_s": float(scenario.mpc.dt),
        "seed": int(scenario.sensor_noise.seed),
    }


# --------------------------------------------------------------------------------------
# Log file
# --------------------------------------------------------------------------------------


def log_columns(name: str, width: int) -> list[str]:
    """Names of the ``width`` columns of the log ``name`` (layouts of drake_qmpc.diagram)."""
    xyz = ("x", "y", "z")
    body = [*xyz, "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz"]
    per_leg = [f"{leg}_{a}" for leg in LEG_NAMES for a in xyz]
    names = {
        "plant_state": [
            "qw",
            "qx",
            "qy",
            "qz",
            *xyz,
            *JOINT_NAMES,
            "wx",
            "wy",
            "wz",
            "vx",
            "vy",
            "vz",
            *(f"{j}_dot" for j in JOINT_NAMES),
        ],
        "body_state": body,
        "body_reference": body,
        "contact_forces": [f"f_{c}" for c in per_leg],
        "solve_info": [
            "solve_time_s",
            "fallback",
            "n_vars",
            "iterations",
            "n_solves",
            "n_fallbacks",
            *(f"stance_{leg}" for leg in LEG_NAMES),
        ],
        "joint_torques": [f"{j}_tau" for j in JOINT_NAMES],
        "torque_info": ["fault_count", "fault_flag"],
        "leg_reference": [
            *(f"{j}_ref" for j in JOINT_NAMES),
            *(f"{j}_dot_ref" for j in JOINT_NAMES),
            *(f"p_BF_{c}_ref" for c in per_leg),
            *(f"v_BF_{c}_ref" for c in per_leg),
            *(f"stance_{leg}" for leg in LEG_NAMES),
        ],
        "body_contact": ["body_contact"],
    }.get(name, [])
    return names if len(names) == width else [f"{name}_{i}" for i in range(width)]


def _write_log(path: Path, logs: dict[str, dict[str, np.ndarray]]) -> None:
    arrays: dict[str, np.ndarray] = {}
    columns = {}
    for name, log in logs.items():
        x = np.asarray(log["x"], dtype=float)
        arrays[f"{name}_t"] = np.asarray(log["t"], dtype=float)
        arrays[f"{name}_x"] = x
        columns[name] = log_columns(name, x.shape[1] if x.ndim == 2 else 0)
    np.savez_compressed(path, columns=np.array(json.dumps(columns)), **arrays)


# --------------------------------------------------------------------------------------
# Staged output folder
# --------------------------------------------------------------------------------------


class StagedDir:
    """A folder built under a hidden temporary name and renamed into place when complete.

    Opening it checks that ``final`` can be written (creating missing parents) and creates
    the staging folder next to it, so an unwritable output fails before any work is done.
    :meth:`commit` replaces ``final`` (if it holds an earlier run) with the staged folder;
    leaving the ``with`` block without committing deletes the staged folder and any
    parents this created.

    Raises:
        OutputDirError: ``final`` is not a folder, is a non-empty folder that does not hold
            an earlier run, or cannot be created or written.
    """

    def __init__(self, final: Path):
        self.final = Path(final)  # as given, for messages
        self._final = Path(os.path.abspath(final))  # "." and ".." resolved
        self.path: Path | None = None
        self._created: list[Path] = []

    def __enter__(self) -> Self:
        final, shown = self._final, self.final
        try:
            if final.exists() or final.is_symlink():
                if not final.is_dir():
                    raise OutputDirError(f"--out {shown} exists and is not a folder")
                entries = [p.name for p in final.iterdir()]
                if entries and not any(m in entries for m in _RUN_MARKERS):
                    raise OutputDirError(
                        f"--out {shown} is a non-empty folder that does not hold "
                        "a qmpc run; refusing to replace it"
                    )
                if not os.access(final, os.W_OK | os.X_OK):
                    raise OutputDirError(f"--out {shown} is not writable")
            missing = []
            parent = final.parent
            while not parent.exists():
                missing.append(parent)
                parent = parent.parent
            for folder in reversed(missing):
                folder.mkdir()
                self._created.append(folder)
            self.path = Path(tempfile.mkdtemp(prefix=f".{final.name}.partial-", dir=final.parent))
        except OSError as err:
            self._remove_created()
            raise OutputDirError(f"cannot write --out {shown}: {err.strerror or err}") from err
        return self

    def commit(self) -> Path:
        """Move the staged folder to ``final`` (replacing an earlier run there)."""
        assert self.path is not None
        final = self._final
        os.chmod(self.path, 0o777 & ~_umask())  # mkdtemp makes it 0700
        try:
            if final.exists():
                old = Path(tempfile.mkdtemp(prefix=f".{final.name}.old-", dir=final.parent))
                os.replace(final, old / final.name)
                try:
                    os.replace(self.path, final)
                except OSError:
                    os.replace(old / final.name, final)  # put the earlier run back
                    raise
                finally:
                    shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(self.path, final)
        except OSError as err:
            raise OutputDirError(f"cannot write --out {self.final}: {err.strerror or err}") from err
        self.path = None
        self._created = []
        return self.final

    def __exit__(self, *exc) -> None:
        if self.path is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            self.path = None
            self._remove_created()

    def _remove_created(self) -> None:
        for folder in reversed(self._created):
            try:
                folder.rmdir()
            except OSError:
                break
        self._created = []


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# --------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------


@dataclass
class ControllerRun:
    """One controller's simulation and what was computed from it."""

    controller: str
    scenario: Scenario
    result: object  # drake_qmpc.diagram.SimulationResult
    metrics: dict
    replay_html: str | None = None


@dataclass
class RunOutcome:
    """Where a run was written, and each controller's run."""

    out_dir: Path
    runs: dict[str, ControllerRun]


@contextmanager
def _quiet_drake_info() -> Iterator[None]:
    """Hide Drake's "Meshcat listening at http://..." line: the replay is a file, not a URL."""
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        yield
    finally:
        logger.setLevel(level)


def _frame_camera(meshcat, scenario: Scenario) -> None:
    """Aim the replay's camera at the reference path, from the front left and above.

    Meshcat's default camera stands far off; this one sees the whole path (the 2 m walk,
    the 1 m circle) and the robot large enough to see its legs.
    """
    ref = scenario.make_reference()
    p = ref.eval_many(ref.times[:: max(1, ref.times.size // 500)]).p_WC
    lo, hi = p.min(axis=0), p.max(axis=0)
    center = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.2])
    reach = max(1.2, 0.9 * float(np.max(hi[:2] - lo[:2])))
    meshcat.SetCameraPose(center + reach * np.array([0.9, -1.3, 0.8]), center)


def _simulate(
    scenario: Scenario, controller: str, *, replay: bool, progress: ProgressFactory | None
) -> ControllerRun:
    from drake_qmpc.diagram import MakeQuadrupedDiagram, SimulateQuadruped

    meshcat = None
    if replay:
        from pydrake.geometry import Meshcat, MeshcatParams

        with _quiet_drake_info():
            meshcat = Meshcat(MeshcatParams(host="localhost"))
        _frame_camera(meshcat, scenario)
    qd = MakeQuadrupedDiagram(scenario, meshcat=meshcat)
    reporter = progress(controller, qd.duration) if progress is not None else nullcontext(None)
    with reporter as update:
        result = SimulateQuadruped(qd, progress=update)
        if update is not None:
            update(result.sim_time_s)
    # The Meshcat's server stops when the diagram and this function release it.
    html = meshcat.StaticHtml() if meshcat is not None else None
    return ControllerRun(
        controller=controller,
        scenario=scenario,
        result=result,
        metrics=run_metrics(result, scenario=scenario, controller=controller),
        replay_html=html,
    )


def _write_json(path: Path, content: dict) -> None:
    path.write_text(json.dumps(content, indent=2, allow_nan=False) + "\n")


def _write_controller(folder: Path, run: ControllerRun) -> None:
    from pydrake.common.yaml import yaml_dump_typed

    folder.mkdir(exist_ok=True)
    _write_json(folder / "metrics.json", run.metrics)
    _write_log(folder / "log.npz", run.result.logs)
    (folder / "scenario.yaml").write_text(yaml_dump_typed(run.scenario))
    write_plots(
        {run.controller: run.result.logs},
        folder,
        scenario=run.scenario.name,
        fall_times={run.controller: run.result.fall_time_s},
    )
    if run.replay_html is not None:
        (folder / "replay.html").write_text(run.replay_html)


def RunScenario(
    scenario: str | Path,
    *,
    controller: str = "proposed",
    out: str | Path | None = None,
    duration: float | None = None,
    replay: bool = True,
    seed: int | None = None,
    progress: ProgressFactory | None = None,
) -> RunOutcome:
    """Simulate a scenario with one or both controllers and write the artefacts.

    Args:
        scenario: a scenario name from ``diagrams/`` or a path to a YAML file.
        controller: ``"proposed"``, ``"convex"`` or ``"both"``.
        out: output folder; by default :func:`default_out_dir`.
        duration: simulated time [s] replacing the scenario's.
        replay: record the run in a Meshcat and write ``replay.html``.
        seed: the seed of the estimator noise (``sensor_noise.seed``).
        progress: optional progress reporter (see :data:`ProgressFactory`).

    Returns:
        The output folder and each controller's run.

    Raises:
        ConfigError: bad scenario, controller, duration or seed (nothing is written).
        OutputDirError: the output folder cannot be written (nothing is written).
    """
    controllers = controllers_of(controller)
    sc, label = prepare_scenario(scenario, duration=duration, seed=seed)
    out_dir = Path(out) if out is not None else default_out_dir(label, controller)
    runs: dict[str, ControllerRun] = {}
    with StagedDir(out_dir) as stage:
        single = len(controllers) == 1
        for c in controllers:
            runs[c] = _simulate(sc.with_controller(c), c, replay=replay, progress=progress)
            _write_controller(stage.path if single else stage.path / c, runs[c])
        if not single:
            write_plots(
                {c: r.result.logs for c, r in runs.items()},
                stage.path,
                scenario=sc.name,
                fall_times={c: r.result.fall_time_s for c, r in runs.items()},
            )
            _write_json(stage.path / "summary.json", {c: r.metrics for c, r in runs.items()})
        stage.commit()
    return RunOutcome(out_dir=out_dir, runs=runs)


# --------------------------------------------------------------------------------------
# Summary
# --------------------------------------------------------------------------------------


def _fmt(value, spec: str) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return format(value, spec)


def format_summary(metrics: dict[str, dict]) -> str:
    """A one-screen table of the metrics, one column per controller.

    Args:
        metrics: controller -> the :func:`run_metrics` dict.
    """
    rows: list[tuple[str, list[str]]] = []
    cols = list(metrics.values())

    def row(label: str, get, spec: str = ".3f") -> None:
        rows.append((label, [_fmt(get(m), spec) for m in cols]))

    row("fell", lambda m: m["fell"])
    row("fall time [s]", lambda m: m["fall_time_s"], ".2f")
    row("sim time [s]", lambda m: m["sim_time_s"], ".2f")
    row("wall time [s]", lambda m: m["wall_time_s"], ".1f")
    row("real-time factor", lambda m: m["rtf"], ".2f")
    for key, unit in (
        ("x", "m"),
        ("y", "m"),
        ("z", "m"),
        ("roll", "rad"),
        ("pitch", "rad"),
        ("yaw", "rad"),
    ):
        row(
            f"{key} error max/mean [{unit}]",
            lambda m, k=key: (
                None
                if k not in m["tracking"]
                else f"{m['tracking'][k]['max']:.3f} / {m['tracking'][k]['mean']:.3f}"
            ),
            "s",
        )
    row("MPC solves", lambda m: m["mpc"]["solves"], "d")
    row(
        "solve mean/p50 [ms]",
        lambda m: (
            None
            if m["mpc"]["mean_ms"] is None
            else f"{m['mpc']['mean_ms']:.3f} / {m['mpc']['p50_ms']:.3f}"
        ),
        "s",
    )
    row(
        "solve p99/max [ms]",
        lambda m: (
            None
            if m["mpc"]["p99_ms"] is None
            else f"{m['mpc']['p99_ms']:.3f} / {m['mpc']['max_ms']:.3f}"
        ),
        "s",
    )
    row("solves < 0.1 ms", lambda m: m["mpc"]["frac_under_0_1ms"], ".1%")
    row("fallbacks", lambda m: m["mpc"]["fallbacks"], "d")
    head = ["", *metrics]
    w0 = max(len(r[0]) for r in rows)
    widths = [max(len(head[i + 1]), *(len(r[1][i]) for r in rows)) for i in range(len(cols))]
    lines = ["  ".join([" " * w0, *(h.rjust(w) for h, w in zip(head[1:], widths))])]
    lines.append("-" * len(lines[0]))
    for label, values in rows:
        lines.append("  ".join([label.ljust(w0), *(v.rjust(w) for v, w in zip(values, widths))]))
    return "\n".join(lines)
