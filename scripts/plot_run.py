#!/usr/bin/env python3
"""Simulate a scenario and plot base height and attitude against the reference, and the
MPC's vertical contact forces.

    python scripts/plot_run.py                               # trot_in_place, 2 s
    python scripts/plot_run.py stand_attitude --duration 8 --controller convex --out plots/

Writes ``OUT/SCENARIO_CONTROLLER.png`` (``--out`` is a folder, default the current one).
Uses the helpers of ``simulate_scenario.py`` next to it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

from drake_qmpc.core.layout import CONTACT_FORCES  # noqa: E402
from drake_qmpc.core.metrics import resample  # noqa: E402
from drake_qmpc.diagram import MakeQuadrupedDiagram  # noqa: E402
from drake_qmpc.errors import ConfigError  # noqa: E402
from drake_qmpc.run.logs import body_pose  # noqa: E402
from drake_qmpc.scenario import CONTROLLERS, load_scenario  # noqa: E402
from drake_qmpc.simulate import SimulateQuadruped  # noqa: E402


def plot_run(logs: dict, title: str, path: Path, weight: float | None = None) -> None:
    """Three panels over time: base height, roll/pitch/yaw (true and reference), f_z.

    Args:
        logs: ``SimulationResult.logs``.
        title: the figure's title; path: the PNG to write.
        weight: the robot's weight m g [N], drawn beside the sum of the forces, or None.
    """
    t, p, rpy = body_pose(logs, "plant_state")  # the true state
    t_ref, p_ref, rpy_ref = body_pose(logs, "body_reference")
    p_ref, rpy_ref = resample(t, t_ref, p_ref), resample(t, t_ref, rpy_ref)
    fig, (ax_z, ax_rpy, ax_f) = plt.subplots(3, 1, sharex=True, figsize=(10, 8))

    ax_z.plot(t, p[:, 2], label="base (true)")
    ax_z.plot(t, p_ref[:, 2], "k--", label="reference")
    ax_z.set_ylabel("height z [m]")

    for j, name in enumerate(("roll", "pitch", "yaw")):
        line, = ax_rpy.plot(t, rpy[:, j], label=name)
        ax_rpy.plot(t, rpy_ref[:, j], "--", color=line.get_color(), label=f"{name} reference")
    ax_rpy.set_ylabel("attitude [rad]")

    # The force logged at t is the plan in force over [t - mpc_period, t): steps-pre.
    forces = logs["contact_forces"]
    # A trot's diagonal pairs (FL+RR, FR+RL) carry equal forces: dash one of each pair.
    styles = {"FL": "-", "FR": "-", "RL": "--", "RR": "--"}
    for leg, sl in CONTACT_FORCES.blocks.items():
        ax_f.plot(forces["t"], forces["x"][:, sl][:, 2], styles.get(leg, "-"),
                  drawstyle="steps-pre", label=leg)
    total = forces["x"][:, 2::3].sum(axis=1)
    ax_f.plot(forces["t"], total, "k", drawstyle="steps-pre", lw=0.8, label="sum")
    if weight is not None:
        ax_f.axhline(weight, color="k", ls=":", lw=0.8, label="weight m g")
    ax_f.set_ylabel("MPC force f_z [N]")
    ax_f.set_xlabel("time [s]")

    for ax in (ax_z, ax_rpy, ax_f):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", default="trot_in_place",
                   help="a name in diagrams/ or a YAML path (default trot_in_place)")
    p.add_argument("--controller", choices=CONTROLLERS, default="proposed")
    p.add_argument("--duration", type=float, default=2.0,
                   help="simulated time [s] (default 2; 0 = the whole reference)")
    p.add_argument("--out", type=Path, default=Path("."), help="folder for the PNG")
    return p


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    if args.duration < 0:
        print(f"error: --duration must be >= 0, got {args.duration}", file=sys.stderr)
        return 2
    try:
        scenario = load_scenario(args.scenario).with_controller(args.controller)
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    qd = MakeQuadrupedDiagram(scenario)
    result = SimulateQuadruped(qd, duration=args.duration or None)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / f"{scenario.name}_{args.controller}.png"
    title = f"{scenario.name}, {args.controller} MPC" + (
        f" (fell at {result.fall_time_s:.2f} s)" if result.fell else "")
    plant = qd.plant
    weight = 9.81 * plant.CalcTotalMass(plant.CreateDefaultContext())
    plot_run(result.logs, title, path, weight=weight)
    print(f"simulated {result.sim_time_s:.2f} s; wrote {path} ({path.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
