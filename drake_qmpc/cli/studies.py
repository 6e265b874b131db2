"""The study subcommands of ``qmpc``: ``sweep`` (robustness and grids), ``tune`` (Optuna)
and ``bench`` (timings). Each imports what it runs when it runs, as :mod:`drake_qmpc.cli`
says."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from tqdm import tqdm

from drake_qmpc.cli.exits import EXIT_OK
from drake_qmpc.errors import QmpcError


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


def _add_robustness(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", default="table1", help="the robot (see `qmpc list`) or a robot "
                   "YAML (default: %(default)s)")
    p.add_argument("--controller", default="proposed", help="the MPC variant (default: "
                   "%(default)s)")
    p.add_argument("--out", metavar="DIR", required=True, help="output folder; runs already "
                   "there are kept (resume)")
    p.add_argument("--seeds", type=int, default=2, help="seeds of estimator noise per "
                   "threshold (default: %(default)s)")
    p.add_argument("--directions", type=int, default=8, help="push directions (default: "
                   "%(default)s)")
    p.add_argument("--phases", type=int, default=4, help="gait phases of the trotting pushes "
                   "(default: %(default)s)")
    p.add_argument("--iterations", type=int, default=4, help="halvings of each bisection "
                   "(default: %(default)s)")
    p.add_argument("--quick", action="store_true", help="a small card to try the command (2 "
                   "directions, 1 phase, 1 seed, 2 halvings, 2.2 s runs, payload and one knee "
                   "cut: about 25 runs)")
    _engine_options(p)


def _cmd_robustness(args: argparse.Namespace) -> int:
    from drake_qmpc.studies.engines import make_engine
    from drake_qmpc.studies.robustness_card import CardConfig, run_card

    if args.jobs < 1:
        raise QmpcError(f"--jobs must be >= 1, got {args.jobs}")
    cfg = CardConfig(robot=args.robot, controller=args.controller, seeds=args.seeds,
                     directions=args.directions, phases=args.phases,
                     iterations=args.iterations)
    if args.quick:
        cfg = CardConfig(robot=args.robot, controller=args.controller, seeds=1, directions=2,
                         phases=1, iterations=2, duration=2.2, push_start=1.2,
                         conditions=("payload",), cut_joints=(2,))
    cfg.validate()
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise QmpcError(f"--out {out} is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    executor = make_engine(args.engine, jobs=args.jobs, address=args.address)
    bar = tqdm(desc="robustness", unit="run", file=sys.stderr, disable=None)
    try:
        card = run_card(cfg, out, executor=executor,
                        progress=lambda done, total: bar.update(1))
    finally:
        bar.close()
        executor.shutdown()
    print((out / "card.md").read_text())
    print(f"wrote {out}/card.md, card.html, card.json, runs.csv ({card['runs']} runs, "
          f"{card['crashed']} crashed)")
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
    p.add_argument("--trials", metavar="N", type=int, default=60, help="the study's total number "
                   "of trials; a rerun resumes up to it (default: %(default)s)")
    p.add_argument("--seeds", metavar="S", type=int, default=3, help="seeded perturbations (noise "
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
          f"{summary['best_value']:.4f} (trial {summary['best_trial']}; the start set, MIT's proportions: "
          f"{summary['start_set_values'][0] if summary['start_set_values'] else float('nan'):.4f})")
    moved = summary["convergence"]["last_third_improvement"]
    if moved is not None:
        print(f"the best improved by {100 * moved:.1f} % over the last third of the trials")
    rate = summary.get("throughput") or {}
    if rate.get("runs_per_hour"):
        print(f"throughput: {rate['runs']} runs in {rate['wall_s']:.0f} s on {rate['workers']} "
              f"workers, {rate['runs_per_hour']:.0f} runs per hour "
              f"({rate['runs_per_hour'] / max(1, cfg.seeds):.0f} trials per hour)")
    print(f"wrote {out}/best.yaml, trials.csv, study.json, history.png, importance.png "
          f"(qmpc run {cfg.scenario} --controller {cfg.controller} --weights {out}/best.yaml)")
    return EXIT_OK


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
