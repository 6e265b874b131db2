#!/usr/bin/env python3
"""One MPC update with the numpy core alone (no Drake diagram, no simulator).

1. A robot standing level at rest, asked to keep standing: the QP (30) spreads its weight
   over the four feet.
2. The same robot rolled and pitched while turning: the two linearizations predict the
   attitude differently for the same forces, and a nonlinear single-rigid-body rollout
   (RK4) tells which is closer. The proposed one (the paper) rotates the
   inertia by the whole orientation, I_0 = R_0 I_B R_0^T, and keeps the gyroscopic term
   w x I w; the convex MPC ([36]) uses the yaw rotation only and drops that term.

    python scripts/mpc_step.py
    python scripts/mpc_step.py --roll 0.5 --omega 2 0 1 --duration 1.0 --out /tmp/mpc

``--duration`` is the horizon's length K dt [s] (default 0.5 s: K = 10 steps of 0.05 s).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from drake_qmpc.core.centroidal import prediction_matrices, unpack_states
from drake_qmpc.core.constants import GRAVITY_W
from drake_qmpc.core.leg_kinematics import (
    DEFAULT_GEOMETRY,
    LEG_NAMES,
    NOMINAL_BASE_HEIGHT,
    nominal_foot_positions_base,
)
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import MpcReference
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.core.rigid_body import srb_rollout
from drake_qmpc.core.so3 import rpy_to_rotation


def standing_feet(p0: np.ndarray) -> np.ndarray:
    """(4, 3) world contact points of the nominal stance under a level base at p0 [m]:
    each foot sphere's center below its hip, minus the sphere's radius."""
    feet = p0 + nominal_foot_positions_base()
    feet[:, 2] -= DEFAULT_GEOMETRY.foot_radius
    return feet


def stand_still(p0: np.ndarray, K: int) -> MpcReference:
    """Reference x_1..x_K: stay at p0, level, at rest."""
    return MpcReference(p=np.tile(p0, (K, 1)), v=np.zeros((K, 3)),
                        R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))


def print_forces(label: str, forces: np.ndarray) -> None:
    print(f"  {label}")
    for leg, f in zip(LEG_NAMES, np.round(forces, 2) + 0.0):  # + 0.0: no "-0.00"
        print(f"    {leg}: f = ({f[0]:7.2f}, {f[1]:7.2f}, {f[2]:7.2f}) N")


def make_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--duration", type=float, default=0.5,
                   help="horizon length K dt [s] (default 0.5, K = 10 with dt = 0.05 s)")
    p.add_argument("--roll", type=float, default=0.3, help="roll of case 2 [rad]")
    p.add_argument("--pitch", type=float, default=0.2, help="pitch of case 2 [rad]")
    p.add_argument("--omega", type=float, nargs=3, default=[1.5, -1.0, 1.0],
                   metavar=("WX", "WY", "WZ"), help="angular velocity w_WB_W of case 2 [rad/s]")
    p.add_argument("--out", type=Path, default=None, help="folder to write mpc_step.json into")
    return p


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    config = MpcConfig()  # Table I's body, the default weights
    K = round(args.duration / config.dt)
    if K < 1:
        print(f"error: --duration must be at least dt = {config.dt} s, got {args.duration}",
              file=sys.stderr)
        return 2
    config = dataclasses.replace(config, horizon=K)
    p0 = np.array([0.0, 0.0, NOMINAL_BASE_HEIGHT])  # CoM at the base origin [m]
    feet = standing_feet(p0)
    schedule = np.ones((4, K), dtype=bool)  # all four feet in stance over the horizon
    weight = -config.mass * GRAVITY_W[2]

    # 1. Standing level at rest.
    mpc = CentroidalMpcSolver(config)
    sol = mpc.solve(p0, np.zeros(3), np.eye(3), np.zeros(3), feet, schedule,
                    stand_still(p0, K))
    # The next update starts from this plan (warm start, and the fallback if a QP fails).
    again = mpc.solve(p0, np.zeros(3), np.eye(3), np.zeros(3), feet, schedule,
                      stand_still(p0, K), previous=sol)
    # f_0 carries a little more than the weight: the plan's forces near the horizon's
    # end are lighter (they act on few predicted states), and the earlier ones make up.
    f0 = sol.first_forces
    print(f"1. standing, K = {K} x {config.dt} s, m = {config.mass} kg "
          f"(weight m g = {weight:.2f} N): {sol.status}, {sol.n_vars} variables")
    print_forces("forces f_0 to apply now:", f0)
    print(f"  sum f_z = {f0[:, 2].sum():.2f} N; first solve {sol.solve_time_s * 1e3:.2f} ms "
          f"(builds the program), warm-started again {again.solve_time_s * 1e3:.3f} ms")

    # 2. Tilted and turning: the same forces through both linearizations, Eq. (9)-(29).
    R0 = rpy_to_rotation([args.roll, args.pitch, 0.0])
    w0 = np.asarray(args.omega, dtype=float)
    inertia_body = np.diag(config.inertia)
    f = sol.forces.reshape(-1)  # the standing plan, stacked k outer, foot inner
    predicted = {}
    for variant in ("proposed", "convex"):
        A, b = prediction_matrices(config.mass, inertia_body, p0, np.zeros(3), R0, w0, feet,
                                   config.dt, K, variant=variant)
        predicted[variant] = unpack_states(A @ f + b, K)
    gap = predicted["proposed"]["dtheta"] - predicted["convex"]["dtheta"]
    truth = srb_rollout(config.mass, inertia_body, p0, np.zeros(3), R0, w0, sol.forces, feet,
                        config.dt, substeps=20)
    errors = {v: float(np.abs(s["dtheta"] - truth["dtheta"]).max()) for v, s in predicted.items()}
    print(f"2. rolled {args.roll} rad, pitched {args.pitch} rad, turning at w0 = "
          f"{w0.tolist()} rad/s, the standing forces held over the horizon:")
    for variant, states in predicted.items():
        dtheta, omega = states["dtheta"][-1], states["omega"][-1]
        print(f"  {variant:8s} predicts after {K * config.dt:.2f} s: "
              f"dtheta = ({dtheta[0]:+.4f}, {dtheta[1]:+.4f}, {dtheta[2]:+.4f}) rad, "
              f"omega = ({omega[0]:+.3f}, {omega[1]:+.3f}, {omega[2]:+.3f}) rad/s")
    dtheta = truth["dtheta"][-1]
    print(f"  nonlinear  rollout after {K * config.dt:.2f} s: "
          f"dtheta = ({dtheta[0]:+.4f}, {dtheta[1]:+.4f}, {dtheta[2]:+.4f}) rad")
    print(f"  the predictions differ by up to {np.abs(gap).max():.4f} rad in attitude; "
          f"largest error against the rollout: proposed {errors['proposed']:.4f} rad, "
          f"convex {errors['convex']:.4f} rad")

    # And the plan each MPC would choose there (to bring the body level and at rest).
    plans = {}
    for variant in ("proposed", "convex"):
        solver = CentroidalMpcSolver(dataclasses.replace(config, variant=variant))
        plans[variant] = solver.solve(p0, np.zeros(3), R0, w0, feet, schedule,
                                      stand_still(p0, K))
        print_forces(f"{variant} MPC's forces f_0 ({plans[variant].status}):",
                     plans[variant].first_forces)

    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "mpc_step.json"
        path.write_text(json.dumps({
            "horizon": K, "dt_s": config.dt, "weight_N": weight,
            "standing_forces_N": f0.tolist(),
            "tilted": {"rpy_rad": [args.roll, args.pitch, 0.0], "omega_rad_s": w0.tolist(),
                       "max_attitude_gap_rad": float(np.abs(gap).max()),
                       "max_attitude_error_vs_rollout_rad": errors,
                       "forces_N": {v: s.first_forces.tolist() for v, s in plans.items()}},
        }, indent=2))
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
