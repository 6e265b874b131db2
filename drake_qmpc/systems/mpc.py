"""CentroidalMpc: the linearized-centroidal MPC of Section III as a Drake LeafSystem."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_qmpc.core.mpc_qp import CentroidalMpcSolver, MpcConfig, MpcSolution, static_forces
from drake_qmpc.systems.estimator import NX, quat_wxyz_to_rotation, unpack_state
from drake_qmpc.systems.reference import MpcCommand

#: Layout of ``solve_info``: [solve_time_s, fallback (0/1), n_vars, iterations,
#: n_solves, n_fallbacks, contact schedule at step 0 (4, 1 = stance)].
SOLVE_INFO_SIZE = 10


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
    :class:`~drake_qmpc.core.mpc_qp.MpcSolution` with its status and solve time.
    """

    def __init__(self, config: MpcConfig, *, period: float = 0.01, failure_windows=()):
        super().__init__()
        config.validate()
        if not period > 0:
            raise ValueError(f"mpc period must be > 0, got {period}")
        self._cfg = config
        self._solver = CentroidalMpcSolver(config)
        # Fault injection (tests, robustness studies): solves in these windows "fail".
        self._failure_windows = list(failure_windows)
        self._state_port = self.DeclareVectorInputPort("estimated_state", NX)
        self._command_port = self.DeclareAbstractInputPort(
            "mpc_command", AbstractValue.Make(MpcCommand(0.0, None, None, None)))
        K = config.horizon
        initial = MpcSolution(
            forces=static_forces(np.ones((4, K), bool), config.mass, config.f_min,
                                 config.f_max),
            states=np.zeros((K, 12)), status="initial", fallback=False, solve_time_s=0.0)
        self._plan = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_sec=period, offset_sec=0.0,
                                                    update=self._Solve)
        # Lets tests and tools run one solve on demand (ExecuteForcedEvents).
        self.DeclareForcedUnrestrictedUpdateEvent(self._Solve)
        ticket = {self.abstract_state_ticket(self._plan)}
        self.DeclareVectorOutputPort("contact_forces", 12, self._CalcForces,
                                     prerequisites_of_calc=ticket)
        self.DeclareAbstractOutputPort("plan", lambda: AbstractValue.Make(initial),
                                       self._CalcPlan, prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort("solve_info", SOLVE_INFO_SIZE, self._CalcInfo,
                                     prerequisites_of_calc=ticket)

    @property
    def solver(self) -> CentroidalMpcSolver:
        """The numpy/Drake QP core (its counters, and the fault-injection hook)."""
        return self._solver

    def _Solve(self, context, state):
        x = np.asarray(self._state_port.Eval(context))
        cmd: MpcCommand = self._command_port.Eval(context)
        s = unpack_state(x)
        with np.errstate(all="ignore"):
            R0 = quat_wxyz_to_rotation(s["quat"]) if np.all(np.isfinite(s["quat"])) \
                else np.full((3, 3), np.nan)
        t = context.get_time()
        self._solver.inject_failure = any(w.start <= t < w.end for w in self._failure_windows)
        sol = self._solver.solve(s["p"], s["v"], R0, s["w"], cmd.feet, cmd.schedule,
                                 cmd.reference)
        state.get_mutable_abstract_state(self._plan).set_value(sol)

    def _CalcForces(self, context, output: BasicVector):
        sol: MpcSolution = context.get_abstract_state(self._plan).get_value()
        output.SetFromVector(sol.forces[0].reshape(-1))

    def _CalcPlan(self, context, output: AbstractValue):
        output.set_value(context.get_abstract_state(self._plan).get_value())

    def _CalcInfo(self, context, output: BasicVector):
        sol: MpcSolution = context.get_abstract_state(self._plan).get_value()
        stance0 = np.ones(4) if sol.schedule is None else sol.schedule[:, 0].astype(float)
        output.SetFromVector(np.concatenate([
            [sol.solve_time_s, float(sol.fallback), sol.n_vars, sol.iterations,
             self._solver.n_solves, self._solver.n_fallbacks], stance0]))
