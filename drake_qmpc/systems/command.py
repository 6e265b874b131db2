"""CommandTimelineSource: a scenario's command timeline as the diagram's command and gait."""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.command import CommandTimelineParams, timeline_at
from drake_qmpc.core.layout import COMMAND


class CommandTimelineSource(LeafSystem):
    """The command and requested gait of a timeline, as functions of time.

    .. pydrake_system::

        name: CommandTimelineSource
        output_ports:
        - command
        - gait

    ``command`` (6,) is :data:`~drake_qmpc.core.layout.COMMAND`; ``gait`` (1,) an index
    into :data:`~drake_qmpc.core.gait.GAIT_NAMES` (:func:`drake_qmpc.core.command.timeline_at`).
    Stateless.
    """

    def __init__(self, params: CommandTimelineParams):
        super().__init__()
        params.validate()
        self._params = params
        ticket = {self.time_ticket()}
        self.DeclareVectorOutputPort("command", COMMAND.size, self._CalcCommand,
                                     prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("gait", 1, self._CalcGait, prerequisites_of_calc=ticket)

    def _CalcCommand(self, context, output: BasicVector):
        output.SetFromVector(timeline_at(self._params, context.get_time())[0])

    def _CalcGait(self, context, output: BasicVector):
        output.SetFromVector([float(timeline_at(self._params, context.get_time())[1])])
