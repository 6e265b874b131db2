"""``qmpc bench``'s MPC rows: how long the MPC update takes, and its parts.

A closed-loop simulation of each recorded sequence (``trot``: the first seconds of
``diagrams/trot_straight.yaml``, a standing start, the acceleration and the cruise;
``stand``: of ``stand_attitude.yaml``, standing while the attitude reference moves) gives
consecutive robot states at the MPC's 100 Hz. For every horizon K, the MPC command of each
state is rebuilt as the ``OfflineReference`` builds it, and for every variant and QP
backend a fresh :class:`~drake_qmpc.core.mpc_solver.CentroidalMpcSolver` runs the whole
sequence in order (so warm starts see what they see in the loop). Each call is timed whole
(state and reference in, prediction, QP assembly, solve, forces out), and its forces are
compared with a high-accuracy Clarabel solve of the same QP.

A row gives the call's parts (medians): ``pred`` (the input checks, the reference vector
and the prediction factors), ``asm`` (H and g), ``solve`` (the backend: the KKT hot start,
OSQP when it misses) and ``port``: what the ``CentroidalMpc`` LeafSystem adds around the
call in a Context (its two input ports, the CoM shift, Drake's unrestricted update storing
the plan and the counters, the ``contact_forces`` output once), the same sequence through
the system (:func:`time_mpc_system`).
"""

import dataclasses
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue

from drake_qmpc.core.estimation import contact_points_world
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.motion import MotionGenerator
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.core.qp_backends import QpOptions
from drake_qmpc.core.so3 import quat_wxyz_to_rotation
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import QmpcError
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import SimulateQuadruped
from drake_qmpc.systems.mpc import CentroidalMpc

#: Recorded sequences: name -> scenario file whose closed loop provides the states.
SEQUENCES = {"trot": "trot_straight", "stand": "stand_attitude"}


def robot_label(robot: str) -> str:
    """A robot's name in the rows: its models/ name, or a robot YAML's file stem."""
    return Path(str(robot)).stem


@dataclass
class RecordedSequence:
    """Consecutive plant states of a closed-loop run, at the MPC's rate."""

    name: str
    scenario: object  # drake_qmpc.scenario.Scenario
    times: np.ndarray  # (n,) [s]
    states: np.ndarray  # (n, 37) plant-layout states
    mass: float  # the plant's total mass, the MPC's m [kg]
    model: object = None  # drake_qmpc.core.model.QuadrupedModel of the robot


def record_sequence(name: str, instances: int, robot: str = "table1") -> RecordedSequence:
    """Simulate the sequence's scenario long enough for ``instances`` MPC updates.

    A trotting scenario stands until its gait's ``start_time``: those updates are left
    out, so a ``trot`` row is about trotting only.
    """
    scenario = load_scenario(SEQUENCES[name], robot=robot)
    period = scenario.mpc_period
    skip = max(0.0, scenario.gait.start_time) if scenario.gait.name != "stand" else 0.0
    full = scenario.sim_duration()
    if skip + instances * period > full + 1e-9:
        raise QmpcError(f"--instances {instances}: the {name} sequence ({SEQUENCES[name]}) "
                        f"has at most {int((full - skip) / period)}")
    scenario = dataclasses.replace(scenario, duration=skip + instances * period)
    qd = MakeQuadrupedDiagram(scenario)
    result = SimulateQuadruped(qd, stop_on_fall=False)
    log = result.logs["plant_state"]
    # The plant state is logged at the MPC's rate from t = 0.
    keep = np.flatnonzero(log["t"] >= skip - 1e-9)[:instances]
    return RecordedSequence(name=name, scenario=scenario, times=log["t"][keep],
                            states=log["x"][keep], mass=qd.mpc.config.mass, model=qd.model)


def mpc_commands(seq: RecordedSequence, horizon: int) -> list[tuple[np.ndarray, object]]:
    """Every recorded state (plant layout) with the MPC command (an
    :class:`~drake_qmpc.core.mpc_qp.MpcCommand`) the closed loop's motion generator would
    send at horizon K, in order."""
    sc, model = seq.scenario, seq.model
    layout = model.state_layout
    generator = MotionGenerator(
        sc.make_reference(), Gait(sc.gait),
        horizon=horizon, dt=sc.mpc.dt, period=sc.reference_period,
        geometry=model.geometry, foothold=sc.foothold, layout=layout)
    out = []
    for t, x in zip(seq.times, seq.states):
        feet = contact_points_world(x, model.geometry, layout)
        s = layout.unpack(np.array(x))
        out.append((x, generator.mpc_command(float(t), s["v"], feet)))
    return out


def mpc_instances(seq: RecordedSequence, commands: list[tuple]) -> list[tuple]:
    """The arguments of ``CentroidalMpcSolver.solve`` for every state and command of
    :func:`mpc_commands`."""
    layout = seq.model.state_layout
    out = []
    for x, cmd in commands:
        s = layout.unpack(np.array(x))
        out.append((s["p"], s["v"], quat_wxyz_to_rotation(s["quat"]), s["w"], cmd.feet,
                    cmd.schedule, cmd.reference))
    return out


def mpc_config(seq: RecordedSequence, variant: str, horizon: int, backend: str, **kw):
    """The sequence's MPC configuration of the bench's variant (its own weights,
    ``mpc.variants``), with the bench's horizon and backend."""
    cfg = dataclasses.replace(seq.scenario.mpc.resolved(variant), horizon=horizon,
                              backend=backend, mass=seq.mass, **kw)
    cfg.validate()
    return cfg


def reference_forces(seq: RecordedSequence, instances: list[tuple], variant: str,
                     horizon: int, indices: np.ndarray) -> dict[int, np.ndarray]:
    """High-accuracy Clarabel plans of the instances ``indices``: the interior point to
    1e-10, then one KKT solve on its active set (kept only if it verifies the KKT
    conditions). Without that polish Clarabel itself is ~1 N off at K = 40 (objective
    ~1e6, Hessian condition ~1e8; measured KKT residual 4e-4 against DAQP's 1e-9).
    Instances where even it falls back are left out."""
    qp = dataclasses.replace(seq.scenario.mpc.qp, clarabel_tol=1e-10, refine=True)
    assert isinstance(qp, QpOptions)
    solver = CentroidalMpcSolver(mpc_config(seq, variant, horizon, "clarabel", qp=qp))
    refs = {}
    sol = None
    for i in indices:
        sol = solver.solve(*instances[i], previous=sol)
        if not sol.fallback:
            refs[int(i)] = sol.forces
    return refs


def time_mpc_row(seq: RecordedSequence, instances: list[tuple], variant: str, horizon: int,
                 backend: str, refs: dict[int, np.ndarray], budget_s: float) -> dict:
    """Run the whole sequence through a fresh solver, timing every update."""
    solver = CentroidalMpcSolver(mpc_config(seq, variant, horizon, backend))
    # Untimed: one instance per contact count, so the once-per-size setup (Drake builds a
    # MathematicalProgram per QP size) stays out of the per-call numbers.
    seen = set()
    sol = None  # the previous plan, as the closed loop's Context holds it
    for inst in instances:
        n = int(np.count_nonzero(inst[5]))
        if n not in seen:
            seen.add(n)
            sol = solver.solve(*inst, previous=sol)
    total, pred, build, qp, n_vars, n_cons, errs = [], [], [], [], [], [], []
    fallbacks = 0
    start = time.perf_counter()
    for i, inst in enumerate(instances):
        t0 = time.perf_counter()
        sol = solver.solve(*inst, previous=sol)
        total.append(time.perf_counter() - t0)
        pred.append(sol.prediction_time_s)
        build.append(sol.build_time_s)
        qp.append(sol.qp_time_s)
        n_vars.append(sol.n_vars)
        n_cons.append(sol.n_constraints)
        fallbacks += bool(sol.fallback)
        if i in refs:
            errs.append(float(np.max(np.abs(sol.forces - refs[i]))))
        if time.perf_counter() - start > budget_s:
            break
    ms = np.array(total) * 1e3
    return {
        "kind": "mpc", "sequence": seq.name, "robot": robot_label(seq.scenario.robot),
        "variant": variant, "backend": backend,
        "horizon": horizon, "dt": float(seq.scenario.mpc.dt), "instances": len(ms),
        "n_vars": int(np.median(n_vars)), "n_vars_max": int(max(n_vars)),
        "n_constraints": int(np.median(n_cons)), "n_constraints_max": int(max(n_cons)),
        "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
        "max_ms": float(ms.max()), "mean_ms": float(ms.mean()),
        "prediction_ms_median": float(np.median(pred) * 1e3),
        "assembly_ms_median": float(np.median(np.subtract(build, pred)) * 1e3),
        "build_ms_median": float(np.median(build) * 1e3),
        "solve_ms_median": float(np.median(qp) * 1e3),
        "max_force_err_N": float(max(errs)) if errs else math.nan,
        "ref_samples": len(errs), "fallbacks": fallbacks,
        "truncated": len(ms) < len(instances),
    }


def time_mpc_system(seq: RecordedSequence, commands: list[tuple], variant: str,
                    horizon: int, backend: str, budget_s: float) -> float:
    """The median time [ms] the ``CentroidalMpc`` LeafSystem adds to its solve: the
    sequence through one system and Context (the closed loop's configuration, with the
    CoM shift), each update forced (``ExecuteForcedEvents``: the unrestricted update and
    its copy into the Context) and ``contact_forces`` evaluated once, less the solve's
    own ``solve_time_s``. The inputs are fixed before each update, untimed."""
    cfg = mpc_config(seq, variant, horizon, backend)
    if seq.scenario.mpc.com == "model":
        cfg = dataclasses.replace(cfg, com_B=list(seq.model.com_B))
    system = CentroidalMpc(cfg, period=seq.scenario.mpc_period, layout=seq.model.state_layout)
    context = system.CreateDefaultContext()
    state_in, command_in = (system.GetInputPort(name)
                            for name in ("estimated_state", "mpc_command"))
    forces_out = system.GetOutputPort("contact_forces")
    plan = system.GetOutputPort("plan")
    seen, extra = set(), []
    start = time.perf_counter()
    for x, cmd in commands:
        state_in.FixValue(context, x)
        command_in.FixValue(context, AbstractValue.Make(cmd))
        n = int(np.count_nonzero(cmd.schedule))
        t0 = time.perf_counter()
        system.ExecuteForcedEvents(context)
        forces_out.Eval(context)
        wall = time.perf_counter() - t0
        if n not in seen:  # the once-per-size setup stays out, as in time_mpc_row
            seen.add(n)
            continue
        extra.append(wall - plan.Eval(context).solve_time_s)
        if time.perf_counter() - start > budget_s:
            break
    return float(np.median(extra) * 1e3) if extra else math.nan


def mpc_rows(cfg, backends, out) -> None:
    """Every MPC row ``cfg`` (a ``BenchConfig``) asks for, handed to ``out`` as it
    completes: per sequence, horizon, variant and backend."""
    for seq_name in cfg.sequences:
        seq = record_sequence(seq_name, cfg.instances, cfg.robot)
        for K in cfg.horizons:
            commands = mpc_commands(seq, K)
            instances = mpc_instances(seq, commands)
            n = len(instances)
            samples = cfg.ref_samples
            if samples is None:
                samples = 0 if K <= 10 else 100
            count = n if samples <= 0 else min(n, samples)
            indices = np.unique(np.linspace(0, n - 1, count).round().astype(int))
            for variant in cfg.variants:
                refs = reference_forces(seq, instances, variant, K, indices)
                for backend in backends:
                    row = time_mpc_row(seq, instances, variant, K, backend, refs,
                                       cfg.row_budget_s)
                    row["port_ms_median"] = time_mpc_system(seq, commands, variant, K,
                                                            backend, cfg.row_budget_s)
                    out(row)
