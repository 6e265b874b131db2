"""The ``qmpc`` command line.

    qmpc {list, run, sweep, tune, drive, bench, robot} ...   (qmpc SUBCOMMAND --help)
    qmpc --version

Expected errors (unknown scenario or robot, bad YAML or key, bad option value, unwritable output
folder, an output folder that holds a run without ``--overwrite``) print one line
``qmpc: error: ...`` on stderr and exit with code 2; nothing is written then. Ctrl-C exits
with 130 in any phase (:class:`drake_qmpc.signals.Sigint`), SIGTERM with 143, and leave
nothing behind either; a closed stdout (``qmpc list | head``) ends it quietly with 141.

Each subcommand imports what it runs when it runs (imports are at the top elsewhere), so that
``qmpc --version`` and ``--help`` start in 0.2 s, not the 3 s that importing Drake takes.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from tqdm import tqdm

from drake_qmpc import __version__
from drake_qmpc.errors import QmpcError
from drake_qmpc.signals import Sigint, Terminated, raise_if_interrupted

# Each subcommand imports the layers it runs (scenario, run, studies: pydrake, numba, Ray,
# Optuna) when it runs, and only its own options are built (_make_parser): `qmpc --version`
# and `qmpc --help` take a fraction of a second, not the seconds pydrake takes to import.

__all__ = ["main"]

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a process killed by it
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: stdout's reader closed it


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block); a ``strict`` one reports
    an unrecognized argument itself (``qmpc bench: error: ...``), not through its parent."""

    def __init__(self, *args, strict: bool = False, **kwargs):
        super().__init__(*args, **kwargs)
        self._strict = strict

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        if self._strict and extras:
            self.error(f"unrecognized arguments: {' '.join(extras)}")
        return namespace, extras

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


@contextmanager
def _tqdm_progress(controller: str, duration: float) -> Iterator[Callable[[float], None]]:
    """A tqdm bar on stderr in simulated seconds (hidden when stderr is not a terminal)."""
    # A terminal that reports no size (a fresh pty: 0 x 0) would make tqdm hide the bar.
    size = shutil.get_terminal_size((80, 24))
    bar = tqdm(total=round(duration, 2), desc=f"{controller:>8}", unit="s", file=sys.stderr,
               disable=None, ncols=min(100, size.columns), nrows=size.lines, leave=True,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s sim "
               "[{elapsed}<{remaining}]")

    def update(t: float) -> None:
        raise_if_interrupted()  # (the simulation calls it: C++ code may drop a Ctrl-C)
        bar.update(round(min(t, duration), 2) - bar.n)

    try:
        yield update
    finally:
        bar.close()


def _cmd_list(args: argparse.Namespace) -> int:
    """The scenarios, then the robots of ``models/`` and ``$DRAKE_QMPC_ROBOT_PATH``, one line
    each: name and description (a robot not shipped: its file, and the ones it hides). A
    file that does not load has its error in its line; the listing goes on (exit 2)."""
    from drake_qmpc.robots.spec import ROBOT_PATH_ENV, find_robots, load_robot_spec, models_dir
    from drake_qmpc.scenario import check_robot_defaults, list_scenarios, load_scenario

    def robot(paths: list[Path]) -> str:  # its defaults checked too, as a run reads them
        check_robot_defaults(spec := load_robot_spec(paths[0]))
        shipped = paths[0].parent.resolve() == models_dir().resolve()
        return spec.description + ("" if shipped else f" [{'; hides '.join(map(str, paths))}]")

    scenarios, robots = list_scenarios(), find_robots()
    width, failed = max((len(n) for n in [*scenarios, *robots]), default=0), 0

    def line(name: str, describe: Callable[[], str]) -> None:
        nonlocal failed
        try:
            text = describe()
        except QmpcError as err:
            failed, text = failed + 1, f"error: {_one_line(err)}"
        print(f"{name.ljust(width)}  {text}")

    for name in scenarios:
        line(name, lambda name=name: load_scenario(name).description)
    print(f"\nrobots (qmpc run SCENARIO --robot ROBOT; models/ and ${ROBOT_PATH_ENV}):")
    for name, paths in robots.items():
        line(name, lambda paths=paths: robot(paths))
    if failed:
        print(f"qmpc: error: {failed} of the files above did not load (their lines say why)",
              file=sys.stderr)
    return EXIT_USAGE if failed else EXIT_OK


def _add_run(p: argparse.ArgumentParser) -> None:
    from drake_qmpc.run import CONTROLLER_CHOICES

    p.add_argument("scenario", metavar="SCENARIO", help="a scenario name (see `qmpc list`) or a "
                   "path to a YAML file")
    p.add_argument("--robot", metavar="ROBOT", default=None, help="the robot (see `qmpc list`) or "
                   "a robot YAML, replacing the scenario's; its defaults apply under the "
                   "scenario's values")
    p.add_argument("--estimator", metavar="KIND", default=None, help="the state estimator "
                   "(estimator.kind), replacing the scenario's: truth, mocap_imu or "
                   "kinematic_inertial")
    p.add_argument("--controller", choices=CONTROLLER_CHOICES, default="proposed", help="MPC "
                   "variant to run; both = proposed and convex, all = the three, on the same "
                   "plots (default: %(default)s)")
    p.add_argument("--weights", metavar="FILE", default=None, help="a partial scenario YAML (e.g. "
                   "a tuning's best.yaml: {mpc: {variants: {mit: {w_theta: [...]}}}}) deep-merged "
                   "over the scenario")
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default: a fresh "
                   "runs/SCENARIO/CONTROLLER/<timestamp>, linked as "
                   "runs/SCENARIO/CONTROLLER/latest)")
    p.add_argument("--overwrite", action="store_true", help="replace the run already in --out "
                   "(refused otherwise)")
    p.add_argument("--duration", metavar="S", type=float, default=None, help="simulated time [s] "
                   "(default: the scenario's)")
    p.add_argument("--no-replay", action="store_true", help="do not record a Meshcat replay "
                   "(replay.html)")
    p.add_argument("--no-plots", action="store_true", help="do not write the PNG plots (about 5 s "
                   "a controller); log.npz keeps every signal (drake_qmpc.run.plots.write_plots)")
    p.add_argument("--forces", action="store_true", help="draw the contact forces at the feet in "
                   "the replay (measured red, MPC plan green)")
    p.add_argument("--seed", metavar="N", type=int, default=None, help="seed of the estimator "
                   "noise (sensor_noise.seed)")


def _cmd_run(args: argparse.Namespace) -> int:
    from drake_qmpc.run import RunScenario, format_summary

    outcome = RunScenario(
        args.scenario, controller=args.controller, out=args.out, overwrite=args.overwrite,
        duration=args.duration, replay=not args.no_replay, plots=not args.no_plots,
        seed=args.seed,
        progress=_tqdm_progress, robot=args.robot, estimator=args.estimator,
        weights=args.weights, forces=args.forces,
    )
    metrics = {c: r.metrics for c, r in outcome.runs.items()}
    first = next(iter(metrics.values()))
    print(f"\n{first['scenario']} ({first['duration_s']:.2f} s)")
    print(format_summary(metrics))
    for c, m in metrics.items():
        if m["fell"]:
            why = (m.get("fall_reason") or {}).get("text")
            print(f"{c}: the robot fell at t = {m['fall_time_s']:.2f} s"
                  + (f" ({why})" if why else ""))
    print(f"\nwrote {outcome.out_dir}/")
    return EXIT_OK


def _engine_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--engine", default="local", help="where runs go: local (processes) or ray "
                   "(default: %(default)s)")
    p.add_argument("--address", metavar="ADDR", default=None, help="a Ray cluster's address "
                   "(ray://HEAD:10001, HEAD:6379 or auto); without it --engine ray starts a local "
                   "Ray with --jobs CPUs")
    p.add_argument("--jobs", metavar="N", type=int, default=2, help="local processes, or a local "
                   "Ray's CPUs (default: %(default)s)")


def _add_sweep(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="SWEEP.yaml", default=None, help="a SweepConfig YAML file "
                   "(default: the built-in sweep)")
    p.add_argument("--out", metavar="DIR", default="runs/sweep", help="output folder; rows "
                   "already there are kept (resume) (default: %(default)s)")
    p.add_argument("--duration", metavar="S", type=float, default=None, help="simulated time of "
                   "each run [s]")
    p.add_argument("--robot", metavar="ROBOT", default=None, help="the robot (see `qmpc list`) or "
                   "a robot YAML, replacing the config's robot (default table1)")
    p.add_argument("--scenario", metavar="SCENARIO", default=None, help="sweep a grid over this "
                   "scenario (a name or a YAML file) instead of the built-in robustness sweep")
    p.add_argument("--grid", metavar="FIELD=[V,...]", action="append", help="a field of the "
                   "scenario and its values, e.g. mpc.horizon=[5,10] or "
                   "'mpc.w_theta=[[200,200,100],[25,25,1000]]' (repeatable; the grid is their "
                   "product)")
    p.add_argument("--grid-file", metavar="GRID.yaml", default=None, help="a YAML mapping of "
                   "FIELD: [values] (combined with --grid)")
    p.add_argument("--controller", default=None, help="the controllers: a variant, both or all "
                   "(default: both, or the config's)")
    p.add_argument("--weights", metavar="FILE", default=None, help="a partial scenario (e.g. qmpc "
                   "tune's best.yaml) laid over every run's scenario")
    p.add_argument("--seeds", metavar="N,M", default=None, help="estimator-noise seeds of every "
                   "grid point (default: no noise)")
    _engine_options(p)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from drake_qmpc.scenario import read_overlay
    from drake_qmpc.studies import grid, robustness
    from drake_qmpc.studies.engines import make_engine
    from drake_qmpc.studies.rows import run_sweep

    if args.duration is not None and not args.duration > 0:
        raise QmpcError(f"--duration must be > 0, got {args.duration}")
    if args.jobs < 1:
        raise QmpcError(f"--jobs must be >= 1, got {args.jobs}")
    weights = None if args.weights is None else read_overlay(args.weights)
    if args.scenario is None and (args.grid or args.grid_file):
        raise QmpcError("--grid and --grid-file need --scenario (the file the grid varies)")
    if args.scenario is not None:
        if args.config is not None:
            raise QmpcError("--config is the built-in robustness sweep's; with --scenario "
                            "use --grid / --grid-file")
        study, specs = grid, _grid_specs(args, weights)
    else:
        study, specs = robustness, _robustness_specs(args, weights)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise QmpcError(f"--out {out} is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise QmpcError(f"cannot create --out {out}: {err.strerror}") from err
    executor = make_engine(args.engine, jobs=args.jobs, address=args.address)
    bar = tqdm(total=len(specs), desc="sweep", unit="run", file=sys.stderr, disable=None)
    try:
        rows = run_sweep(specs, out, row=study.run_spec, columns=study.COLUMNS,
                         executor=executor, progress=lambda done, total: bar.update(1))
    finally:
        bar.close()
        executor.shutdown()
    study.write_summary(rows, out)
    print((out / "summary.md").read_text())
    print(f"wrote {out}/runs.csv, summary.json, summary.md ({len(rows)} runs)")
    return EXIT_OK


def _grid_specs(args: argparse.Namespace, weights: dict | None) -> list[dict]:
    """The specs of ``qmpc sweep --scenario S --grid ...``."""
    from drake_qmpc.run import controllers_of
    from drake_qmpc.studies.grid import load_grid_file, make_grid_specs, parse_grid_option

    grid = load_grid_file(args.grid_file) if args.grid_file else {}
    for text in args.grid or []:
        key, values = parse_grid_option(text)
        grid[key] = values
    seeds = [-1] if args.seeds is None else _int_list(args.seeds, "--seeds")
    return make_grid_specs(args.scenario, grid,
                           controllers=controllers_of(args.controller or "both"),
                           robot=args.robot, duration=args.duration, noise_seeds=seeds,
                           weights=weights)


def _robustness_specs(args: argparse.Namespace, weights: dict | None) -> list[dict]:
    """The specs of ``qmpc sweep [--config SWEEP.yaml]``, the options over the config."""
    from drake_qmpc.run import controllers_of
    from drake_qmpc.studies.robustness import load_sweep_config, make_specs

    cfg = load_sweep_config(args.config)
    if args.robot is not None:
        cfg = dataclasses.replace(cfg, robot=args.robot)
    if args.duration is not None:
        cfg = dataclasses.replace(cfg, duration=args.duration)
    if args.controller is not None:
        cfg = dataclasses.replace(cfg, controllers=list(controllers_of(args.controller)))
    return make_specs(cfg, weights)


def _int_list(text: str, option: str) -> list[int]:
    try:
        return [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise QmpcError(f"{option}: expected integers separated by commas, got {text!r}") \
            from None


def _add_tune(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help="a scenario name (see `qmpc list`) or a "
                   "YAML file")
    p.add_argument("--controller", metavar="V", default="proposed", help="the variant to tune "
                   "(default: %(default)s)")
    p.add_argument("--trials", metavar="N", type=int, default=30, help="the study's total number "
                   "of trials; a rerun resumes up to it (default: %(default)s)")
    p.add_argument("--seeds", metavar="S", type=int, default=2, help="seeded perturbations (noise "
                   "and a push) per trial (default: %(default)s)")
    p.add_argument("--space", default="weights", help="what to tune: weights (the MPC's state "
                   "weights), weights+force (and the force weight), all (and the swing and stance "
                   "gains) (default: %(default)s)")
    p.add_argument("--duration", metavar="S", type=float, default=None, help="simulated time of "
                   "each evaluation [s] (default: the scenario's)")
    p.add_argument("--robot", metavar="ROBOT", default=None, help="the robot (see `qmpc list`) or "
                   "a robot YAML")
    p.add_argument("--out", metavar="DIR", required=True, help="the study's folder (study.db, "
                   "best.yaml, plots); resumed if it holds one")
    p.add_argument("--storage", metavar="URL", default=None, help="an Optuna RDB storage URL "
                   "instead of DIR/study.db (e.g. postgresql://user:pw@host/db)")
    _engine_options(p)
    p.add_argument("--sampler-seed", metavar="N", type=int, default=0, help="seed of the TPE "
                   "sampler (default: %(default)s)")


def _cmd_tune(args: argparse.Namespace) -> int:
    from drake_qmpc.studies.tune import TuneConfig, run_tune

    cfg = TuneConfig(scenario=args.scenario, controller=args.controller, trials=args.trials,
                     seeds=args.seeds, space=args.space, robot=args.robot,
                     duration=args.duration, sampler_seed=args.sampler_seed)
    cfg.validate()
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise QmpcError(f"--out {out} is not a folder")
    bar = tqdm(total=cfg.trials, desc=f"tune {cfg.controller}", unit="trial", file=sys.stderr,
               disable=None)
    try:
        summary = run_tune(cfg, out, engine=args.engine, jobs=args.jobs, address=args.address,
                           storage=args.storage,
                           progress=lambda done, total: bar.update(done - bar.n))
    finally:
        bar.close()
    print(f"{summary['study']}: {summary['trials_complete']} trials, best objective "
          f"{summary['best_value']:.4f} (trial {summary['best_trial']}; the shared weights: "
          f"{summary['seed_set_values'][0] if summary['seed_set_values'] else float('nan'):.4f})")
    print(f"wrote {out}/best.yaml, trials.csv, study.json, history.png, importance.png "
          f"(qmpc run {cfg.scenario} --controller {cfg.controller} --weights {out}/best.yaml)")
    return EXIT_OK


def _add_drive(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", metavar="ROBOT", default=None, help="the robot (see `qmpc list`) or "
                   "a robot YAML (default table1)")
    p.add_argument("--gait", metavar="G", default="trot", help="the gait to start in (default: "
                   "%(default)s)")
    p.add_argument("--controller", choices=("proposed", "convex", "mit"), default="proposed",
                   help="the MPC linearization (default: %(default)s)")
    p.add_argument("--duration", metavar="S", type=float, default=None, help="stop after S "
                   "simulated seconds (default: at Stop or Esc)")
    p.add_argument("--record", action="store_true", help="write the run's folder with replay.html "
                   "at the end")
    p.add_argument("--out", metavar="DIR", default=None, help="with --record: the output folder "
                   "(default: runs/drive/CONTROLLER/<timestamp>)")
    p.add_argument("--overwrite", action="store_true", help="with --record: replace --out if it "
                   "holds an earlier run")
    p.add_argument("--port", metavar="N", type=int, default=None, help="the Meshcat port "
                   "(default: the first free from 7000)")
    p.add_argument("--weights", metavar="FILE", default=None, help="a partial scenario YAML "
                   "over the robot's (e.g. command_limits: {v_x_max: 2.0}, or gains)")


def _cmd_drive(args: argparse.Namespace) -> int:
    from drake_qmpc.run.drive import Drive

    Drive(robot=args.robot, gait=args.gait, controller=args.controller,
          duration=args.duration, record=args.record, out=args.out, overwrite=args.overwrite,
          port=args.port, weights=args.weights)
    return EXIT_OK


def _add_robot(p: argparse.ArgumentParser) -> None:
    check = p.add_subparsers(dest="action", metavar="ACTION", required=True).add_parser(
        "check", help="check a robot against its URDF and draw its stance (exit 2 on an error)")
    check.add_argument("robot", metavar="ROBOT", help="a robot (see `qmpc list`) or a YAML")
    check.add_argument("--out", metavar="DIR", default=None, help="the folder of stance.png "
                       "(default: ./robot_check_ROBOT)")


def _cmd_robot(args: argparse.Namespace) -> int:
    from drake_qmpc.robots.check import CheckRobot
    from drake_qmpc.robots.stance_picture import WriteStancePicture

    check = CheckRobot(args.robot)
    print(check.report())
    out = Path(args.out or f"robot_check_{check.robot}")
    print(f"wrote {WriteStancePicture(check, out / 'stance.png')}")
    return EXIT_USAGE if check.errors else EXIT_OK


def _comma_list(kind):
    """An option type: comma-separated values of ``kind`` (``""``: none); argparse names it
    ``parse`` in its messages (``invalid parse value``)."""
    def parse(text: str):
        return [kind(s.strip()) for s in text.split(",") if s.strip()]
    return parse


def _add_bench(p: argparse.ArgumentParser) -> None:
    from drake_qmpc.studies import bench

    d = bench.BenchConfig()
    p.description = bench.__doc__.split("\n\n")[0]
    p.add_argument("--json", action="store_true", help="print one JSON object per line instead of "
                   "the table")
    p.add_argument("--instances", type=int, default=d.instances, help=f"consecutive MPC updates "
                   f"per sequence (default {d.instances})")
    p.add_argument("--horizons", type=_comma_list(int), default=d.horizons, help="comma-separated "
                   "horizons K (default 5,10,20,40)")
    p.add_argument("--backends", type=_comma_list(str), default=None, help="comma-separated QP "
                   "backends (default: every installed one)")
    p.add_argument("--variants", type=_comma_list(str), default=d.variants, help="comma-separated "
                   "MPC variants: proposed, convex, mit (default proposed,convex)")
    p.add_argument("--sequences", type=_comma_list(str), default=d.sequences,
                   help="comma-separated recorded sequences (default trot,stand)")
    p.add_argument("--ref-samples", type=int, default=d.ref_samples, help="instances per row "
                   "checked against the Clarabel reference, 0 for all (default: all up to K = 10, "
                   "100 beyond)")
    p.add_argument("--row-budget", type=float, default=d.row_budget_s, help=f"wall seconds per "
                   f"MPC row before it stops early (default {d.row_budget_s:g})")
    p.add_argument("--sim-scenarios", type=_comma_list(str), default=None, help="comma-separated "
                   "scenario files to time in closed loop (default: all of diagrams/; '' for "
                   "none)")
    p.add_argument("--sim-duration", type=float, default=d.sim_duration, help="cap on each closed "
                   "loop's simulated time [s] (default: full)")
    p.add_argument("--sim-backends", type=_comma_list(str), default=d.sim_backends,
                   help="comma-separated backends of the closed loops (default osqp)")
    p.add_argument("--sim-robots", type=_comma_list(str), default=d.sim_robots,
                   help="comma-separated robots (see `qmpc list`) or robot YAMLs of the closed "
                   "loops and bare-plant rows (default table1)")
    p.add_argument("--sim-estimators", type=_comma_list(str), default=d.sim_estimators,
                   help="comma-separated estimators (estimator.kind) of the closed loops, timed "
                   "one after the other per scenario (default truth)")
    p.add_argument("--robot", default=d.robot, help="the robot of the MPC rows' recorded "
                   "sequences (default table1)")


def _cmd_bench(args: argparse.Namespace) -> int:
    from drake_qmpc.studies import bench

    cfg = bench.BenchConfig(
        instances=args.instances, horizons=args.horizons, backends=args.backends,
        variants=args.variants, sequences=args.sequences, ref_samples=args.ref_samples,
        row_budget_s=args.row_budget, sim_scenarios=args.sim_scenarios,
        sim_duration=args.sim_duration, sim_backends=args.sim_backends,
        sim_robots=args.sim_robots, robot=args.robot, sim_estimators=args.sim_estimators)
    bench.check(cfg)
    if not args.json:
        print(bench.banner(), flush=True)
    bench.run_bench(cfg, bench.row_printer(as_json=args.json))
    return EXIT_OK


def _version() -> str:
    try:
        return version("drake_qmpc")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return __version__


#: The subcommands: name -> (its line in ``qmpc --help``, the function adding its options
#: (None: it has none), the function running it).
SUBCOMMANDS = {
    "list": ("list the scenarios of diagrams/ and the robots (models/, $DRAKE_QMPC_ROBOT_PATH)",
             None, _cmd_list),
    "run": ("simulate a scenario and write metrics, logs, plots and a replay", _add_run,
            _cmd_run),
    "sweep": ("robustness study: disturbed runs of both controllers, in parallel", _add_sweep,
              _cmd_sweep),
    "tune": ("tune one controller's MPC weights on a scenario with Optuna (resumable)",
             _add_tune, _cmd_tune),
    "drive": ("drive the robot live in a Meshcat page (sliders, buttons, keys, gamepad)",
              _add_drive, _cmd_drive),
    "bench": ("time the MPC update and the closed loop", _add_bench, _cmd_bench),
    "robot": ("check a robot against its URDF (qmpc robot check ROBOT) and draw its stance",
              _add_robot, _cmd_robot),
}


def _make_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser, with the options of ``command`` only: a subcommand's options take their
    choices and defaults from the layers below (pydrake: seconds to import), which
    ``qmpc --version``, ``qmpc --help`` and the other subcommands need not wait for."""
    parser = _Parser(
        prog="qmpc",
        description="Quadruped MPC in Drake: the paper's linearized "
        "centroidal MPC (proposed), the convex MPC baseline as the paper describes it "
        "(convex) and as MIT's Cheetah-Software builds it (mit).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (line, add, run) in SUBCOMMANDS.items():
        # bench's own parser of before reported an unknown option itself: still so.
        p = sub.add_parser(name, help=line, strict=name == "bench")
        if name == command and add is not None:
            add(p)
        p.set_defaults(func=run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``qmpc``; returns the exit code.

    Args:
        argv: the arguments (without the program name); ``sys.argv[1:]`` by default.
    """
    with Sigint().installed() as sigint:
        try:
            return _main(sys.argv[1:] if argv is None else list(argv))
        except BrokenPipeError:
            # The reader went away (qmpc list | head): say nothing more, as a process killed
            # by SIGPIPE; stdout to /dev/null, so that the flush at exit does not fail again.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_BROKEN_PIPE
        except KeyboardInterrupt:  # in any phase, the imports and the parser's included
            return _interrupted()
        except Terminated:
            print("qmpc: terminated; nothing was written", file=sys.stderr)
            return EXIT_TERMINATED
        except Exception as err:
            if sigint.seen:  # a Ctrl-C that C++ code turned into another error
                return _interrupted()
            if isinstance(err, QmpcError):
                print(f"qmpc: error: {_one_line(err)}", file=sys.stderr)
                return EXIT_USAGE
            raise


def _main(argv: list[str]) -> int:
    # The first word that is not an option names the subcommand (qmpc's own options take
    # no value).
    parser = _make_parser(next((a for a in argv if not a.startswith("-")), None))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse: --help (0) or a usage error (2)
        return int(exit_.code or 0)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    code = args.func(args)
    sys.stdout.flush()  # a closed pipe raises here, not at exit
    return code


def _interrupted() -> int:
    print("qmpc: interrupted; nothing was written", file=sys.stderr)
    return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
