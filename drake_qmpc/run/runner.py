"""Run one scenario for one or both controllers and write its artefacts (:func:`RunScenario`).

The artefacts of a run in its output folder ``DIR``:

- ``metrics.json``: :func:`drake_qmpc.run.metrics.run_metrics`;
- ``log.npz``: every logged signal with the names of its columns
  (:func:`drake_qmpc.run.logs.write_log`);
- ``scenario.yaml``: the scenario exactly as run (controller, duration, seed applied);
- PNG plots in the style of the paper's Figs. 4-7 (:mod:`drake_qmpc.run.plots`; unless
  ``plots=False``);
- ``replay.html``: a self-contained Meshcat recording of the run (unless ``replay=False``),
  recorded from the logs (:mod:`drake_qmpc.run.replay`): the camera follows the robot, a
  translucent ghost and a line show the reference, and ``forces=True`` draws the contact
  forces at the feet.

With ``controller="both"`` the folder holds ``proposed/`` and ``convex/`` (each as above, with
its own ``replay.html`` and ``estimation.png``, but not the tracking plots: those are drawn
once), the plots of both controllers on the same axes, ``summary.json``
(both metrics) and a ``replay.html`` that shows both robots side by side in one scene;
``controller="all"`` does the same for ``proposed/``, ``convex/`` and ``mit/``.

``DIR`` is by default a fresh folder ``runs/SCENARIO/CONTROLLER/<timestamp>`` with a link
``latest`` next to it; a given folder that holds a run is replaced only with
``overwrite=True``. Output is staged and committed atomically
(:class:`drake_qmpc.run.artifacts.StagedDir`): a failed, interrupted (Ctrl-C) or terminated
(SIGTERM) run leaves nothing. A run in which the robot falls is a result, and is written with
``fell: true``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from contextlib import AbstractContextManager, nullcontext
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_qmpc.core.command import timeline_at
from drake_qmpc.core.estimation import ESTIMATOR_KINDS
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.robots.check import CheckRobot
from drake_qmpc.robots.loading import AddQuadruped
from drake_qmpc.robots.spec import load_robot_spec
from drake_qmpc.run.artifacts import (
    StagedDir,
    check_latest,
    default_out_dir,
    update_latest,
    write_json,
    write_replay,
    write_scenario,
)
from drake_qmpc.run.logs import write_log
from drake_qmpc.run.metrics import run_metrics
from drake_qmpc.run.plot_files import ESTIMATION_PLOT
from drake_qmpc.run.replay import RecordReplay, replay_tracks
from drake_qmpc.scenario import CONTROLLERS, Scenario, load_scenario, overlay_scenario
from drake_qmpc.signals import raise_if_interrupted, sigterm_raises
from drake_qmpc.simulate import SimulateQuadruped

__all__ = [
    "CONTROLLER_CHOICES",
    "ControllerRun",
    "ProgressFactory",
    "RunOutcome",
    "RunScenario",
    "controllers_of",
    "prepare_scenario",
]

#: Values of ``--controller``: one MPC variant, ``both`` (proposed and convex, the paper's
#: pair) or ``all`` (every variant), one after the other.
CONTROLLER_CHOICES = (*CONTROLLERS, "both", "all")
#: The controllers of each multi-controller choice.
CONTROLLER_GROUPS = {"both": ("proposed", "convex"), "all": CONTROLLERS}

#: A progress reporter: called with (controller, duration [s]) before a simulation, it
#: returns a context manager that yields the callback SimulateQuadruped calls with t [s].
ProgressFactory = Callable[[str, float], AbstractContextManager[Callable[[float], None]]]


# --------------------------------------------------------------------------------------
# Inputs
# --------------------------------------------------------------------------------------


def controllers_of(choice: str) -> tuple[str, ...]:
    """A ``--controller`` value (:data:`CONTROLLER_CHOICES`) -> the controllers to run, in
    order.

    Raises:
        ConfigError: for any other value.
    """
    if choice in CONTROLLER_GROUPS:
        return CONTROLLER_GROUPS[choice]
    if choice in CONTROLLERS:
        return (choice,)
    raise ConfigError(
        f"unknown controller {choice!r}; choose one of {', '.join(CONTROLLER_CHOICES)}"
    )


def _check_label(label: str) -> str:
    if not label or label in (".", "..") or "/" in label or "\\" in label or label.startswith("."):
        raise ConfigError(
            f"name: {label!r} cannot name an output folder (use letters, digits, '_', '-')"
        )
    return label


def prepare_scenario(
    scenario: str | Path | Scenario,
    *,
    duration: float | None = None,
    seed: int | None = None,
    robot: str | None = None,
    estimator: str | None = None,
    weights: str | Path | None = None,
) -> Scenario:
    """Load a scenario, apply the overrides and give it the name of its output folder.

    Args:
        scenario: a scenario name from ``diagrams/``, a path to a YAML file, or a
            :class:`~drake_qmpc.scenario.Scenario` (not modified).
        duration: simulated time [s] replacing the scenario's, > 0; None keeps it.
        seed: the seed of the estimator noise (``sensor_noise.seed``), >= 0; None keeps it.
        robot: a robot name in ``models/`` or a robot YAML replacing the scenario's; its
            ``defaults`` apply under a scenario file's values (for a ``Scenario`` object
            only its ``robot`` is replaced). The folder's name then ends in ``-<robot>``.
        estimator: the ``estimator.kind`` replacing the scenario's (``--estimator``).
        weights: a partial scenario YAML (``--weights FILE``) deep-merged over the
            scenario (:func:`~drake_qmpc.scenario.load_scenario`'s ``overlays``).

    Returns:
        The validated scenario (its reference built once to check its parameters). Its
        ``name`` is the label of its output folder ``runs/<name>/``: the scenario's name
        for a name or a ``Scenario``, the file's stem for a path (so a copied file that kept
        another scenario's ``name`` is filed, and named in its metrics, under its own).

    Raises:
        ConfigError: unknown scenario, bad file or key, bad duration or seed, a name that
            cannot name a folder, a robot that fails a check of
            :func:`~drake_qmpc.robots.check.CheckRobot` (its warnings are logged once).
    """
    if duration is not None and not (math.isfinite(duration) and duration > 0.0):
        raise ConfigError(f"--duration must be a positive number of seconds, got {duration}")
    if seed is not None and (int(seed) != seed or seed < 0):
        raise ConfigError(f"--seed must be a nonnegative integer, got {seed}")
    if estimator is not None and estimator not in ESTIMATOR_KINDS:
        raise ConfigError(f"--estimator: unknown estimator {estimator!r}; choose one of "
                          f"{', '.join(ESTIMATOR_KINDS)}")
    if isinstance(scenario, Scenario):
        sc, label = scenario, scenario.name
        if robot is not None:
            sc = dataclasses.replace(sc, robot=str(robot))
        if weights is not None:
            sc = overlay_scenario(sc, [weights])
    elif isinstance(scenario, str | Path):
        sc = load_scenario(scenario, robot=robot, overlays=[] if weights is None else [weights])
        label = Path(scenario).stem if Path(scenario).suffix else str(scenario)
    else:
        raise ConfigError(
            f"scenario must be a name, a path or a Scenario, got {type(scenario).__name__}"
        )
    if robot is not None:
        label = f"{label}-{Path(str(robot)).stem}"
    sc = dataclasses.replace(sc, name=_check_label(label))
    if duration is not None:
        sc = dataclasses.replace(sc, duration=float(duration))
    if seed is not None:
        sc = dataclasses.replace(
            sc, sensor_noise=dataclasses.replace(sc.sensor_noise, seed=int(seed))
        )
    if estimator is not None:
        sc = dataclasses.replace(
            sc, estimator=dataclasses.replace(sc.estimator, kind=str(estimator)))
    sc.validate()
    if not sc.has_command:
        sc.make_reference()  # fail now, not after the output folder exists
    # The robot loads (its files are installed; the YAML's joints and frames are in them),
    # and passes the robot checks: a bad robot fails now with the reason, not with a fall.
    spec = load_robot_spec(sc.robot)
    CheckRobot(spec, AddQuadruped(DiagramBuilder(), spec, sc.plant), meshes=False
               ).raise_errors()
    return sc


# --------------------------------------------------------------------------------------
# Running
# --------------------------------------------------------------------------------------


@dataclass
class ControllerRun:
    """One controller's simulation and what was computed from it."""

    controller: str
    scenario: Scenario
    result: object  # drake_qmpc.simulate.SimulationResult
    metrics: dict
    replay_html: str | None = None


@dataclass
class RunOutcome:
    """Where a run was written, and each controller's run."""

    out_dir: Path
    runs: dict[str, ControllerRun]


def _simulate(
    scenario: Scenario, controller: str, *, replay: bool, progress: ProgressFactory | None,
    forces: bool = False,
) -> ControllerRun:
    qd = MakeQuadrupedDiagram(scenario)
    raise_if_interrupted()  # a Ctrl-C that C++ code dropped, between the phases
    reporter = progress(controller, qd.duration) if progress is not None else nullcontext(None)
    with reporter as update:
        result = SimulateQuadruped(qd, progress=update)
        if update is not None:
            update(result.sim_time_s)
    raise_if_interrupted()
    if scenario.has_command:
        # The command as the timeline asks it (the plots draw it beside the reference, the
        # command after its limits), at the true state's sample times.
        t = np.asarray(result.logs["plant_state"]["t"], dtype=float)
        result.logs["command"] = {
            "t": t, "x": np.array([timeline_at(scenario.reference, ti)[0] for ti in t])
            .reshape(t.size, -1)}
    run = ControllerRun(
        controller=controller,
        scenario=scenario,
        result=result,
        metrics=run_metrics(result, scenario=scenario, controller=controller),
    )
    if replay:
        # Recorded from the logs (drake_qmpc.run.replay): camera following, ghost, forces.
        run.replay_html = RecordReplay(replay_tracks({controller: run}), forces=forces)
    return run


def _write_plots(folder: Path, runs: dict[str, ControllerRun], *, tracking: bool,
                 estimation: bool) -> None:
    """With ``tracking``, the plots of ``runs`` on the same axes, with the scenario's push
    windows, force bounds and falls drawn in; with ``estimation``, the estimate against the
    truth of the (one) run."""
    # Imported here: matplotlib's import is about 2 s of a short run's start-up, which a run
    # without plots (qmpc run --no-plots, the studies) does not pay.
    from drake_qmpc.run.plots import write_plots
    from drake_qmpc.run.plots.estimation import plot_estimation
    from drake_qmpc.run.plots.forces import ForceBounds

    first = next(iter(runs.values()))
    if tracking:
        write_plots({c: r.result.logs for c, r in runs.items()}, folder,
                    scenario=first.scenario.name,
                    pushes=[(p.start, p.start + p.duration) for p in first.scenario.pushes],
                    bounds={c: ForceBounds(r.scenario.mpc.f_min, r.scenario.mpc.f_max,
                                           r.scenario.mpc.mu) for c, r in runs.items()},
                    fall_times={c: r.result.fall_time_s for c, r in runs.items()},
                    terrain=None if first.scenario.terrain.is_flat else first.scenario.terrain.map())
    if estimation:
        plot_estimation(first.result.logs, folder / ESTIMATION_PLOT,
                        title=f"{first.scenario.name}: {first.controller}, "
                              f"estimator {first.scenario.estimator.kind}")


def _write_controller(folder: Path, run: ControllerRun, *, plots: bool = True,
                      tracking_plots: bool = True) -> None:
    """One controller's artefacts; its estimation plot with ``plots``, and its tracking plots
    too with ``tracking_plots`` (off beside other controllers: theirs are drawn together,
    on the same axes, one folder up)."""
    folder.mkdir(exist_ok=True)
    write_json(folder / "metrics.json", run.metrics)
    write_log(folder / "log.npz", run.result.logs, run.result.log_layouts)
    write_scenario(folder / "scenario.yaml", run.scenario)
    if plots:
        _write_plots(folder, {run.controller: run}, tracking=tracking_plots, estimation=True)
    if run.replay_html is not None:
        write_replay(folder / "replay.html", run.replay_html)


def _write_together(folder: Path, runs: dict[str, ControllerRun], *, plots: bool,
                    replay: bool, forces: bool) -> None:
    """The artefacts of several controllers together: their plots on the same axes,
    ``summary.json`` and one replay with the robots side by side."""
    if plots:
        _write_plots(folder, runs, tracking=True, estimation=False)
    write_json(folder / "summary.json", {c: r.metrics for c, r in runs.items()})
    if replay:  # both robots in one scene, side by side
        write_replay(folder / "replay.html", RecordReplay(replay_tracks(runs), forces=forces))


def RunScenario(
    scenario: str | Path | Scenario,
    *,
    controller: str = "proposed",
    out: str | Path | None = None,
    overwrite: bool = False,
    duration: float | None = None,
    replay: bool = True,
    plots: bool = True,
    seed: int | None = None,
    progress: ProgressFactory | None = None,
    robot: str | None = None,
    estimator: str | None = None,
    weights: str | Path | None = None,
    forces: bool = False,
) -> RunOutcome:
    """Simulate a scenario with one or both controllers and write the artefacts.

    Args:
        scenario: a scenario name from ``diagrams/``, a path to a YAML file, or a
            :class:`~drake_qmpc.scenario.Scenario` (see :func:`prepare_scenario`).
        controller: a variant (``"proposed"``, ``"convex"``, ``"mit"``), ``"both"``
            (proposed and convex) or ``"all"``.
        out: output folder; by default a fresh ``runs/SCENARIO/CONTROLLER/<timestamp>``
            (relative to the working folder) with a link ``latest`` next to it.
        overwrite: replace ``out`` if it holds an earlier run (refused otherwise).
        duration: simulated time [s] replacing the scenario's.
        replay: record the run in a Meshcat and write ``replay.html``
            (:func:`drake_qmpc.run.replay.RecordReplay`).
        plots: write the PNG plots (about 5 s a controller; ``log.npz`` keeps every signal
            for :func:`drake_qmpc.run.plots.write_plots` to draw later).
        seed: the seed of the estimator noise (``sensor_noise.seed``).
        progress: optional progress reporter (see :data:`ProgressFactory`).
        robot: the robot replacing the scenario's (see :func:`prepare_scenario`).
        forces: draw the measured and planned contact forces at the feet in the replays.
        estimator: the ``estimator.kind`` replacing the scenario's.
        weights: a partial scenario YAML merged over the scenario (``--weights``).

    Returns:
        The output folder and each controller's run.

    Raises:
        ConfigError: bad scenario, robot, controller, duration or seed (nothing is written).
        OutputDirError: the output folder cannot be written, holds an earlier run (without
            ``overwrite``), or another run committed to it meanwhile (nothing is written).
        Terminated: SIGTERM (in the main thread; nothing is written).
    """
    controllers = controllers_of(controller)
    sc = prepare_scenario(scenario, duration=duration, seed=seed, robot=robot,
                          estimator=estimator, weights=weights)
    fresh = out is None
    out_dir = default_out_dir(sc.name, controller) if fresh else Path(out)
    runs: dict[str, ControllerRun] = {}
    with (
        sigterm_raises(),
        StagedDir(
            out_dir, overwrite=overwrite, unique=fresh, option="output folder" if fresh else "--out"
        ) as stage,
    ):
        if fresh:
            check_latest(out_dir.parent)
        single = len(controllers) == 1
        for c in controllers:
            runs[c] = _simulate(sc.with_controller(c), c, replay=replay, progress=progress,
                                forces=forces)
            _write_controller(stage.path if single else stage.path / c, runs[c], plots=plots,
                              tracking_plots=single)
        if not single:
            _write_together(stage.path, runs, plots=plots, replay=replay,
                            forces=forces)
        raise_if_interrupted()
        out_dir = stage.commit()
        if fresh:
            update_latest(out_dir)
    return RunOutcome(out_dir=out_dir, runs=runs)
