"""The reference contract (systems/references.py): the offline and the command-driven
reference generators have the same ports, so the diagram wires them alike."""

import numpy as np

from drake_qmpc.core.command import CommandLimits, CommandMode, CommandTimelineParams
from drake_qmpc.core.experiments import stand
from drake_qmpc.core.gait import Gait, GaitConfig
from drake_qmpc.systems.command_reference import CommandReference
from drake_qmpc.systems.offline_reference import OfflineReference


def ports(system):
    return ([(p.get_name(), p.size()) for p in
             (system.get_input_port(i) for i in range(system.num_input_ports()))],
            [p.get_name() for p in
             (system.get_output_port(i) for i in range(system.num_output_ports()))])


def test_both_references_have_the_same_ports(table1_model):
    offline = OfflineReference(table1_model, stand(duration=1.0),
                               Gait(GaitConfig(name="stand")), horizon=5, dt=0.05)
    mode = CommandMode(limits=CommandLimits(), gaits=CommandTimelineParams().gait_configs())
    command = CommandReference(table1_model, mode, horizon=5, dt=0.05)
    assert ports(offline) == ports(command)
    inputs, outputs = ports(offline)
    assert [name for name, _ in inputs] == ["estimated_state", "foot_positions", "command",
                                            "gait"]
    assert outputs == ["mpc_command", "leg_reference", "body_reference"]
    # Their first state group is the swing legs' bookkeeping.
    for system in (offline, command):
        assert system.CreateDefaultContext().get_discrete_state(0).size() == 16
    np.testing.assert_array_equal(
        command.GetInputPort("command").Allocate().get_value().get_value(), mode.default)
