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
import os
import shutil
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from tqdm import tqdm

from drake_qmpc import __version__
from drake_qmpc.cli.comparison import (
    _add_accuracy,
    _add_compare,
    _add_tune_all,
    _cmd_accuracy,
    _cmd_compare,
    _cmd_tune_all,
)
from drake_qmpc.cli.exits import (
    EXIT_BROKEN_PIPE,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_TERMINATED,
    EXIT_USAGE,
)
from drake_qmpc.cli.studies import (
    _add_bench,
    _add_robustness,
    _add_sweep,
    _add_tune,
    _cmd_bench,
    _cmd_robustness,
    _cmd_sweep,
    _cmd_tune,
)
from drake_qmpc.errors import QmpcError
from drake_qmpc.signals import Sigint, Terminated, raise_if_interrupted

# Each subcommand imports the layers it runs (scenario, run, studies: pydrake, numba, Ray,
# Optuna) when it runs, and only its own options are built (_make_parser): `qmpc --version`
# and `qmpc --help` take a fraction of a second, not the seconds pydrake takes to import.

__all__ = ["main"]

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
    "robustness": ("the robustness card of a robot and a controller: thresholds by bisection "
                   "(resumable)", _add_robustness, _cmd_robustness),
    "tune": ("tune one controller's MPC weights on a scenario with Optuna (resumable)",
             _add_tune, _cmd_tune),
    "tune-all": ("tune every variant on the paper's experiments and robots at one budget "
                 "(resumable)", _add_tune_all, _cmd_tune_all),
    "accuracy": ("each linearization's prediction error against the nonlinear rigid body",
                 _add_accuracy, _cmd_accuracy),
    "compare": ("every variant's tuned set over seeded perturbations, with statistics, and "
                "the report", _add_compare, _cmd_compare),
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

