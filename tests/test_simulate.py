"""Simulating the diagram (simulate.py): the initial state, the run and its result."""

import dataclasses

import numpy as np
import pytest

from drake_qmpc.core.fall import FallCriteria
from drake_qmpc.core.layout import log_layouts
from drake_qmpc.diagram import MakeQuadrupedDiagram
from drake_qmpc.scenario import Scenario, load_scenario
from drake_qmpc.simulate import SetInitialState, SimulateQuadruped


@pytest.fixture(scope="module")
def delayed():
    """A stand whose estimator reads the true state 3 ms late."""
    sc = dataclasses.replace(Scenario(), duration=0.3)
    sc.latency.sensing = 0.003
    return MakeQuadrupedDiagram(sc)


def test_the_initial_state_stands_and_fills_the_sensing_delay(delayed):
    context = delayed.diagram.CreateDefaultContext()
    SetInitialState(delayed, context)
    (delay,) = delayed.sensing_delays
    delay_context = delay.GetMyContextFromRoot(context)
    true_state = delay.get_input_port().Eval(delay_context)
    # The line holds the standing robot, as if it had stood there before.
    np.testing.assert_array_equal(delay.get_output_port().Eval(delay_context), true_state)
    L = delayed.model.state_layout
    assert true_state[L.p][2] > 0.2 and np.all(true_state[L.qd] == 0.0)


def test_a_run_reads_its_logs_counters_and_fall(delayed):
    times = []
    result = SimulateQuadruped(delayed, progress=times.append)
    assert result.sim_time_s == pytest.approx(0.3) and not result.fell
    assert result.fall_time_s is None and result.fall_reason is None
    assert result.mpc_solves == 30 and result.mpc_fallbacks == 0
    assert set(result.logs) == set(delayed.loggers)
    layouts = log_layouts(delayed.model.joint_names)
    for name, log in result.logs.items():
        assert log["x"].shape == (len(log["t"]), layouts[name].size), name
    assert {name: lay.columns for name, lay in result.log_layouts.items()} == {
        name: lay.columns for name, lay in layouts.items()}
    # The progress callback is called about every 0.1 s of simulated time.
    assert times[0] == 0.0 and len(times) in (3, 4) and np.all(np.diff(times) >= 0.1 - 1e-9)


def test_a_duration_must_be_positive(delayed):
    with pytest.raises(ValueError, match="duration must be > 0"):
        SimulateQuadruped(delayed, duration=0.0)


def test_a_fall_records_its_reason():
    sc = dataclasses.replace(load_scenario("stand_attitude"), duration=1.5)
    result = SimulateQuadruped(MakeQuadrupedDiagram(sc.with_controller("proposed")),
                               fall=FallCriteria(max_tilt=0.05))
    assert result.fell and result.fall_reason["reason"] == "tilt"
    assert 0.05 < result.fall_reason["value"] < 0.08
    assert result.fall_reason["text"].startswith("tilt 0.05 rad above max_tilt 0.05 rad") \
        or result.fall_reason["text"].startswith("tilt 0.06")
