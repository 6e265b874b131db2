#!/usr/bin/env python3
"""Change an MPC weight, a torque gain or the horizon in Python; compare the controllers.

A scenario is a tree of dataclasses (``Scenario.mpc: MpcConfig``, ``Scenario.torque:
TorqueGains``, ...). Change it with ``dataclasses.replace`` on the nested config, check it
with ``validate()`` (a bad value raises a ConfigError naming the field, e.g.
``mpc.horizon``), and simulate it with the paper's linearization ("proposed"), the
convex MPC ("convex") and MIT's code ("mit") through ``scenario.with_controller`` (which
lays a variant's own ``mpc.variants`` weights over the shared ones).

    python scripts/change_a_gain.py                          # 4x the attitude weight
    python scripts/change_a_gain.py --w-theta 200 200 100 --horizon 5
    python scripts/change_a_gain.py --kd-stance 2 2 2 --duration 6 --out /tmp/gains

By default the scenario is ``stand_attitude`` (Sec. IV-C of the paper) with its standing
phase shortened to 0.25 s, so that a short run already tilts the body. Uses the helpers of
``simulate_scenario.py`` next to it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from drake_qmpc.core.experiments import StandAttitudeParams
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import ConfigError
from drake_qmpc.run.metrics import tracking_from_logs
from drake_qmpc.scenario import CONTROLLERS, Scenario, load_scenario
from drake_qmpc.simulate import SimulateQuadruped

sys.path.insert(0, str(Path(__file__).resolve().parent))
from simulate_scenario import solve_times  # noqa: E402


def changed(scenario: Scenario, args) -> tuple[Scenario, list[str]]:
    """``scenario`` with the changes asked for, validated, and a line per change."""
    mpc, torque, notes = scenario.mpc, scenario.torque, []
    if args.w_theta is not None:
        notes.append(f"mpc.w_theta {mpc.w_theta} -> {args.w_theta}")
        mpc = dataclasses.replace(mpc, w_theta=args.w_theta)
    if args.horizon is not None:
        notes.append(f"mpc.horizon {mpc.horizon} -> {args.horizon}")
        mpc = dataclasses.replace(mpc, horizon=args.horizon)
    if args.kd_stance is not None:
        notes.append(f"torque.kd_stance {torque.kd_stance} -> {args.kd_stance}")
        torque = dataclasses.replace(torque, kd_stance=args.kd_stance)
    new = dataclasses.replace(scenario, mpc=mpc, torque=torque)
    new.validate()  # raises ConfigError("mpc.horizon must be a positive integer, got 0")
    return new, notes


def attitude_errors(scenario: Scenario, duration: float) -> dict:
    """Simulate ``scenario``; roll and pitch errors of the true base [rad], median solve
    time [ms] and whether the robot fell."""
    result = SimulateQuadruped(MakeQuadrupedDiagram(scenario), duration=duration)
    err = tracking_from_logs(result.logs)["errors"]
    return {"roll": err["roll"], "pitch": err["pitch"], "fell": result.fell,
            "solve_median_ms": float(np.median(solve_times(result.logs)[1:]) * 1e3)}


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default="stand_attitude",
                   help="a name in diagrams/ or a YAML path (default stand_attitude)")
    p.add_argument("--w-theta", type=float, nargs=3, default=[800.0, 800.0, 400.0],
                   metavar=("ROLL", "PITCH", "YAW"),
                   help="MPC orientation weight w_theta of Eq. (31) [1/rad^2] "
                        "(default 800 800 400, 4x the scenario files')")
    p.add_argument("--horizon", type=int, default=None,
                   help="MPC horizon K [steps] (default: the scenario's)")
    p.add_argument("--kd-stance", type=float, nargs=3, default=None,
                   metavar=("ABAD", "HIP", "KNEE"),
                   help="stance-leg joint damping K_d^q of Eq. (7) [N m s/rad]")
    p.add_argument("--duration", type=float, default=3.0, help="simulated time [s] (default 3)")
    p.add_argument("--out", type=Path, default=None, help="folder to write comparison.json into")
    return p


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    if not args.duration > 0:
        print(f"error: --duration must be > 0, got {args.duration}", file=sys.stderr)
        return 2
    try:
        base = load_scenario(args.scenario)
        if isinstance(base.reference, StandAttitudeParams):
            # The reference's parameters are a dataclass too: start tilting sooner.
            base = dataclasses.replace(
                base, reference=dataclasses.replace(base.reference, settle_time=0.25))
        new, notes = changed(base, args)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2

    print(f"{base.name}, {args.duration:g} s; changed: {'; '.join(notes) or 'nothing'}")
    print(f"{'controller':10s} {'config':9s} {'roll max / mean [rad]':>22s} "
          f"{'pitch max / mean [rad]':>23s} {'solve median [ms]':>18s}")
    rows = []
    for controller in CONTROLLERS:
        for label, scenario in (("baseline", base), ("changed", new)):
            r = attitude_errors(scenario.with_controller(controller), args.duration)
            rows.append({"controller": controller, "config": label, **r})
            print(f"{controller:10s} {label:9s} "
                  f"{r['roll']['max']:12.4f} / {r['roll']['mean']:.4f} "
                  f"{r['pitch']['max']:13.4f} / {r['pitch']['mean']:.4f} "
                  f"{r['solve_median_ms']:18.3f}" + ("  FELL" if r["fell"] else ""))

    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "comparison.json"
        path.write_text(json.dumps({"scenario": base.name, "duration_s": args.duration,
                                    "changes": notes, "units": "rad, ms",
                                    "runs": rows}, indent=2))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
