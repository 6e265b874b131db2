"""The comparison subcommands of ``qmpc``: ``tune-all`` (every variant tuned on every
experiment and robot at one budget), ``accuracy`` (the linearizations against the rigid
body) and ``compare`` (the tuned sets over seeds, with statistics, and the report). Each imports what it runs when it runs, as
:mod:`drake_qmpc.cli` says."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from drake_qmpc.cli.exits import EXIT_OK
from drake_qmpc.cli.studies import _comma_list, _engine_options


def _add_tune_all(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", default="docs/tuning/study", help="the studies' "
                   "folder, resumed if it holds them (default: %(default)s)")
    p.add_argument("--trials", metavar="N", type=int, default=60, help="trials per study "
                   "(default: %(default)s)")
    p.add_argument("--step", metavar="N", type=int, default=20, help="every study advances to a "
                   "multiple of N before any goes further (default: %(default)s)")
    p.add_argument("--seeds", metavar="S", type=int, default=3, help="seeded perturbations per "
                   "trial (default: %(default)s)")
    p.add_argument("--robots", type=_comma_list(str), default=None, help="comma-separated "
                   "(default: table1,go1)")
    p.add_argument("--experiments", type=_comma_list(str), default=None, help="comma-separated "
                   "(default: the paper's three)")
    p.add_argument("--variants", type=_comma_list(str), default=None, help="comma-separated "
                   "(default: proposed,convex,mit)")
    p.add_argument("--collect", action="store_true", help="only read the studies as they are "
                   "(tuned.json and the ROBOT.yaml overlays)")
    _engine_options(p)


def _cmd_tune_all(args: argparse.Namespace) -> int:
    from drake_qmpc.studies.tuning_plan import collect, run_plan

    out = Path(args.out)
    picks = {"robots": args.robots, "experiments": args.experiments,
             "variants": args.variants}
    if args.collect:
        summary = collect(out, **picks)
    else:
        summary = run_plan(out, trials=args.trials, step=args.step, seeds=args.seeds,
                           engine=args.engine, jobs=args.jobs, address=args.address,
                           log=lambda line: print(line, flush=True), **picks)
    for robot, cells in summary["robots"].items():
        for exp, cell in cells.items():
            line = ", ".join(f"{v} {c['best_value']:.3f}" for v, c in cell["variants"].items())
            print(f"{robot} {exp} (best of {cell['budget_trials']} trials): {line}")
    print(f"wrote {out}/tuned.json and the per-robot overlays", file=sys.stderr)
    return EXIT_OK


def _add_accuracy(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", metavar="DIR", required=True, help="where accuracy.json, "
                   "accuracy.md and the plots go")
    p.add_argument("--robots", type=_comma_list(str), default=["table1", "go1"],
                   help="comma-separated (default: table1,go1)")
    p.add_argument("--samples", metavar="N", type=int, default=32, help="random plans per grid "
                   "point (default: %(default)s)")
    p.add_argument("--seed", metavar="N", type=int, default=0, help="of the random plans "
                   "(default: %(default)s)")
    p.add_argument("--duration", metavar="S", type=float, default=6.0, help="of each "
                   "closed-loop experiment [s] (default: %(default)s)")
    p.add_argument("--every", metavar="S", type=float, default=0.1, help="closed-loop sampling "
                   "period [s] (default: %(default)s)")
    p.add_argument("--quick", action="store_true", help="a small grid and 1 s closed loops "
                   "(CI)")


def _cmd_accuracy(args: argparse.Namespace) -> int:
    from drake_qmpc.studies.accuracy import AccuracyConfig, run_accuracy

    cfg = AccuracyConfig(robots=args.robots, samples=3 if args.quick else args.samples,
                         seed=args.seed, duration=args.duration, every=args.every,
                         quick=args.quick)
    out = Path(args.out)
    result = run_accuracy(cfg, out, log=lambda line: print(line, file=sys.stderr, flush=True))
    print((out / "accuracy.md").read_text())
    print(f"wrote {out}/accuracy.json, accuracy.md and {len(result['robots']) * 2} plots "
          f"({result['wall_time_s']:.0f} s)", file=sys.stderr)
    return EXIT_OK


def _add_compare(p: argparse.ArgumentParser) -> None:
    from drake_qmpc.studies.compare import CONDITIONS

    p.add_argument("--out", metavar="DIR", required=True, help="runs.csv (resumed), "
                   "results.json, report.md, report.html and the figures")
    p.add_argument("--conditions", type=_comma_list(str), default=None, help="comma-separated, "
                   f"of {', '.join(CONDITIONS)} (default: all; --quick: two)")
    p.add_argument("--robots", type=_comma_list(str), default=None, help="comma-separated "
                   "(default: table1,go1; --quick: table1)")
    p.add_argument("--seeds", metavar="N", type=int, default=None, help="seeded perturbations "
                   "per cell (default: 20; --quick: 3)")
    p.add_argument("--tuned", metavar="DIR", default=None, help="the tuned sets, "
                   "DIR/ROBOT/EXPERIMENT.yaml as qmpc tune-all writes them, or 'none' for each "
                   "scenario's own weights (default: docs/tuning/study)")
    p.add_argument("--accuracy", metavar="DIR", default=None, help="a qmpc accuracy folder whose "
                   "tables and plots the report includes (default: docs/results/accuracy)")
    p.add_argument("--quick", action="store_true", help="1 s runs of two conditions on table1 "
                   "with 3 seeds (minutes; CI)")
    _engine_options(p)


def _cmd_compare(args: argparse.Namespace) -> int:
    from drake_qmpc.studies.compare import QUICK
    from drake_qmpc.studies.compare_report import CompareConfig, run_compare

    cfg = CompareConfig()
    cfg.quick = args.quick
    cfg.conditions = args.conditions or (list(QUICK) if args.quick else cfg.conditions)
    cfg.robots = args.robots or (["table1"] if args.quick else cfg.robots)
    cfg.seeds = args.seeds if args.seeds is not None else (3 if args.quick else cfg.seeds)
    cfg.tuned = args.tuned or cfg.tuned
    cfg.accuracy = args.accuracy or cfg.accuracy
    out = Path(args.out)
    bar = tqdm(desc="compare", unit="run", file=sys.stderr, disable=None)

    def progress(done, total):
        bar.total = total
        bar.update(done - bar.n)

    try:
        result = run_compare(cfg, out, engine=args.engine, jobs=args.jobs, address=args.address,
                             progress=progress)
    finally:
        bar.close()
    print(f"{result['runs']} runs ({result['crashed']} crashed) in "
          f"{result['session_wall_s']:.0f} s; wrote {out}/report.md, report.html, results.json")
    return EXIT_OK
