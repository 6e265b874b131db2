"""QP backends for the MPC's condensed QP ``min 1/2 x^T H x + g^T x  s.t.  C x <= d``.

Every backend has the same interface, :meth:`QpBackend.solve`, and is chosen by name
(``MpcConfig.backend``) through :func:`make_backend`:

- ``"osqp"`` (default): Drake's ``MathematicalProgram`` + ``OsqpSolver``. One program per
  number of decision variables is built once; each call only updates the cost and the
  bounds in place. Drake 1.51 does warm-start OSQP from the initial guess (measured: an
  exact guess converges in 1 iteration instead of 34 cold), so the caller passes the
  previous plan as the guess.
- ``"clarabel"``: Drake's ``ClarabelSolver`` (interior point) on the same cached program.
- ``"daqp"``: the dual active-set solver DAQP (optional extra ``[fast]``, PyPI ``daqp``).
- ``"proxsuite"``: ProxQP's dense backend (optional extra ``[fast]``, PyPI ``proxsuite``).

Why the refinement step (:func:`refine_on_active_set`): with the paper's tiny force weight
``W_f`` the Hessian's eigenvalues span ~2e-4 .. 60 (condition ~5e5). The weakest
directions are internal forces, which move no wrench; a first-order method stops on a
dual residual of ``eps`` and can be ``eps / 2e-4`` Newton off along them (measured: up
to 49 N at OSQP's eps = 1e-4 on the trot of ``qmpc bench``). OSQP's own polishing would fix that, but OSQP skips it
whenever no constraint is active, which is the common case here (~90 % of the trot
instances at K = 10). So the OSQP and ProxQP backends hand their iterate and duals to
:func:`refine_on_active_set`, which does what OSQP's polishing does (Stellato et al.
2020, Sec. 4.3) in numpy: solve the equality-constrained QP on the detected active set
and keep the result only if it is primal feasible with nonnegative multipliers. When it
finds no such point (measured: the convex variant at K = 40, Hessian condition ~1e8,
where OSQP's eps = 1e-3 iterate was 21 N off), the OSQP backend carries on from its
iterate to eps = 1e-7 with OSQP's own polishing and refines again (0.03 N there). The
Clarabel backend does the same from its slacks: at long horizons an interior point also
stops short along those directions (K = 40, tolerance 1e-10: KKT residual ~4e-4, ~1 N).
"""


import importlib.util
from dataclasses import dataclass

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, OsqpSolver, SolverOptions

from drake_qmpc.core.jit import writable
from drake_qmpc.core.kkt import hot_start_kernel, matvec_kernel, refine_kernel, sparse_rows

BACKENDS = ("osqp", "clarabel", "daqp", "proxsuite")
"""Names accepted by :func:`make_backend` and ``MpcConfig.backend``."""

# Backend name -> the PyPI package it needs (None: part of Drake).
_REQUIRES = {"osqp": None, "clarabel": None, "daqp": "daqp", "proxsuite": "proxsuite"}


@dataclass
class QpData:
    """A condensed QP ``min 1/2 x^T H x + g^T x  s.t.  C x <= d`` over the stance forces.

    ``C`` and ``d`` depend only on the number of stance contacts: the MPC hands the same
    arrays to every QP of a size, and backends must not modify them.
    """

    H: np.ndarray  # (n, n) symmetric positive definite
    g: np.ndarray  # (n,)
    C: np.ndarray  # (m, n)
    d: np.ndarray  # (m,)
    columns: np.ndarray  # (n,) indices of the decision variables into the full f
    # C's nonzeros row by row (kkt.sparse_rows; computed from C when not given).
    rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.rows is None:
            self.rows = sparse_rows(self.C)


@dataclass
class QpResult:
    """What a backend returns for one QP."""

    x: np.ndarray | None  # (n,) the solution, None when the solve failed
    status: str  # "solved", "solved_inaccurate", or why it failed
    iterations: int = 0  # the solver's own iteration count
    refined: bool = False  # True when refine_on_active_set produced x


@dataclass
class QpOptions:
    """Backend options (gathered from ``MpcConfig``; names as the solvers' own)."""

    # OSQP: absolute and relative termination tolerances, iteration limit.
    osqp_eps_abs: float = 1e-3
    osqp_eps_rel: float = 1e-3
    osqp_max_iter: int = 4000
    # OSQP: its own solution polishing (skipped by OSQP when no constraint is active).
    osqp_polish: bool = False
    # OSQP: update rho every this many iterations (0 = OSQP's automatic rule, which
    # depends on the measured setup time and so is not deterministic).
    osqp_adaptive_rho_interval: int = 25
    # OSQP: Ruiz equilibration passes (0 = none).
    osqp_scaling: int = 0
    # OSQP: check termination every this many iterations.
    osqp_check_termination: int = 10
    # Polish the OSQP, ProxQP and Clarabel answers on their active set (module docstring).
    refine: bool = True
    # OSQP (with refine): first try the warm start's active set (the rows the previous
    # plan holds at equality) by one KKT solve; only if that is not the optimum, run OSQP.
    active_set_hot_start: bool = True
    # ProxQP: absolute tolerance.
    proxsuite_eps_abs: float = 1e-6
    # Clarabel: gap and feasibility tolerances.
    clarabel_tol: float = 1e-8

    def validate(self) -> None:
        """Raise ValueError naming the first bad option."""
        for name in ("osqp_max_iter", "osqp_adaptive_rho_interval", "osqp_scaling",
                     "osqp_check_termination"):
            val = getattr(self, name)
            if int(val) != val or val < 0:
                raise ValueError(f"{name} must be a nonnegative integer, got {val}")
        for name in ("osqp_eps_abs", "osqp_eps_rel", "proxsuite_eps_abs", "clarabel_tol"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")


def backend_available(name: str) -> bool:
    """True if backend ``name`` can be used here (its optional package is installed)."""
    if name not in _REQUIRES:
        return False
    package = _REQUIRES[name]
    return package is None or importlib.util.find_spec(package) is not None


def available_backends() -> list[str]:
    """The names in :data:`BACKENDS` that can be used here."""
    return [name for name in BACKENDS if backend_available(name)]


def check_backend(name: str) -> None:
    """Raise ValueError naming ``backend`` if it is unknown or its package is missing."""
    if name not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {name!r}")
    if not backend_available(name):
        raise ValueError(
            f"backend {name!r} needs the optional package {_REQUIRES[name]!r}: "
            "pip install 'drake_qmpc[fast]'"
        )


def make_backend(name: str, options: QpOptions | None = None) -> "QpBackend":
    """The backend called ``name`` (one of :data:`BACKENDS`).

    Raises:
        ValueError: unknown name, or the backend's optional package is not installed.
    """
    check_backend(name)
    options = options or QpOptions()
    cls = {"osqp": DrakeOsqpBackend, "clarabel": DrakeClarabelBackend,
           "daqp": DaqpBackend, "proxsuite": ProxsuiteBackend}[name]
    try:
        return cls(options)
    except ImportError as err:  # installed but broken
        raise ValueError(f"backend {name!r} cannot be loaded: {err}") from err


# ----------------------------------------------------------------------------------
def refine_on_active_set(qp: QpData, active: np.ndarray, *, max_passes: int = 50,
                         feas_tol: float = 1e-7, dual_tol: float = 1e-9
                         ) -> np.ndarray | None:
    """Exact solution of the QP if ``active`` (or a few corrections of it) is its active set.

    Solves ``min 1/2 x^T H x + g^T x  s.t.  C_A x = d_A`` through the Cholesky factor of
    H and the Schur complement ``C_A H^-1 C_A^T``, then checks the KKT conditions of the
    full QP. While they fail, each pass drops the most negative multiplier and adds the
    most violated constraint (one of each: changing every offending row at once was
    measured to cycle), up to ``max_passes`` passes: a few steps of an active-set method
    warm-started at ``active``. Measured on the 600 trot instances of ``qmpc bench`` at
    K = 10, from OSQP's guess at eps 1e-3: no correction for 89 % (proposed) and 42 %
    (convex) of them, at most 5 passes.

    Args:
        qp: the QP.
        active: (m,) bool initial guess of the active constraints.
        max_passes: number of active-set corrections tried.
        feas_tol: allowed violation of ``C x <= d``, relative to ``max(1, |d|)``.
        dual_tol: allowed negative multiplier.

    Returns:
        (n,) the refined solution, or None if no KKT point was found.
    """
    # Compiled (kkt.refine_kernel): at n ~ 60 the numpy/scipy wrappers cost more than the
    # work, and a multi-threaded BLAS far more.
    x, ok = refine_kernel(writable(qp.H), writable(qp.g), *qp.rows, writable(qp.d),
                          np.array(active, dtype=bool), int(max_passes), float(feas_tol),
                          float(dual_tol))
    return x if ok else None


class QpBackend:
    """Interface of a QP backend: ``solve(qp, guess) -> QpResult``; never raises on a bad
    solve (it returns ``x=None`` and the reason)."""

    name = "base"
    # Whether solve() uses the guess (the caller may skip computing it otherwise).
    warm_starts = False

    def __init__(self, options: QpOptions):
        self.options = options

    def solve(self, qp: QpData, guess: np.ndarray | None = None) -> QpResult:
        raise NotImplementedError

    def _finish(self, qp: QpData, x, status: str, iters: int, active=None) -> QpResult:
        """Common exit: refine a first-order iterate, reject non-finite answers."""
        if x is None:
            return QpResult(None, status, iters)
        if self.options.refine and active is not None:
            xr = refine_on_active_set(qp, active)
            if xr is not None:
                return QpResult(xr, "solved", iters, refined=True)
        if not np.all(np.isfinite(x)):
            return QpResult(None, f"{self.name}_nonfinite", iters)
        return QpResult(x, status, iters)


class _CachedProgram:
    """A MathematicalProgram for a fixed n and constraint matrix C, updated in place."""

    def __init__(self, n_vars: int, C: np.ndarray):
        self.prog = MathematicalProgram()
        self.x = self.prog.NewContinuousVariables(n_vars, "f")
        self.cost = self.prog.AddQuadraticCost(np.eye(n_vars), np.zeros(n_vars), self.x,
                                               is_convex=True)
        self.constraint = self.prog.AddLinearConstraint(
            C, np.full(C.shape[0], -np.inf), np.zeros(C.shape[0]), self.x)
        self.C = C

    def matches(self, C: np.ndarray) -> bool:
        return C is self.C or (C.shape == self.C.shape and np.array_equal(C, self.C))

    def update(self, qp: QpData) -> None:
        self.cost.evaluator().UpdateCoefficients(qp.H, qp.g, 0.0, is_convex=True)
        self.constraint.evaluator().UpdateUpperBound(qp.d)


class _DrakeBackend(QpBackend):
    """Shared program cache of the backends that go through MathematicalProgram."""

    def __init__(self, options: QpOptions):
        super().__init__(options)
        self._programs: dict[int, _CachedProgram] = {}

    def _program(self, qp: QpData) -> _CachedProgram:
        n = len(qp.g)
        prog = self._programs.get(n)
        if prog is None or not prog.matches(qp.C):
            prog = _CachedProgram(n, qp.C)
            self._programs[n] = prog
        prog.update(qp)
        return prog


# Rows within this (relative to max(1, |d|)) of their bound count as active in a warm start.
_HOT_START_TOL = 1e-6
# Active-set corrections tried from a warm start before OSQP is run.
_HOT_START_PASSES = 3
# refine_on_active_set's default tolerances, for the hot start.
_FEAS_TOL, _DUAL_TOL = 1e-7, 1e-9


class DrakeOsqpBackend(_DrakeBackend):
    """Drake's ``MathematicalProgram`` + ``OsqpSolver``, warm-started, refined."""

    name = "osqp"
    warm_starts = True

    def __init__(self, options: QpOptions):
        super().__init__(options)
        self._solver = OsqpSolver()
        o = options
        values = {"eps_abs": float(o.osqp_eps_abs), "eps_rel": float(o.osqp_eps_rel),
                  "max_iter": int(o.osqp_max_iter), "polishing": int(bool(o.osqp_polish)),
                  "adaptive_rho_interval": int(o.osqp_adaptive_rho_interval),
                  "scaling": int(o.osqp_scaling),
                  "check_termination": int(o.osqp_check_termination), "verbose": 0}
        tight = dict(values, eps_abs=1e-7, eps_rel=1e-7, polishing=1, check_termination=25)
        self._options, self._tight_options = SolverOptions(), SolverOptions()
        for opts, vals in ((self._options, values), (self._tight_options, tight)):
            for key, value in vals.items():
                opts.SetOption(OsqpSolver.id(), key, value)

    def solve(self, qp: QpData, guess: np.ndarray | None = None) -> QpResult:
        if self.options.active_set_hot_start and self.options.refine and guess is not None:
            # The previous plan's tight rows as the predicted active set: a KKT point found
            # from it (refine_on_active_set verifies the KKT conditions) is the optimum of
            # this strictly convex QP, the one OSQP would be polished to. A row of a force
            # the previous plan did not have (zero: a foot that was not in stance at that
            # step) says nothing about this one: it is left out.
            x, ok = hot_start_kernel(writable(qp.H), writable(qp.g), *qp.rows, writable(qp.d),
                                     writable(guess),
                                     _HOT_START_TOL, _HOT_START_PASSES, _FEAS_TOL, _DUAL_TOL)
            if ok:
                return QpResult(x, "solved", 0, refined=True)
        prog = self._program(qp)
        result = self._run(prog, qp, guess, self._options)
        if result.x is not None and self.options.refine and not result.refined:
            # The refinement found no KKT point near OSQP's active set (measured: convex
            # variant at K = 40, where the Hessian's condition is ~1e8): rather than hand
            # back an iterate that can be tens of newtons off, carry on from it to tight
            # tolerances with OSQP's own polishing, and refine again.
            polished = self._run(prog, qp, result.x, self._tight_options)
            polished.iterations += result.iterations
            if polished.x is not None:
                return polished
        return result

    def _run(self, prog: "_CachedProgram", qp: QpData, guess, options) -> QpResult:
        result = self._solver.Solve(prog.prog, guess, options)
        details = result.get_solver_details()
        iters = int(details.iter)
        if not result.is_success():
            return QpResult(None, f"osqp_failed({result.get_solution_result().name})", iters)
        x = result.get_x_val()  # the program holds only x, in order
        y = np.asarray(details.y)
        # OSQP's polishing rule for an upper bound: active if u - Cx < y.
        active = (qp.d - matvec_kernel(*qp.rows, x, len(qp.d))) < y \
            if y.shape == qp.d.shape else None
        status = "solved" if int(details.status_val) == 1 else "solved_inaccurate"
        return self._finish(qp, x, status, iters, active)


class DrakeClarabelBackend(_DrakeBackend):
    """Drake's ``ClarabelSolver`` (interior point) on the cached program."""

    name = "clarabel"

    def __init__(self, options: QpOptions):
        super().__init__(options)
        self._solver = ClarabelSolver()
        self._options = SolverOptions()
        sid = ClarabelSolver.id()
        tol = float(options.clarabel_tol)
        for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
            self._options.SetOption(sid, key, tol)
        # Clarabel's bool settings are integer options in Drake (1.58 rejects a float or bool).
        self._options.SetOption(sid, "verbose", 0)

    def solve(self, qp: QpData, guess: np.ndarray | None = None) -> QpResult:
        prog = self._program(qp)
        result = self._solver.Solve(prog.prog, None, self._options)
        iters = int(result.get_solver_details().iterations)
        if not result.is_success():
            return QpResult(None, f"clarabel_failed({result.get_solution_result().name})",
                            iters)
        x = result.get_x_val()  # the program holds only x, in order
        # An interior point ends ~tol inside the active rows: take them from the slacks.
        slack = qp.d - matvec_kernel(*qp.rows, x, len(qp.d))
        active = slack < 1e3 * self.options.clarabel_tol * np.maximum(1.0, np.abs(qp.d))
        return self._finish(qp, x, "solved", iters, active)


class DaqpBackend(QpBackend):
    """DAQP, a dual active-set method: exact on its active set, no refinement needed."""

    name = "daqp"

    def __init__(self, options: QpOptions):
        import daqp

        super().__init__(options)
        self._daqp = daqp
        self._lower: dict[int, np.ndarray] = {}

    def solve(self, qp: QpData, guess: np.ndarray | None = None) -> QpResult:
        m = len(qp.d)
        lower = self._lower.get(m)
        if lower is None:
            lower = self._lower[m] = np.full(m, -1e30)
        x, _, exitflag, info = self._daqp.solve(qp.H, qp.g, qp.C, qp.d, lower)
        iters = int(info.get("iterations", 0)) if isinstance(info, dict) else 0
        if exitflag < 1:
            return QpResult(None, f"daqp_failed(exitflag={exitflag})", iters)
        return self._finish(qp, np.asarray(x), "solved", iters)


class ProxsuiteBackend(QpBackend):
    """ProxQP's dense solver; one workspace per problem size, warm-started, refined.

    The warm-started solve on the reused workspace is fast but, on the ill-conditioned QPs
    of long horizons, does not always converge (measured at K = 20: ~4 % of a trot); such a
    solve is retried once on a fresh workspace from a cold start.

    Unlike the other backends, its answer depends slightly on the QPs solved before with
    the same object: the reused workspace keeps ProxQP's preconditioner and proximal
    parameters (measured: up to 3e-3 N between two solve orders, within its tolerance). A
    fresh workspace per solve removes that but costs ~10x (init ~0.7 ms); so two
    simulations sharing one diagram agree to ~1e-3 N with this backend, exactly with
    ``osqp`` (the default), ``clarabel`` and ``daqp``.
    """

    name = "proxsuite"
    warm_starts = True
    # Iteration cap of the warm-started attempt (a fresh workspace keeps ProxQP's own).
    _WARM_MAX_ITER = 200

    def __init__(self, options: QpOptions):
        from proxsuite import proxqp

        super().__init__(options)
        self._proxqp = proxqp
        self._qps: dict[tuple[int, int], object] = {}

    def _workspace(self, qp: QpData):
        proxqp = self._proxqp
        n, m = len(qp.g), len(qp.d)
        solver = proxqp.dense.QP(n, 0, m)
        solver.settings.eps_abs = float(self.options.proxsuite_eps_abs)
        solver.settings.eps_rel = 0.0
        solver.settings.verbose = False
        solver.init(qp.H, qp.g, None, None, qp.C, np.full(m, -1e20), qp.d)
        return solver

    def solve(self, qp: QpData, guess: np.ndarray | None = None) -> QpResult:
        proxqp = self._proxqp
        key = (len(qp.g), len(qp.d))
        solver = self._qps.get(key)
        if solver is not None and guess is not None:
            solver.update(qp.H, qp.g, None, None, qp.C, None, qp.d)
            solver.settings.max_iter = self._WARM_MAX_ITER
            solver.settings.initial_guess = proxqp.InitialGuess.WARM_START
            solver.solve(np.asarray(guess, float), None, np.zeros(key[1]))
            result = self._result(qp, solver)
            if result.x is not None:
                return result
        solver = self._qps[key] = self._workspace(qp)
        solver.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
        solver.solve()
        return self._result(qp, solver)

    def _result(self, qp: QpData, solver) -> QpResult:
        res = solver.results
        iters = int(res.info.iter)
        solved = res.info.status == self._proxqp.QPSolverOutput.PROXQP_SOLVED
        result = self._finish(qp, np.array(res.x), "solved" if solved else "solved_inaccurate",
                              iters, active=np.array(res.z) > 0.0)
        if not solved and not result.refined:
            return QpResult(None, f"proxsuite_failed({res.info.status.name})", iters)
        return result
