#!/usr/bin/env python3
"""Simulate one scenario and read its logs: tracking error and MPC solve times.

The first thing to try: load a scenario file from ``diagrams/``, build the closed loop of
the paper's Fig. 2 as a Drake Diagram, simulate it and look at what was logged.

    python scripts/simulate_scenario.py                       # trot_in_place, 2 s
    python scripts/simulate_scenario.py stand_attitude --duration 6 --controller convex
    python scripts/simulate_scenario.py my_scenario.yaml --out /tmp/run   # + logs.npz

Every logged signal is ``result.logs[name] = {"t": (N,), "x": (N, n)}``; its columns are
named by ``drake_qmpc.core.layout.LOG_LAYOUTS[name]`` (e.g. ``x[:, STATE.p]`` is the base
position of the plant state, ``x[:, SOLVE_INFO.solve_time_s]`` the MPC's solve time).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from drake_qmpc.core.layout import LOG_LAYOUTS, SOLVE_INFO, STATE
from drake_qmpc.core.metrics import new_solve_rows, solve_time_stats
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.run.metrics import tracking_from_logs
from drake_qmpc.scenario import CONTROLLERS, list_scenarios, load_scenario
from drake_qmpc.simulate import SimulateQuadruped


def solve_times(logs: dict) -> np.ndarray:
    """Wall time of each MPC solve [s]: one row per new solve (the row logged at t = 0
    holds the initial plan, before any solve)."""
    info = logs["solve_info"]["x"]
    rows = new_solve_rows(info[:, SOLVE_INFO.n_solves].ravel())
    return info[rows, SOLVE_INFO.solve_time_s].ravel()


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default="trot_in_place",
                   help=f"a name in diagrams/ ({', '.join(list_scenarios())}) or a YAML path")
    p.add_argument("--controller", choices=CONTROLLERS, default="proposed",
                   help="the paper's linearization or the convex MPC it compares against")
    p.add_argument("--duration", type=float, default=2.0,
                   help="simulated time [s] (default 2; 0 = the whole reference)")
    p.add_argument("--out", type=Path, default=None,
                   help="folder to write logs.npz into (every log and its column names)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    try:
        scenario = load_scenario(args.scenario).with_controller(args.controller)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if args.duration < 0:
        print(f"error: --duration must be >= 0, got {args.duration}", file=sys.stderr)
        return 2

    # The diagram is a description; SimulateQuadruped runs it in a fresh Context from the
    # standing state and reads the loggers back.
    qd = MakeQuadrupedDiagram(scenario)
    result = SimulateQuadruped(qd, duration=args.duration or None)
    logs = result.logs

    print(f"{scenario.name}, {args.controller} MPC: {result.sim_time_s:.2f} s simulated in "
          f"{result.wall_time_s:.2f} s ({result.sim_time_s / result.wall_time_s:.2f}x real "
          f"time); fell: {'yes, at %.2f s' % result.fall_time_s if result.fell else 'no'}")

    # Tracking error of the true base state against the body reference (the definition
    # qmpc run and qmpc sweep use).
    errors = tracking_from_logs(logs)["errors"]
    print("tracking error of the true base pose (max / time mean):")
    for coord, err in errors.items():
        unit = "m" if coord in ("x", "y", "z") else "rad"
        print(f"  {coord:5s} {err['max']:.4f} / {err['mean']:.4f} {unit}")

    # The first solve also builds the QP program (tens of ms): report it on its own.
    times = solve_times(logs)
    if len(times) < 2:
        print(f"MPC: {result.mpc_solves} solves (simulate longer for solve-time statistics)")
    else:
        stats = solve_time_stats(times[1:], result.mpc_fallbacks)
        print(f"MPC: {result.mpc_solves} solves, {result.mpc_fallbacks} fallbacks; first "
              f"solve {times[0] * 1e3:.2f} ms, then median {stats['p50_ms']:.3f} ms, "
              f"p99 {stats['p99_ms']:.3f} ms, max {stats['max_ms']:.3f} ms")

    # A column by its name: the last commanded vertical force of the front-left foot.
    forces = LOG_LAYOUTS["contact_forces"]
    fz_fl = logs["contact_forces"]["x"][-1, forces.columns.index("f_FL_z")]
    z = logs["plant_state"]["x"][-1, STATE.p][2]
    print(f"final base height {z:.4f} m; front-left foot force f_z {fz_fl:.2f} N")

    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        arrays = {}
        for name, log in logs.items():
            arrays[f"{name}.t"], arrays[f"{name}.x"] = log["t"], log["x"]
            arrays[f"{name}.columns"] = np.array(LOG_LAYOUTS[name].columns)
        np.savez_compressed(args.out / "logs.npz", **arrays)
        print(f"wrote {args.out / 'logs.npz'} (np.load it: 'plant_state.x', "
              f"'plant_state.columns', ...)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
