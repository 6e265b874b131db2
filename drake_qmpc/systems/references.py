"""The reference generators' port contract: the motion generator of Fig. 2 as a system.

Two systems implement it, one per source of the body reference:

- :class:`drake_qmpc.systems.offline_reference.OfflineReference`: an offline body
  reference (the paper's experiments) and a fixed gait;
- :class:`drake_qmpc.systems.command_reference.CommandReference`: a velocity command and
  a requested gait, read from the ``command`` and ``gait`` inputs.

Both are thin systems over :class:`drake_qmpc.core.motion.MotionGenerator` with the same
ports, so the diagram wires them alike (``drake_qmpc.diagram`` picks one):

- inputs ``estimated_state`` (the estimate, ``model.state_layout``), ``foot_positions``
  (12, :data:`~drake_qmpc.core.layout.FOOT_POSITIONS`), ``command`` (6, a velocity command,
  :data:`~drake_qmpc.core.layout.COMMAND`) and ``gait`` (1, an index into
  :data:`~drake_qmpc.core.gait.GAIT_NAMES`); the offline reference ignores the last two;
- outputs ``mpc_command`` (a :class:`~drake_qmpc.core.mpc_qp.MpcCommand`),
  ``leg_reference`` (52, :data:`~drake_qmpc.core.layout.LEG_REFERENCE`) and
  ``body_reference`` (12, [p_ref, rpy_ref, v_ref, w_ref] at the current time,
  :data:`~drake_qmpc.core.layout.BODY_STATE`).

Their first discrete state group is the swing legs' bookkeeping [was_stance (4), lift-off
points (12)] (:meth:`drake_qmpc.core.motion.MotionGenerator.update_liftoff`).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector

from drake_qmpc.core.body_reference import BodyReference
from drake_qmpc.core.foothold import FootholdConfig
from drake_qmpc.core.gait import Gait
from drake_qmpc.core.layout import BODY_STATE, FOOT_POSITIONS, LEG_REFERENCE
from drake_qmpc.core.model import QuadrupedModel
from drake_qmpc.core.motion import MotionGenerator
from drake_qmpc.core.mpc_qp import MpcCommand

#: Size of the swing legs' bookkeeping: [was_stance (4), lift-off points (12)].
BOOKKEEPING_SIZE = 16


class ReferencePorts:
    """The reference contract's ports and bookkeeping, mixed into a reference generator's
    LeafSystem (``class MyReference(ReferencePorts, LeafSystem)``), which defines
    ``_CalcCommand``, ``_CalcLegReference`` and ``_CalcBodyReference``.

    :meth:`DeclareReferenceInputs` builds the motion generator and declares the inputs
    and the bookkeeping; :meth:`DeclareReferenceOutputs` the outputs.
    """

    def DeclareReferenceInputs(self, model: QuadrupedModel,
                               body_reference: BodyReference | None, gait: Gait, *,
                               horizon: int, dt: float, period: float,
                               foothold: FootholdConfig | None, command: np.ndarray,
                               initial_gait: int) -> None:
        """The motion generator, the four inputs and the bookkeeping (discrete state).

        Args:
            model: the robot; body_reference: the offline body reference (None: the
                caller gives the rows); gait: the gait (or the first one).
            horizon: MPC steps K; dt: MPC step [s]; period: the update period [s].
            foothold: the Raibert heuristic's parameters.
            command: (6,) the ``command`` input's default; initial_gait: the ``gait``
                input's.
        """
        layout = model.state_layout
        self._motion = MotionGenerator(body_reference, gait, horizon=horizon, dt=dt,
                                       period=period, geometry=model.geometry,
                                       foothold=foothold, layout=layout)
        self._layout = layout
        self._period = float(period)
        self._v = layout.v
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        self._feet_port = self.DeclareVectorInputPort("foot_positions", FOOT_POSITIONS.size)
        self._cmd_port = self.DeclareVectorInputPort("command", BasicVector(command))
        self._gait_port = self.DeclareVectorInputPort("gait", BasicVector([initial_gait]))
        self._book = self.DeclareDiscreteState(BOOKKEEPING_SIZE)

    def DeclareReferenceOutputs(self, empty: MpcCommand, body_prerequisites) -> None:
        """``mpc_command`` (``empty`` its model value), ``leg_reference`` and
        ``body_reference`` (depending on ``body_prerequisites``, a set of tickets)."""
        self._command_port = self.DeclareAbstractOutputPort(
            "mpc_command", lambda: AbstractValue.Make(empty), self._CalcCommand)
        self._leg_port = self.DeclareVectorOutputPort(
            "leg_reference", LEG_REFERENCE.size, self._CalcLegReference)
        self._body_port = self.DeclareVectorOutputPort(
            "body_reference", BODY_STATE.size, self._CalcBodyReference,
            prerequisites_of_calc=body_prerequisites)

    @property
    def motion(self) -> MotionGenerator:
        """The numpy motion generator this system evaluates."""
        return self._motion

    def _ReadInputs(self, context) -> tuple[np.ndarray, np.ndarray]:
        """The estimated state (as given) and the feet's contact points (4, 3) [m]."""
        return (np.asarray(self._state_port.Eval(context)),
                np.asarray(self._feet_port.Eval(context)).reshape(4, 3))
