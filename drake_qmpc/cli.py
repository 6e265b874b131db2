"""The ``qmpc`` command line.

    qmpc --version
    qmpc list
    qmpc run SCENARIO [--robot ROBOT] [--controller proposed|convex|mit|both|all]
                      [--estimator KIND] [--weights FILE] [--out DIR [--overwrite]]
                      [--duration S] [--no-replay] [--forces] [--seed N]
    qmpc sweep [--config SWEEP.yaml] [--robot ROBOT] [--out DIR] [--jobs N] [--duration S]
    qmpc bench [--json] [...]

Expected errors (unknown scenario or robot, bad YAML or key, bad option value, unwritable output
folder, an output folder that holds a run without ``--overwrite``) print one line
``qmpc: error: ...`` on stderr and exit with code 2; nothing is written then. Ctrl-C exits
with 130, SIGTERM with 143, and leave nothing behind either.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

from drake_qmpc.errors import QmpcError

__all__ = ["main"]

EXIT_OK = 0
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
EXIT_TERMINATED = 143  # 128 + SIGTERM, as a shell reports a process killed by it


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage block)."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


@contextmanager
def _tqdm_progress(controller: str, duration: float) -> Iterator[Callable[[float], None]]:
    """A tqdm bar on stderr in simulated seconds (hidden when stderr is not a terminal)."""
    from tqdm import tqdm

    # A terminal that reports no size (a fresh pty: 0 x 0) would make tqdm hide the bar.
    size = shutil.get_terminal_size((80, 24))
    bar = tqdm(
        total=round(duration, 2),
        desc=f"{controller:>8}",
        unit="s",
        file=sys.stderr,
        disable=None,
        ncols=min(100, size.columns),
        nrows=size.lines,
        leave=True,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.2f}/{total:.2f} s sim "
        "[{elapsed}<{remaining}]",
    )
    try:
        yield lambda t: bar.update(round(min(t, duration), 2) - bar.n)
    finally:
        bar.close()


def _cmd_list(args: argparse.Namespace) -> int:
    """The scenarios, then the robots (``--robot``), one line each: name and description."""
    from drake_qmpc.robots.spec import list_robots, load_robot_spec
    from drake_qmpc.scenario import list_scenarios, load_scenario

    scenarios, robots = list_scenarios(), list_robots()
    width = max((len(n) for n in [*scenarios, *robots]), default=0)
    failed = 0
    for names, describe in ((scenarios, lambda n: load_scenario(n).description),
                            (robots, lambda n: load_robot_spec(n).description)):
        if names is robots:
            print("\nrobots (qmpc run SCENARIO --robot ROBOT):")
        for name in names:
            try:
                description = describe(name)
            except QmpcError as err:
                print(f"qmpc: error: {_one_line(err)}", file=sys.stderr)
                failed += 1
                continue
            print(f"{name.ljust(width)}  {description}")
    return EXIT_USAGE if failed else EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from drake_qmpc.run import RunScenario, format_summary

    outcome = RunScenario(
        args.scenario,
        controller=args.controller,
        out=args.out,
        overwrite=args.overwrite,
        duration=args.duration,
        replay=not args.no_replay,
        seed=args.seed,
        progress=_tqdm_progress,
        robot=args.robot,
        estimator=args.estimator,
        weights=args.weights,
        forces=args.forces,
    )
    metrics = {c: r.metrics for c, r in outcome.runs.items()}
    first = next(iter(metrics.values()))
    print(f"\n{first['scenario']} ({first['duration_s']:.2f} s)")
    print(format_summary(metrics))
    for c, m in metrics.items():
        if m["fell"]:
            print(f"{c}: the robot fell at t = {m['fall_time_s']:.2f} s")
    print(f"\nwrote {outcome.out_dir}/")
    return EXIT_OK


def _cmd_sweep(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    from tqdm import tqdm

    from drake_qmpc.sweep import load_sweep_config, make_specs, run_sweep, write_summary

    cfg = load_sweep_config(args.config)
    if args.robot is not None:
        cfg = dataclasses.replace(cfg, robot=args.robot)
    if args.duration is not None:
        if not args.duration > 0:
            raise QmpcError(f"--duration must be > 0, got {args.duration}")
        cfg = dataclasses.replace(cfg, duration=args.duration)
    if args.jobs < 1:
        raise QmpcError(f"--jobs must be >= 1, got {args.jobs}")
    specs = make_specs(cfg)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise QmpcError(f"--out {out} is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise QmpcError(f"cannot create --out {out}: {err.strerror}") from err
    bar = tqdm(total=len(specs), desc="sweep", unit="run", file=sys.stderr, disable=None)
    try:
        rows = run_sweep(specs, out, jobs=args.jobs,
                         progress=lambda done, total: bar.update(1))
    finally:
        bar.close()
    write_summary(rows, out)
    print((out / "summary.md").read_text())
    print(f"wrote {out}/runs.csv, summary.json, summary.md ({len(rows)} runs)")
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from drake_qmpc import bench

    return bench.main(args.bench_args)


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("drake_qmpc")
    except PackageNotFoundError:  # run from a source tree that is not installed
        from drake_qmpc import __version__

        return __version__


def _make_parser() -> argparse.ArgumentParser:
    from drake_qmpc.run import CONTROLLER_CHOICES

    parser = _Parser(
        prog="qmpc",
        description="Quadruped MPC in Drake: the paper's linearized "
        "centroidal MPC (proposed), the convex MPC baseline as the paper describes it "
        "(convex) and as MIT's Cheetah-Software builds it (mit).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    p_list = sub.add_parser("list", help="list the scenarios of diagrams/ and the robots of models/")
    p_list.set_defaults(func=_cmd_list)
    p_run = sub.add_parser(
        "run", help="simulate a scenario and write metrics, logs, plots and a replay"
    )
    p_run.add_argument(
        "scenario",
        metavar="SCENARIO",
        help="a scenario name (see `qmpc list`) or a path to a YAML file",
    )
    p_run.add_argument(
        "--robot",
        metavar="ROBOT",
        default=None,
        help="the robot (see `qmpc list`) or a robot YAML, replacing the scenario's; its "
        "defaults apply under the scenario's values",
    )
    p_run.add_argument(
        "--estimator",
        metavar="KIND",
        default=None,
        help="the state estimator (estimator.kind), replacing the scenario's: truth, "
        "mocap_imu or kinematic_inertial",
    )
    p_run.add_argument(
        "--controller",
        choices=CONTROLLER_CHOICES,
        default="proposed",
        help="MPC variant to run; both = proposed and convex, all = the three, on the "
        "same plots (default: %(default)s)",
    )
    p_run.add_argument(
        "--weights",
        metavar="FILE",
        default=None,
        help="a partial scenario YAML (e.g. a tuning's best.yaml: {mpc: {variants: {mit: "
        "{w_theta: [...]}}}}) deep-merged over the scenario",
    )
    p_run.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="output folder (default: a fresh runs/SCENARIO/CONTROLLER/<timestamp>, "
        "linked as runs/SCENARIO/CONTROLLER/latest)",
    )
    p_run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run already in --out (refused otherwise)",
    )
    p_run.add_argument(
        "--duration",
        metavar="S",
        type=float,
        default=None,
        help="simulated time [s] (default: the scenario's)",
    )
    p_run.add_argument(
        "--no-replay", action="store_true", help="do not record a Meshcat replay (replay.html)"
    )
    p_run.add_argument(
        "--forces", action="store_true",
        help="draw the contact forces at the feet in the replay (measured red, MPC plan green)",
    )
    p_run.add_argument(
        "--seed",
        metavar="N",
        type=int,
        default=None,
        help="seed of the estimator noise (sensor_noise.seed)",
    )
    p_run.set_defaults(func=_cmd_run)

    p_sweep = sub.add_parser(
        "sweep", help="robustness study: disturbed runs of both controllers, in parallel"
    )
    p_sweep.add_argument("--config", metavar="SWEEP.yaml", default=None,
                         help="a SweepConfig YAML file (default: the built-in sweep)")
    p_sweep.add_argument("--out", metavar="DIR", default="runs/sweep",
                         help="output folder; rows already there are kept (resume) "
                         "(default: %(default)s)")
    p_sweep.add_argument("--jobs", metavar="N", type=int, default=2,
                         help="parallel processes (default: %(default)s)")
    p_sweep.add_argument("--duration", metavar="S", type=float, default=None,
                         help="simulated time of each run [s]")
    p_sweep.add_argument("--robot", metavar="ROBOT", default=None,
                         help="the robot (see `qmpc list`) or a robot YAML, replacing the "
                              "config's robot (default table1)")
    p_sweep.set_defaults(func=_cmd_sweep)

    p_bench = sub.add_parser("bench", help="time the MPC update and the closed loop",
                             add_help=False)
    p_bench.add_argument("bench_args", nargs=argparse.REMAINDER)
    p_bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``qmpc``; returns the exit code.

    Args:
        argv: the arguments (without the program name); ``sys.argv[1:]`` by default.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "bench":
        # bench has its own parser (drake_qmpc.bench); pass its options through untouched.
        from drake_qmpc import bench

        try:
            return bench.main(argv[1:])
        except QmpcError as err:
            print(f"qmpc: error: {_one_line(err)}", file=sys.stderr)
            return EXIT_USAGE
    parser = _make_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:  # argparse: --help (0) or a usage error (2)
        return int(exit_.code or 0)
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    from drake_qmpc.run import Terminated

    try:
        return args.func(args)
    except QmpcError as err:
        print(f"qmpc: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("qmpc: interrupted; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Terminated:
        print("qmpc: terminated; nothing was written", file=sys.stderr)
        return EXIT_TERMINATED


if __name__ == "__main__":
    sys.exit(main())
