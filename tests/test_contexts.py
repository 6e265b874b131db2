"""One diagram, many contexts: every system's state lives in the Context (Drake's rule).

A system object is a description. Simulating one diagram twice, or two contexts of it
advanced alternately, must give the results of each simulated alone: nothing a callback
writes may be kept on a system (plans, warm starts, counters, bookkeeping, filters).
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from threadpoolctl import threadpool_limits

from drake_qmpc.core.disturbances import Faults, TimeWindow
from drake_qmpc.core.estimation import TruthEstimatorNoise
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import load_scenario
from drake_qmpc.simulate import ReadResult, SetInitialState, SimulateQuadruped


@pytest.fixture(scope="module")
def diagram():
    """A trot with estimator noise and a window of failed QPs (the fallback path)."""
    sc = load_scenario("trot_in_place")
    sc = dataclasses.replace(
        sc, duration=1.2, sensor_noise=TruthEstimatorNoise(position=1e-4, angular_velocity=1e-3),
        faults=Faults(qp_failure=[TimeWindow(0.6, 0.65)]))
    return MakeQuadrupedDiagram(sc.with_controller("proposed"))


def assert_same(a, b):
    assert (a.mpc_solves, a.mpc_fallbacks, a.fell) == (b.mpc_solves, b.mpc_fallbacks, b.fell)
    assert a.logs.keys() == b.logs.keys()
    for name in a.logs:
        np.testing.assert_array_equal(a.logs[name]["t"], b.logs[name]["t"], err_msg=name)
        xa, xb = a.logs[name]["x"], b.logs[name]["x"]
        if name == "solve_info":  # its first column is the solve's wall time
            xa, xb = xa[:, 1:], xb[:, 1:]
        np.testing.assert_array_equal(xa, xb, err_msg=name)


def test_simulating_one_diagram_twice_gives_the_same_run(diagram):
    first = SimulateQuadruped(diagram)
    second = SimulateQuadruped(diagram)
    assert first.mpc_solves == 120 and first.mpc_fallbacks == 5  # counted per run
    assert not first.fell
    assert_same(first, second)


def test_two_contexts_advanced_alternately_match_each_alone(diagram):
    alone = SimulateQuadruped(diagram)
    # As SimulateQuadruped does: a multi-threaded BLAS sums in another order (1e-13).
    limits = threadpool_limits(limits=1)
    simulators = []
    for _ in range(2):
        simulator = Simulator(diagram.diagram)
        SetInitialState(diagram, simulator.get_mutable_context())
        simulator.Initialize()
        simulators.append(simulator)
    for t in (0.3, 0.62, 0.9, 1.2):  # the second one inside the fault window
        for simulator in simulators:
            simulator.AdvanceTo(t)
    limits.restore_original_limits()
    for simulator in simulators:
        assert_same(ReadResult(diagram, simulator.get_context()), alone)
