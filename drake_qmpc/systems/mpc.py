"""CentroidalMpc: the linearized-centroidal MPC of Section III as a Drake LeafSystem."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.layout import CONTACT_FORCES, SOLVE_INFO, STATE, VectorLayout
from drake_qmpc.core.mpc_config import MpcConfig
from drake_qmpc.core.mpc_qp import MpcCommand, MpcReference, MpcSolution, com_reference, com_state
from drake_qmpc.core.mpc_solver import CentroidalMpcSolver
from drake_qmpc.core.so3 import quat_wxyz_to_rotation


class CentroidalMpc(LeafSystem):
    """Solves the QP (30) at 100 Hz and holds the contact forces f_opt between solves.

    .. pydrake_system::

        name: CentroidalMpc
        input_ports:
        - estimated_state
        - mpc_command
        output_ports:
        - contact_forces
        - plan
        - solve_info

    ``contact_forces`` (12,) are f_0 of the latest plan, per foot in world (leg order),
    the forces the ground applies to the feet [N]. ``plan`` is the whole
    :class:`~drake_qmpc.core.mpc_qp.MpcSolution` with its status and solve time;
    ``solve_info`` its summary (:data:`~drake_qmpc.core.layout.SOLVE_INFO`).

    State (all in the Context): the latest plan (abstract; the next solve's warm start and
    fallback) and the counters [n_solves, n_fallbacks] (discrete). Parameter: the fault
    windows, ``((start, end), ...)`` [s], inside which every solve is treated as failed.
    """

    def __init__(self, config: MpcConfig, *, period: float = 0.01, failure_windows=(),
                 layout: VectorLayout = STATE):
        super().__init__()
        config.validate()
        if not period > 0:
            raise ValueError(f"mpc period must be > 0, got {period}")
        self._solver = CentroidalMpcSolver(config)
        self._solver.warm_up()  # the compiled kernels, loaded while the diagram is built
        self._layout = layout
        com_B = np.asarray(config.com_B, dtype=float)
        self._com_B = com_B if np.any(com_B != 0.0) else None
        if self._com_B is not None:
            com_state(np.zeros(3), np.zeros(3), np.eye(3), np.zeros(3), self._com_B)
        self._state_port = self.DeclareVectorInputPort("estimated_state", layout.size)
        K = config.horizon
        empty = MpcReference(p=np.zeros((K, 3)), v=np.zeros((K, 3)),
                             R=np.tile(np.eye(3), (K, 1, 1)), w=np.zeros((K, 3)))
        self._command_port = self.DeclareAbstractInputPort(
            "mpc_command", AbstractValue.Make(
                MpcCommand(0.0, empty, np.ones((4, K), bool), np.zeros((K, 4, 3)))))
        initial = self._solver.initial_plan()
        self._plan = self.DeclareAbstractState(AbstractValue.Make(initial))
        self._counters = self.DeclareDiscreteState(2)  # [n_solves, n_fallbacks]
        windows = tuple((float(w.start), float(w.end)) for w in failure_windows)
        self._failures = self.DeclareAbstractParameter(AbstractValue.Make(windows))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=period, offset_sec=0.0,
                                                    update=self._Solve)
        # Lets tests and tools run one solve on demand (ExecuteForcedEvents).
        self.DeclareForcedUnrestrictedUpdateEvent(self._Solve)
        ticket = {self.abstract_state_ticket(self._plan)}
        self.DeclareVectorOutputPort("contact_forces", CONTACT_FORCES.size, self._CalcForces,
                                     prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort("plan", lambda: AbstractValue.Make(initial),
                                       self._CalcPlan, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "solve_info", SOLVE_INFO.size, self._CalcInfo,
            prerequisites_of_calc={self.abstract_state_ticket(self._plan),
                                   self.discrete_state_ticket(self._counters)})

    @property
    def config(self) -> MpcConfig:
        """The MPC's configuration (mass, weights, horizon, backend)."""
        return self._solver.config

    def GetCounters(self, context) -> tuple[int, int]:
        """(n_solves, n_fallbacks) so far in ``context`` (this system's or the root's)."""
        n_solves, n_fallbacks = self._Mine(context).get_discrete_state(
            self._counters).get_value()
        return int(n_solves), int(n_fallbacks)

    def SetFailureWindows(self, context, windows) -> None:
        """Replace the fault windows ``((start, end), ...)`` [s] in ``context``."""
        value = tuple((float(a), float(b)) for a, b in windows)
        self._Mine(context).get_mutable_abstract_parameter(self._failures).set_value(value)

    def _Mine(self, context):
        # This system's context, from it or from the root context of its diagram.
        return self.GetMyMutableContextFromRoot(context)

    def SolverInputs(self, context) -> dict:
        """What the solve at ``context`` (this system's) gives the solver: the CoM's state
        ``p0, v0, R0, w0`` (world; R0 NaN for a non-finite estimate), the command's
        ``feet`` (K, 4, 3) and ``schedule`` (4, K), and the (CoM) ``reference``."""
        x = np.asarray(self._state_port.Eval(context))
        cmd: MpcCommand = self._command_port.Eval(context)
        s = self._layout.unpack(x)
        # On floats (no numpy warning); a non-finite estimate gives the solver's fallback.
        quat = s["quat"].tolist()
        R0 = quat_wxyz_to_rotation(quat) if all(map(math.isfinite, quat)) \
            else np.full((3, 3), np.nan)
        # The body reference and the estimate are the base origin's; the model of
        # (9)-(29) is about the CoM, a point fixed in the base (MpcConfig.com_B).
        reference, p0, v0 = cmd.reference, s["p"], s["v"]
        if self._com_B is not None:
            p0, v0 = com_state(p0, v0, R0, s["w"], self._com_B)
            reference = com_reference(reference, self._com_B)
        return {"p0": p0, "v0": v0, "R0": R0, "w0": s["w"], "feet": cmd.feet,
                "schedule": cmd.schedule, "reference": reference}

    def _Solve(self, context, state):
        inputs = self.SolverInputs(context)
        t = context.get_time()
        windows = context.get_abstract_parameter(self._failures).get_value()
        previous: MpcSolution = context.get_abstract_state(self._plan).get_value()
        sol = self._solver.solve(inputs["p0"], inputs["v0"], inputs["R0"], inputs["w0"],
                                 inputs["feet"], inputs["schedule"], inputs["reference"],
                                 previous=previous,
                                 inject_failure=any(a <= t < b for a, b in windows))
        state.get_mutable_abstract_state(self._plan).set_value(sol)
        n_solves, n_fallbacks = context.get_discrete_state(self._counters).get_value()
        state.get_mutable_discrete_state(self._counters).SetFromVector(
            [n_solves + 1, n_fallbacks + sol.fallback])

    def _CalcForces(self, context, output: BasicVector):
        sol: MpcSolution = context.get_abstract_state(self._plan).get_value()
        output.SetFromVector(sol.forces[0].reshape(-1))

    def _CalcPlan(self, context, output: AbstractValue):
        output.set_value(context.get_abstract_state(self._plan).get_value())

    def _CalcInfo(self, context, output: BasicVector):
        sol: MpcSolution = context.get_abstract_state(self._plan).get_value()
        n_solves, n_fallbacks = context.get_discrete_state(self._counters).get_value()
        info, L = np.empty(SOLVE_INFO.size), SOLVE_INFO
        info[L.solve_time_s], info[L.fallback] = sol.solve_time_s, float(sol.fallback)
        info[L.n_vars], info[L.iterations] = sol.n_vars, sol.iterations
        info[L.n_solves], info[L.n_fallbacks] = n_solves, n_fallbacks
        info[L.stance] = sol.schedule[:, 0]
        output.SetFromVector(info)
