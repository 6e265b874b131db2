"""``qmpc bench``: how long the MPC update and the closed loop take.

Two parts:

1. **MPC update** (:mod:`drake_qmpc.studies.bench_mpc`): consecutive updates recorded from
   closed loops (``trot``, ``stand``), every horizon, variant and QP backend, each call
   timed whole and by its parts (prediction, assembly, solve, and the LeafSystem's port
   and cache work), its forces compared with a high-accuracy Clarabel solve.
2. **Closed loop.** The simulation of each scenario file on each robot of
   ``--sim-robots`` (default ``table1``), timed: ``rtf`` is simulated seconds per wall
   second, with the MPC at the scenario's 100 Hz (the robot's own defaults apply, as in
   ``qmpc run S --robot R``). No visualizer is attached. Each closed loop runs
   interleaved with its robot's bare plant (the plant held by Drake's C++ PID), 0.05 s of
   simulated time each in turn: its ``/bare`` column is its rtf over the bare plant's in
   the same turns. A ``bare_plant`` row per robot times the plant alone once more.

A benchmark is not a test: nothing here asserts a timing. ``tests/studies/test_bench.py``
runs a tiny smoke configuration to keep the command working. The command line
(``qmpc bench --help``) is :mod:`drake_qmpc.cli`'s.
"""

import dataclasses
import json
import math
import platform
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, MatrixGain
from threadpoolctl import threadpool_limits

from drake_qmpc.core.centroidal import VARIANTS as KNOWN_VARIANTS
from drake_qmpc.core.estimation import ESTIMATOR_KINDS
from drake_qmpc.core.qp_backends import available_backends, check_backend
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.errors import QmpcError
from drake_qmpc.robots.loading import AddQuadruped, SetStandingState
from drake_qmpc.robots.spec import load_robot_spec, resolve_urdf
from drake_qmpc.scenario import list_scenarios, load_scenario
from drake_qmpc.simulate import PrepareSimulator, ReadResult, SimulateQuadruped
from drake_qmpc.studies.bench_mpc import SEQUENCES, mpc_rows, robot_label

HORIZONS = (5, 10, 20, 40)
VARIANTS = ("proposed", "convex")
#: The paper's figures (Sec. IV-A, C++ with qpOASES).
PAPER_MS = {"mean": 0.089, "max": 0.18}


@dataclass
class BenchConfig:
    """What ``qmpc bench`` measures (the command-line options)."""

    # Consecutive MPC instances per sequence (100 per simulated second).
    instances: int = 600
    # Horizons K [steps] of the MPC rows.
    horizons: list[int] = field(default_factory=lambda: list(HORIZONS))
    # QP backends of the MPC rows (None: every backend installed here).
    backends: list[str] | None = None
    variants: list[str] = field(default_factory=lambda: list(VARIANTS))
    sequences: list[str] = field(default_factory=lambda: list(SEQUENCES))
    # Instances compared with the Clarabel reference per row, evenly spaced (0: all; None:
    # all up to K = 10, 100 beyond, where one reference solve takes 10-200 ms).
    ref_samples: int | None = None
    # Wall-time budget of one MPC row [s]; a row stops early (and says so) past it.
    row_budget_s: float = 30.0
    # Scenario files whose closed loop is timed (None: all of diagrams/), and a cap on
    # their simulated duration [s] (0: the scenario's own).
    sim_scenarios: list[str] | None = None
    sim_duration: float = 0.0
    # Backends of the timed closed loops.
    sim_backends: list[str] = field(default_factory=lambda: ["osqp"])
    # Robots of the timed closed loops and bare-plant rows (names in models/ or robot YAMLs).
    sim_robots: list[str] = field(default_factory=lambda: ["table1"])
    # The robot of the MPC rows' recorded sequences.
    robot: str = "table1"
    # State estimators (estimator.kind) of the timed closed loops; several run in turns,
    # 0.05 s of simulated time each (time_simulations_paired: paired rtf).
    sim_estimators: list[str] = field(default_factory=lambda: ["truth"])


# Closed-loop rows


def _bench_scenario(name: str, variant: str, backend: str, duration: float, robot: str,
                    estimator: str | None):
    """The scenario file ``name`` on ``robot`` as ``qmpc bench`` times it."""
    scenario = load_scenario(name, robot=robot).with_controller(variant)
    scenario = dataclasses.replace(scenario, mpc=dataclasses.replace(scenario.mpc,
                                                                       backend=backend))
    if duration > 0:
        scenario = dataclasses.replace(scenario,
                                       duration=min(duration, scenario.sim_duration()))
    if estimator is not None:
        scenario = dataclasses.replace(scenario, estimator=dataclasses.replace(
            scenario.estimator, kind=estimator))
    return scenario


def _sim_row(name, variant, backend, robot, scenario, result) -> dict:
    solve_ms = result.logs["solve_info"]["x"][1:, 0] * 1e3
    return {
        "kind": "sim", "scenario": name, "robot": robot_label(robot), "variant": variant,
        "backend": backend, "horizon": int(scenario.mpc.horizon),
        "mpc_period_s": float(scenario.mpc_period),
        "sim_s": float(result.sim_time_s), "wall_s": float(result.wall_time_s),
        "rtf": float(result.sim_time_s / result.wall_time_s), "fell": bool(result.fell),
        "mpc_median_ms": float(np.median(solve_ms)) if solve_ms.size else math.nan,
        "mpc_fallbacks": int(result.mpc_fallbacks),
        "estimator": scenario.estimator.kind,
    }


def time_simulation(name: str, variant: str, backend: str, duration: float,
                    robot: str = "table1", estimator: str | None = None) -> dict:
    """Simulate a scenario file on ``robot`` and time it (building the diagram is not
    timed) as a study runs it (the logs it scores, no measured foot forces: `qmpc run`,
    which logs them for its plots, takes some 8 % longer), interleaved with the bare
    plant (:func:`time_simulations_paired`); ``estimator`` replaces the scenario's
    ``estimator.kind``."""
    return time_simulations_paired(name, variant, backend, duration, robot, [estimator])[0]


#: Simulated seconds each closed loop of a paired set advances before the next's turn.
PAIRED_CHUNK_S = 0.05


def time_simulations_paired(name: str, variant: str, backend: str, duration: float,
                            robot: str, estimators: Sequence[str | None]) -> list[dict]:
    """:func:`time_simulation` of one scenario with each of ``estimators`` (None: the
    scenario's own) and the robot's bare plant (:func:`bare_plant_simulator`), in turns:
    each advances ``PAIRED_CHUNK_S`` of simulated time, the first of a turn rotating, so
    the machine's drift (25 % within an hour here) reaches them alike and their rtf
    ratios read the controller's cost. Each row's ``rtf_ratio`` is its rtf over the first
    estimator's, ``bare_rtf`` the bare plant's rtf over the same turns and ``bare_ratio``
    the row's rtf over it (the closed loop's speed in units of the plant's)."""
    runs = []
    for estimator in estimators:
        scenario = _bench_scenario(name, variant, backend, duration, robot, estimator)
        qd = MakeQuadrupedDiagram(scenario, log_measured_forces=False)
        runs.append([scenario, qd, PrepareSimulator(qd), 0.0])
    end = runs[0][0].sim_duration() if duration <= 0 else runs[0][0].duration
    bare = [None, None, bare_plant_simulator(robot), 0.0]
    loops = runs + [bare]
    n = max(1, math.ceil(end / PAIRED_CHUNK_S - 1e-9))
    with threadpool_limits(limits=1):
        for i in range(1, n + 1):
            t = min(end, i * PAIRED_CHUNK_S)
            for j in range(len(loops)):
                run = loops[(i + j) % len(loops)]
                simulator = run[2]
                if simulator.get_context().get_time() >= t - 1e-12 or (
                        run[1] is not None and run[1].monitor.GetFall(
                            run[1].monitor.GetMyContextFromRoot(simulator.get_context()))[0]):
                    continue
                wall = time.perf_counter()
                simulator.AdvanceTo(t)
                run[3] += time.perf_counter() - wall
    bare_time = bare[2].get_context().get_time()
    bare_rtf = bare_time / bare[3] if bare[3] > 0 else math.nan
    rows = []
    for scenario, qd, simulator, wall in runs:
        result = ReadResult(qd, simulator.get_context(), wall_time_s=wall)
        rows.append(_sim_row(name, variant, backend, robot, scenario, result))
    for row in rows:
        row["rtf_ratio"] = row["rtf"] / rows[0]["rtf"]
        row["paired"] = len(rows) > 1
        row["bare_rtf"] = float(bare_rtf)
        row["bare_ratio"] = row["rtf"] / bare_rtf
    return rows


def bare_plant_simulator(robot: str = "table1") -> Simulator:
    """The plant alone, held standing by Drake's C++ joint PID (no Python in the loop),
    initialized: what this machine simulates at the moment, for reading a closed loop's
    rtf (the host's speed here varies by 20 % over an hour)."""
    builder = DiagramBuilder()
    plant, _, _, model = AddQuadruped(builder, robot)
    L = model.state_layout
    select = np.zeros((24, L.size))  # joint positions and velocities, canonical order
    select[:12, L.q] = np.eye(12)
    select[12:, L.qd] = np.eye(12)
    select = select @ model.plant_to_state()
    to_actuation = model.torques_to_actuation()
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, model)
    desired = select @ plant.GetPositionsAndVelocities(context)
    sel = builder.AddSystem(MatrixGain(select))
    pid = builder.AddSystem(PidController(np.full(12, 80.0), np.zeros(12), np.full(12, 2.0)))
    ref = builder.AddSystem(ConstantVectorSource(desired))
    act = builder.AddSystem(MatrixGain(to_actuation))
    builder.Connect(plant.get_state_output_port(), sel.get_input_port())
    builder.Connect(sel.get_output_port(), pid.get_input_port_estimated_state())
    builder.Connect(ref.get_output_port(), pid.get_input_port_desired_state())
    builder.Connect(pid.get_output_port_control(), act.get_input_port())
    builder.Connect(act.get_output_port(), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    SetStandingState(plant, plant.GetMyMutableContextFromRoot(simulator.get_mutable_context()),
                     model)
    simulator.Initialize()
    return simulator


def time_bare_plant(duration: float = 3.0, robot: str = "table1") -> dict:
    """The bare plant (:func:`bare_plant_simulator`) simulated for ``duration`` [s], timed."""
    simulator = bare_plant_simulator(robot)
    wall = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - wall
    return {"kind": "plant", "scenario": "bare_plant", "robot": robot_label(robot),
            "variant": "-", "backend": "-",
            "horizon": 0, "sim_s": float(duration), "wall_s": float(wall),
            "rtf": float(duration / wall), "fell": False, "mpc_median_ms": math.nan}


# Driver and table


def run_bench(cfg: BenchConfig, emit) -> list[dict]:
    """Measure everything ``cfg`` asks for; ``emit(row)`` is called as rows complete.

    BLAS runs single-threaded throughout: the MPC's matrices are small (~100 x 100) and a
    multi-threaded BLAS only contends with the simulator on a 2-core machine (measured:
    QP assembly 4.6 ms -> 0.5 ms), as in every simulation (``SimulateQuadruped``).
    """
    with threadpool_limits(limits=1):
        return _run_bench(cfg, emit)


def _run_bench(cfg: BenchConfig, emit) -> list[dict]:
    backends = cfg.backends if cfg.backends is not None else available_backends()
    for name in list(backends) + list(cfg.sim_backends):
        try:
            check_backend(name)
        except ValueError as err:
            raise QmpcError(str(err)) from err
    for name in cfg.sequences:
        if name not in SEQUENCES:
            raise QmpcError(f"unknown sequence {name!r}; choose from {sorted(SEQUENCES)}")
    sims = cfg.sim_scenarios if cfg.sim_scenarios is not None else list(list_scenarios())
    rows = []

    def out(row):
        rows.append(row)
        emit(row)

    mpc_rows(cfg, backends, out)
    if sims:
        for robot in cfg.sim_robots:
            out(time_bare_plant(robot=robot))
    # The robots alternate innermost, so their rows of one scenario and controller run
    # minutes apart at most and their rtf ratio sees the same machine.
    for name in sims:
        for variant in cfg.variants:
            for backend in cfg.sim_backends:
                for robot in cfg.sim_robots:
                    if len(cfg.sim_estimators) > 1:
                        for row in time_simulations_paired(name, variant, backend,
                                                           cfg.sim_duration, robot,
                                                           cfg.sim_estimators):
                            out(row)
                    else:
                        out(time_simulation(name, variant, backend, cfg.sim_duration, robot,
                                            cfg.sim_estimators[0]))
    return rows


def format_row(row: dict) -> str:
    """One line of the table."""
    if row["kind"] == "mpc":
        err = row["max_force_err_N"]
        return (f"{row['sequence']:<6} {row['robot']:<9} {row['variant']:<9} "
                f"{row['backend']:<10} {row['horizon']:>3} {row['n_vars']:>5} "
                f"{row['n_constraints']:>5} {row['median_ms']:>8.3f} {row['p99_ms']:>8.3f} "
                f"{row['max_ms']:>8.3f} {row['prediction_ms_median']:>6.3f} "
                f"{row['assembly_ms_median']:>6.3f} {row['solve_ms_median']:>6.3f} "
                f"{row['port_ms_median']:>6.3f} {err:>9.2e} {row['instances']:>5}"
                f"{'*' if row['truncated'] else ''}")
    return (f"{row['scenario']:<22} {row['robot']:<9} {row['variant']:<9} "
            f"{row['backend']:<10} {row['horizon']:>3} {row['sim_s']:>7.2f} "
            f"{row['wall_s']:>7.2f} {row['rtf']:>6.2f} {row['mpc_median_ms']:>8.3f} "
            f"{row.get('estimator', '-'):<18}"
            f"{'' if 'bare_ratio' not in row else format(row['bare_ratio'], '>8.3f')}"
            f"{'' if not row.get('paired') else format(row['rtf_ratio'], '>8.3f')}"
            f"{'  FELL' if row['fell'] else ''}")


MPC_HEADER = (f"{'seq':<6} {'robot':<9} {'variant':<9} {'backend':<10} {'K':>3} {'vars':>5} "
              f"{'cons':>5} {'med ms':>8} {'p99 ms':>8} {'max ms':>8} {'pred':>6} "
              f"{'asm':>6} {'solve':>6} {'port':>6} {'err N':>9} {'n':>5}")
SIM_HEADER = (f"{'scenario':<22} {'robot':<9} {'variant':<9} {'backend':<10} {'K':>3} "
              f"{'sim s':>7} {'wall s':>7} {'rtf':>6} {'mpc ms':>8} {'estimator':<18}"
              f"{'/bare':>8}{'rtf/1st':>8}")


def row_printer(*, as_json: bool = False) -> Callable[[dict], None]:
    """An ``emit`` for :func:`run_bench` that prints each row as it comes: a line of the
    table under its header (printed again when the kind of row changes), or a JSON object."""
    last_header = [None]

    def emit(row: dict) -> None:
        if as_json:
            print(json.dumps(row), flush=True)
            return
        header = MPC_HEADER if row["kind"] == "mpc" else SIM_HEADER
        if last_header[0] != header:
            print("\n" + header, flush=True)
            last_header[0] = header
        print(format_row(row), flush=True)

    return emit


def banner() -> str:
    """The table's first line: this machine, and the paper's figures to read it against."""
    return (f"qmpc bench: {platform.processor() or platform.machine()}, "
            f"Python {platform.python_version()}; paper (C++, qpOASES): "
            f"{PAPER_MS['mean']} ms mean, {PAPER_MS['max']} ms max")


def check(cfg: BenchConfig) -> None:
    """Every option of ``cfg`` is valid and every robot it names loads (QmpcError naming the
    option, ConfigError for a robot), before anything is measured."""
    if cfg.instances < 1:
        raise QmpcError(f"--instances must be >= 1, got {cfg.instances}")
    if not cfg.horizons or min(cfg.horizons) < 1:
        raise QmpcError(f"--horizons must be positive integers, got {cfg.horizons}")
    for v in cfg.variants:
        if v not in KNOWN_VARIANTS:
            raise QmpcError(f"unknown variant {v!r}; choose from {KNOWN_VARIANTS}")
    if not cfg.row_budget_s > 0:
        raise QmpcError(f"--row-budget must be > 0, got {cfg.row_budget_s}")
    if cfg.sim_duration < 0:
        raise QmpcError(f"--sim-duration must be >= 0, got {cfg.sim_duration}")
    if not cfg.sim_robots:
        raise QmpcError("--sim-robots: name at least one robot (see `qmpc list`)")
    if not cfg.sim_estimators or any(e not in ESTIMATOR_KINDS for e in cfg.sim_estimators):
        raise QmpcError(f"--sim-estimators: choose from {', '.join(ESTIMATOR_KINDS)}, got "
                        f"{','.join(cfg.sim_estimators) or '(none)'}")
    # Every robot asked for loads before anything is measured: an unknown robot, a bad
    # robot YAML or a real robot without the robots extra is one line, not a traceback
    # minutes into the run.
    robots = list(cfg.sim_robots) if cfg.sim_scenarios != [] else []
    if cfg.sequences:
        robots.append(cfg.robot)
    for robot in dict.fromkeys(robots):
        resolve_urdf(load_robot_spec(robot))  # the YAML loads, its URDF is installed

